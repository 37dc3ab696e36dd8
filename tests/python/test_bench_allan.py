"""`bin/bench allan` (issues #6 and #14 part 3): the shape of its report,
the oadev peer's and the end-to-end peer's.

The timings go to BENCHMARKS.md; what is checked here is that both peers
ran on the same data as ours (same taus, deviations within 1e-9), that the
end-to-end part timed a whole `testbed allan` process against pandas +
allantools on the CSV the peer wrote, and that `--csv-rows 0` leaves it out.
"""

import json
import sys

import allantools
import numpy as np
import pandas as pd
import pytest

from conftest import run_bench


def bench(*args):
    return json.loads(run_bench("allan", "--samples", "20000", "--rounds", "2", "--python", sys.executable, "--json", *args))


def test_end_to_end_peer_reads_the_same_file():
    out = bench("--csv-rows", "50000")
    assert out["same_taus"] and out["max_relative_difference"] < 1e-9
    e = out["end_to_end"]
    assert e["rows"] == 50_000 and e["rounds"] == 2
    # 50,000 rows of `t,y` at %.17g: some 20-40 bytes a row.
    assert 50_000 * 15 < e["csv_bytes"] < 50_000 * 45
    assert e["command"].startswith("testbed allan ") and "--rate 100" in e["command"] and "--column gyro_x_deg_per_s" in e["command"]
    assert e["peer"].startswith(f"pandas {pd.__version__} read_csv + allantools {allantools.__version__} oadev")
    assert f"numpy {np.__version__}" in e["peer"]
    for who in ("ours", "peer"):
        assert 0 < e[f"{who}_best_s"] <= e[f"{who}_median_s"]
    assert e["ratio_best"] == pytest.approx(e["peer_best_s"] / e["ours_best_s"])
    assert e["ratio_median"] == pytest.approx(e["peer_median_s"] / e["ours_median_s"])
    assert e["same_taus"] and e["max_relative_difference"] < 1e-9


def test_no_csv_rows_leaves_the_end_to_end_part_out():
    out = bench("--csv-rows", "0")
    assert out["end_to_end"] is None
    assert out["speedup"] == pytest.approx(out["peer_best_s"] / out["ours_best_s"])
