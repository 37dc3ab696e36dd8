"""Peer of `bin/bench fdi`: the parity test (redundant-IMU paper
§2.4.2) on every measurement vector the bench wrote, vectorised in NumPy.

Usage: fdi_numpy.py PROBLEM.json
PROBLEM.json holds the layout's projector S = I − H(HᵀH)⁻¹Hᵀ (row-major,
l×l), its diagonal, the threshold T, whether the layout can isolate, the
count of tests and of rounds, `data_path` (the measurements, little-endian
float64, one row of l per test) and `decisions_path` (where the decisions
go). Each round runs the whole test on blocks of rows: F = Z·S (f = S·z per
row; S is symmetric), D = Σ_i f_i² (D = fᵀf, Eq. 25), D > T, and on the
alarms argmax_i f_i²/S_ii. The rounds are timed; the decisions (int16 per
test: -1 no alarm, -2 an alarm the layout cannot isolate, else the isolated
axis) are written once. Prints one JSON object: the versions, the block
size, the BLAS threads, and the best and median wall times.

If NumPy is missing it prints `{"unavailable": why}` and exits 0, so that
`bin/bench fdi` can go on without its peer.
"""

import json
import os
import sys
import time

# One BLAS thread: ours runs on one core, and on this shared 2-core machine
# a second thread made the product of the whole batch ≈10× slower, not
# faster (one trial).
for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

try:
    import numpy as np
except ImportError as e:
    print(json.dumps({"unavailable": f"numpy is not installed ({e})"}))
    sys.exit(0)

#: Rows per block: F stays in cache (16,384 × 12 × 8 B = 1.5 MB at most);
#: the whole batch at once took 2.4× as long here.
BLOCK = 16_384


def run(z, s, inv_s_diag, threshold, can_isolate, decisions):
    n, l = z.shape
    f = np.empty((BLOCK, l))
    d = np.empty(BLOCK)
    decisions.fill(-1)
    for start in range(0, n, BLOCK):
        zb = z[start : start + BLOCK]
        m = zb.shape[0]
        fb = f[:m]
        np.matmul(zb, s, out=fb)
        db = d[:m]
        np.einsum("ij,ij->i", fb, fb, out=db)
        alarms = np.flatnonzero(db > threshold)
        if alarms.size == 0:
            continue
        if can_isolate:
            fa = fb[alarms]
            decisions[start + alarms] = np.argmax(fa * fa * inv_s_diag, axis=1)
        else:
            decisions[start + alarms] = -2


def main():
    with open(sys.argv[1]) as fh:
        p = json.load(fh)
    l, n = p["axes"], p["tests"]
    s = np.array(p["S"], dtype=float).reshape(l, l)
    inv_s_diag = 1.0 / np.array(p["s_diag"], dtype=float)
    z = np.fromfile(p["data_path"], dtype="<f8").reshape(n, l)
    threshold, can_isolate = float(p["threshold"]), bool(p["can_isolate"])
    decisions = np.empty(n, dtype=np.int16)
    times = []
    for _ in range(max(p["rounds"], 1)):
        t0 = time.perf_counter()
        run(z, s, inv_s_diag, threshold, can_isolate, decisions)
        times.append(time.perf_counter() - t0)
    decisions.astype("<i2").tofile(p["decisions_path"])
    print(json.dumps({
        "numpy": np.__version__,
        "python": sys.version.split()[0],
        "block": BLOCK,
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "best_s": min(times),
        "median_s": sorted(times)[len(times) // 2],
        "alarms": int(np.count_nonzero(decisions != -1)),
    }))


if __name__ == "__main__":
    main()
