"""`bin/bench mpc` solves the problem it says it times (issue #11).

The timings themselves go to BENCHMARKS.md; what is checked here is that
the three solvers of the benchmark solve one QP: the replay reproduces the
closed loop's commands bit for bit, Python's clarabel (the peer, fed the
matrices the bench wrote) and a solver rebuilt every tick agree with ours
on every tick's command and iteration count, and the pushed BEAR stood.
"""

import json
import sys

from conftest import ROOT, run_bench


def test_the_peer_and_the_rebuilt_solver_solve_the_laws_qp():
    out = run_bench(
        "mpc", "--scenario", ROOT / "scenarios" / "push_recovery.toml",
        "--horizon", "20", "--rounds", "1", "--python", sys.executable, "--json",
    )
    bench = json.loads(out)
    assert bench["variant"] == "mpc_kf" and bench["impulse_n_s"] == 180.0
    assert bench["peer"].startswith("Python clarabel 0.11.1")
    (h,) = bench["horizons"]
    assert h["horizon"] == 20 and h["variables"] == 84 and h["constraints"] == 64 + 120
    # 20 s at 10 Hz and the tick at t = 0.
    assert h["ticks"] == 201
    assert h["stood"] and h["fallbacks"] == 0
    assert h["replay_identical"] and h["same_iterations"]
    assert h["max_u_difference_m_per_s"] < 1e-8
    # The push makes the solver work: more iterations than standing takes.
    assert h["iterations_max"] > h["iterations_median"]
    for solver in ("ours", "rebuilt", "peer"):
        t = h[solver]
        assert t["samples"] == 201 and 0 < t["median_us"] <= t["p99_us"] <= t["max_us"]
    assert bench["pd_tick_ns"] > 0
