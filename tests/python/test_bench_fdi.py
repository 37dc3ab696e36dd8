"""`bin/bench fdi` times the test it says it times (issue #13).

The timings go to BENCHMARKS.md; what is checked here is that the three
loops of the benchmark run one parity test: ours, the nalgebra peer and
the NumPy peer (`bench/peers/fdi_numpy.py`, fed the measurement vectors
the bench wrote) flag and isolate the same samples, on a layout that
isolates and on one that cannot (four axes), and that the NumPy peer is
left out, or required, as asked.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, run_bench


@pytest.mark.parametrize("layout, axes, isolates", [("dodecahedron", 6, True), ("tetrahedron", 12, True), ("cone:4:optimal", 4, False)])
def test_the_three_loops_take_the_same_decisions(layout, axes, isolates):
    out = run_bench(
        "fdi", "--layout", layout, "--tests", "200000", "--rounds", "1",
        "--python", sys.executable, "--peer", "--json",
    )
    bench = json.loads(out)
    assert bench["axes"] == axes and bench["rounds"] == 1
    assert bench["numpy_peer"].startswith(f"NumPy {np.__version__}")
    assert bench["decisions_agree"] and bench["numpy_decisions_agree"]
    # Unit noise and a 5σ bias in one sample of ten: alarms, but not all.
    assert 0.01 * 200_000 < bench["alarms"] < 0.2 * 200_000
    names = [t["name"] for t in bench["timings"]]
    assert names[0].startswith("ours") and "nalgebra" in names[1] and "NumPy" in names[2]
    for t in bench["timings"]:
        assert t["tests"] == 200_000 and 0 < t["best_s"] <= t["median_s"] and t["ns_per_test"] > 0
    assert bench["numpy_ratio"] == pytest.approx(bench["timings"][2]["best_s"] / bench["timings"][0]["best_s"])


def bench_fdi(*args):
    return subprocess.run(
        [str(ROOT / "bin" / "bench"), "fdi", "--tests", "1000", "--rounds", "1", *args],
        capture_output=True, text=True, cwd=ROOT,
    )


def test_without_numpy_the_peer_is_left_out_unless_required():
    missing = str(ROOT / "no-such-python")
    out = bench_fdi("--python", missing, "--json")
    assert out.returncode == 0, out.stderr
    bench = json.loads(out.stdout)
    assert bench["numpy_peer"].startswith("NumPy peer not run") and missing in bench["numpy_peer"]
    assert bench["numpy_ratio"] is None and bench["numpy_decisions_agree"] is None
    assert len(bench["timings"]) == 2
    out = bench_fdi("--python", missing, "--peer")
    assert out.returncode == 1 and "cannot run the peer" in out.stderr
