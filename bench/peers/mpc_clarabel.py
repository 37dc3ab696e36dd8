"""Peer of `bin/bench mpc`: the MPC-ZMP law's QP solved by Python's
`clarabel` package, fed the matrices and the per-tick updates the bench
wrote.

Usage: mpc_clarabel.py PROBLEM.json
Builds one solver from P, q, A, b and the cones (settings as the law's:
max_iter, time_limit, presolve, no dropped zeros), then for every round and
every tick writes the tick's entries of b (`solver.update(b=(rows,
values))`) and solves, timing the update and the solve together as the
bench times its own. Prints one JSON object: the versions, every time in
seconds (round-major), and the first round's u_0 and iterations per tick.
"""

import json
import math
import sys
import time

import clarabel
import numpy as np
import scipy
from scipy import sparse


def csc(m):
    return sparse.csc_matrix(
        (np.array(m["nzval"], dtype=float), np.array(m["rowval"]), np.array(m["colptr"])), shape=(m["m"], m["n"])
    )


def main():
    with open(sys.argv[1]) as f:
        d = json.load(f)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_iter = d["max_iter"]
    settings.time_limit = math.inf if d["time_limit_s"] is None else d["time_limit_s"]
    settings.presolve_enable = d["presolve"]
    settings.input_sparse_dropzeros = False
    cones = [clarabel.ZeroConeT(d["zero_rows"]), clarabel.NonnegativeConeT(d["nonnegative_rows"])]
    solver = clarabel.DefaultSolver(
        csc(d["P"]), np.array(d["q"], dtype=float), csc(d["A"]), np.array(d["b"], dtype=float), cones, settings
    )
    rows = np.array(d["update_rows"])
    updates = [np.array(u, dtype=float) for u in d["updates"]]
    k = d["u0_index"]
    times, u0, iterations = [], [], []
    for r in range(max(d["rounds"], 1)):
        for u in updates:
            t0 = time.perf_counter()
            solver.update(b=(rows, u))
            sol = solver.solve()
            times.append(time.perf_counter() - t0)
            if r == 0:
                solved = str(sol.status) in ("Solved", "AlmostSolved")
                u0.append(float(sol.x[k]) if solved else None)
                iterations.append(int(sol.iterations))
    print(json.dumps({
        "clarabel": clarabel.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "times_s": times,
        "u0": u0,
        "iterations": iterations,
    }))


if __name__ == "__main__":
    main()
