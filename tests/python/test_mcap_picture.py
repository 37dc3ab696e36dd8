"""The guide's picture of the struck BEAR, estimated against true
(docs/src/images/bear_impact_mcap_frame.png), drawn from the run's MCAP
recording alone (mcap_picture.py: the /scene solids placed by the /tf
frames). The drawing puts each body where the CSV says it is, and the
committed picture is the one the recording makes today: a change to the
run, the recording or the drawing that moves it fails here until
docs/render-plots.sh draws it again."""

import csv

import matplotlib.image
import numpy as np
import pytest

import mcap_picture
from conftest import ROOT, run_testbed

# One second after the strike: the nominal KF trusts the IMU's 10° error.
VARIANT, T_S = "imu_kf", 11.0
PICTURE = ROOT / "docs" / "src" / "images" / "bear_impact_mcap_frame.png"
TITLE = f"bear_impact / {VARIANT} at {T_S:g} s: true (grey), estimated (orange)"


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    out = tmp_path_factory.mktemp("picture")
    run_testbed("run", ROOT / "scenarios" / "bear_impact.toml", "--variant", VARIANT, "--out", out, "--record", "mcap", "--record-every", "10")
    folder = out / "bear_impact" / VARIANT
    with open(folder / "timeseries.csv", newline="") as f:
        (row,) = [r for r in csv.DictReader(f) if float(r["t_s"]) == T_S]
    png = out / "frame.png"
    shapes = mcap_picture.render(folder / "run.mcap", T_S, png, TITLE)
    return row, {s[0]: s for s in shapes}, png


def test_the_bodies_are_drawn_where_the_csv_puts_them(drawn):
    row, shapes, _ = drawn
    # The true body's ball at the true CM, its base at the true ZMP; the
    # estimate's at the estimated ones.
    for entity, column in (("body/body", "x_cm_true_m"), ("base/base", "x_zmp_true_m"), ("estimate/body/body", "x_cm_est_m"), ("estimate/base/base", "x_zmp_est_m")):
        centre = shapes[entity][2]
        assert centre[0] == pytest.approx(float(row[column]), abs=1e-12), entity
    # After the strike the two bodies are apart: what the picture is for.
    assert abs(shapes["body/body"][2][0] - shapes["estimate/body/body"][2][0]) > 0.05


def test_the_guides_picture_is_the_one_the_recording_makes(drawn):
    _, _, png = drawn
    fresh, committed = matplotlib.image.imread(png), matplotlib.image.imread(PICTURE)
    assert fresh.shape == committed.shape, "redraw it: docs/render-plots.sh"
    # Anti-aliasing may differ by a shade between machines; a moved body
    # changes thousands of pixels.
    assert np.abs(fresh - committed).mean() < 2e-3, "docs/render-plots.sh draws it again"
