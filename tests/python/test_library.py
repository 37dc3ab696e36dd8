"""The testbed as a Python library (issue #24): every call of
imu_balance_testbed, its errors, and bit-identity with the CLI's JSON and
CSV for one scenario of each kind."""

import contextlib
import json
import math
import pathlib
import pickle
import signal
import subprocess
import sys
import threading
import _thread

import numpy as np
import pandas as pd
import pytest

import imu_balance_testbed as ibt
from conftest import ROOT, run_testbed

BEAR = ROOT / "scenarios" / "bear_balance.toml"
RIG = ROOT / "scenarios" / "impact_at_0deg.toml"
EMULATION = ROOT / "scenarios" / "allan_static_3h.toml"
NAV = ROOT / "scenarios" / "nav_gps_outage.toml"

#: bear_balance shortened to 20 s (its RMS window with it): the calls' own
#: behaviour, not the paper's figures, is under test here.
SHORT = {"duration_s": 20.0, "rms_end_s": 20.0}


@pytest.fixture(scope="module")
def bear():
    return ibt.Scenario.load(BEAR)


@pytest.fixture(scope="module")
def short(bear):
    return bear.with_overrides(SHORT)


def same_frames(a: pd.DataFrame, b: pd.DataFrame):
    """Equal column for column, bit for bit, NaN equal to NaN."""
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    for c in a.columns:
        x, y = a[c].to_numpy(dtype=float), b[c].to_numpy(dtype=float)
        same = (x == y) | (np.isnan(x) & np.isnan(y))
        assert same.all(), f"column {c}: first difference at row {int(np.argmin(same))}"


def records(df: pd.DataFrame):
    """The rows as dicts, a missing number (NaN in a float column) as the
    JSON's null."""
    return [
        {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in row.items()}
        for row in df.to_dict(orient="records")
    ]


def read_csv(path):
    # pandas 3 parses the CSV's shortest round-trip decimals back to the
    # same doubles (the equality below checks it did).
    return pd.read_csv(path)


# -- scenarios -----------------------------------------------------------------


def test_a_scenario_says_what_it_is(bear):
    assert (bear.name, bear.kind, bear.seed, bear.trials, bear.duration_s) == ("bear_balance", "balance", 2008, 10, 100.0)
    assert bear.variants == ["rapier_raw", "rapier_kf", "rapier_kf_mpc", "rapier_raw_mpc"]
    assert bear.path == BEAR
    assert bear.toml == BEAR.read_text()
    assert "bear_balance" in bear.check()
    rig = ibt.Scenario.load(RIG)
    assert (rig.kind, rig.variants, rig.trials) == ("pendulum_rig", [], None)
    text = BEAR.read_text()
    assert ibt.Scenario.from_toml(text).variants == bear.variants
    assert str(ibt.Scenario.from_toml(text).path) == "<string>"


def test_a_bad_file_names_its_line_and_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BEAR.read_text().replace("base_mass_kg = 50.0", "base_mass_kg = -5.0"))
    with pytest.raises(ibt.ScenarioError) as e:
        ibt.Scenario.load(bad)
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if l.startswith("base_mass_kg"))
    assert (e.value.file, e.value.line, e.value.field) == (str(bad), line, "plant.base_mass_kg")
    assert "allowed: a finite number > 0" in e.value.message
    assert isinstance(e.value, ValueError)
    with pytest.raises(ibt.ScenarioError, match="unknown field `dt`"):
        ibt.Scenario.from_toml(BEAR.read_text().replace("dt_s = 0.001", "dt = 0.001"))


def test_overrides_land_as_if_written_in_the_file(bear):
    s = bear.with_overrides({"controller.kp_per_s2": 12.0, "plant.base_mass_kg": 40.0, "trials": 3})
    assert s.trials == 3 and bear.trials == 10, "a new scenario; the old one unchanged"
    assert "kp_per_s2 = 12.0" in s.toml and "base_mass_kg = 40.0" in s.toml
    assert "# Physics at 1 ms" in s.toml, "the file's comments stay"
    # The same as the edited file read by the CLI's reader.
    assert s.check() == ibt.Scenario.from_toml(s.toml, BEAR).check()
    assert s.check() != bear.check()
    by_name = bear.with_overrides({"variants.rapier_kf_mpc.estimator.kind": "raw"})
    by_index = bear.with_overrides({"variants[2].estimator.kind": "raw"})
    assert by_name.toml == by_index.toml


@pytest.mark.parametrize(
    "overrides, field, words",
    [
        ({"controller.kp_per_s2x": 1.0}, "controller.kp_per_s2x", "unknown field"),
        ({"plant.mass_kg": "heavy"}, "plant.mass_kg", "invalid type"),
        ({"controller.kp_per_s2": float("nan")}, "controller.kp_per_s2", "allowed: a finite number"),
        ({"plant.dt_s": -0.001}, "plant.dt_s", "allowed: 0 < dt_s <= 1"),
        ({"variants.nope.estimator.kind": "raw"}, "variants.nope.estimator.kind", "no element named `nope`"),
        ({"variants[7].estimator.kind": "raw"}, "variants[7].estimator.kind", "index 7 is past them"),
    ],
)
def test_a_refused_override_names_its_key_and_what_is_allowed(bear, overrides, field, words):
    with pytest.raises(ibt.ScenarioError) as e:
        bear.with_overrides(overrides)
    assert e.value.field == field, e.value
    assert e.value.line is None, "an override is in no file"
    assert words in e.value.message and "override `" in e.value.message, e.value


def test_a_value_python_cannot_say_in_toml_is_refused(bear):
    with pytest.raises(TypeError, match="override `controller.kp_per_s2`: a object is no TOML value"):
        bear.with_overrides({"controller.kp_per_s2": object()})


def test_a_scenario_pickles_as_its_text(short):
    back = pickle.loads(pickle.dumps(short))
    assert back.toml == short.toml and back.path == short.path and back.check() == short.check()


# -- runs ----------------------------------------------------------------------


def test_a_balance_run_is_the_cli_run_bit_for_bit(bear, tmp_path):
    run = bear.run("rapier_kf", progress=False)
    run_testbed("run", BEAR, "--variant", "rapier_kf", "--out", tmp_path)
    folder = tmp_path / "bear_balance" / "rapier_kf"
    same_frames(run.timeseries, read_csv(folder / "timeseries.csv"))
    cli = json.loads((folder / "summary.json").read_text())
    assert run.summary == {k: v for k, v in cli.items() if k not in ("timeseries", "mcap", "plot")}
    assert run.fell is False and run.rms_m == cli["rms_m"]
    assert not any(c.startswith("Unnamed") for c in run.timeseries.columns)
    # save() writes the CLI's files, byte for byte.
    saved = run.save(tmp_path / "saved")
    assert saved == tmp_path / "saved" / "bear_balance" / "rapier_kf"
    assert (saved / "timeseries.csv").read_bytes() == (folder / "timeseries.csv").read_bytes()
    with pytest.raises(ibt.UsageError, match="already holds a run; pass overwrite=True"):
        run.save(tmp_path / "saved")
    run.save(tmp_path / "saved", overwrite=True)
    # The CLI's --record mcap and --no-csv, and a save that records nothing.
    only_mcap = run.save(tmp_path / "mcap", mcap=True, csv=False)
    assert sorted(p.name for p in only_mcap.iterdir()) == ["cm_position.svg", "run.mcap", "summary.json"]
    run_testbed("run", BEAR, "--variant", "rapier_kf", "--out", tmp_path / "cli_mcap", "--record", "mcap")
    assert (only_mcap / "run.mcap").read_bytes() == (tmp_path / "cli_mcap" / "bear_balance" / "rapier_kf" / "run.mcap").read_bytes()
    with pytest.raises(ibt.UsageError, match="csv=False leaves .* nothing to record; pass mcap=True"):
        run.save(tmp_path / "nothing", csv=False)


def test_trial_n_is_compares_trial_n(short):
    table = short.compare(trials=3, variants=["rapier_kf"], progress=False)
    per_trial = table.loc[0, "rms_m_per_trial"]
    for k in range(3):
        assert short.run("rapier_kf", trial=k, progress=False).rms_m == per_trial[k]
        assert short.trial("rapier_kf", k)["rms_m"] == per_trial[k]
    assert short.run("rapier_kf", trial=0, seed=7, progress=False).rms_m != per_trial[0]


def test_a_navigation_run_is_the_clis(tmp_path):
    nav = ibt.Scenario.load(NAV)
    name = nav.variants[-1]
    run = nav.run(name, trial=1, progress=False)
    run_testbed("run", NAV, "--variant", name, "--trial", "1", "--out", tmp_path)
    folder = tmp_path / "nav_gps_outage" / name
    same_frames(run.timeseries, read_csv(folder / "timeseries.csv"))
    cli = json.loads((folder / "summary.json").read_text())
    assert run.summary == {k: v for k, v in cli.items() if k not in ("timeseries", "mcap", "plot")}
    assert run.summary["trial"] == 1
    with pytest.raises(ibt.UsageError, match="name the one to run"):
        nav.run(progress=False)


def test_a_rig_run_and_an_emulation_run_are_the_clis(tmp_path):
    rig = ibt.Scenario.load(RIG)
    run = rig.run(progress=False)
    run_testbed("run", RIG, "--out", tmp_path)
    same_frames(run.timeseries, read_csv(tmp_path / "impact_at_0deg" / "timeseries.csv"))
    cli = json.loads((tmp_path / "impact_at_0deg" / "summary.json").read_text())
    assert run.summary == {k: v for k, v in cli.items() if k not in ("timeseries", "mcap", "plot")}
    assert run.fell is None and abs(run.summary["max_imu_error_deg"] - 10.92) < 1.0
    # The 3-h emulation cut to 10 min, through the same override in the CLI's file.
    emu = ibt.Scenario.load(EMULATION).with_overrides({"duration_s": 600.0})
    short_file = tmp_path / "allan_static_3h.toml"
    short_file.write_text(emu.toml)
    run = emu.run(progress=False)
    run_testbed("run", short_file, "--out", tmp_path)
    same_frames(run.timeseries, read_csv(tmp_path / "allan_static_3h" / "imu.csv"))
    assert len(run.timeseries) == 60_001


def test_a_call_on_the_wrong_kind_says_so(bear):
    rig = ibt.Scenario.load(RIG)
    with pytest.raises(ibt.UsageError, match="compare runs balance and navigation experiments"):
        rig.compare(progress=False)
    with pytest.raises(ibt.UsageError, match="a trial's balance figures need a balance scenario"):
        rig.trial()
    with pytest.raises(ibt.UsageError, match="push-limit runs balance experiments"):
        rig.push_limit(progress=False)
    with pytest.raises(ibt.UsageError, match="no variants"):
        rig.run("rapier_kf", progress=False)
    with pytest.raises(ibt.UsageError, match="4 variants .*name the one to run"):
        bear.run(progress=False)
    with pytest.raises(ibt.UsageError, match="no variant named `nope`; allowed: rapier_raw"):
        bear.run("nope", progress=False)
    with pytest.raises(ibt.UsageError, match="sweep runs balance scenarios"):
        ibt.sweep(rig, {"duration_s": [1.0]})


# -- comparisons ---------------------------------------------------------------


def test_compare_is_the_clis_json(bear):
    table = bear.compare(trials=2, progress=False)
    cli = json.loads(run_testbed("compare", BEAR, "--trials", "2", "--json"))
    assert records(table) == [{k: r.get(k) for k in table.columns} for r in cli["rows"]]
    assert set(table.columns) == set().union(*cli["rows"])
    assert table.attrs == {k: v for k, v in cli.items() if k != "rows"}
    kf = table.set_index("variant").loc["rapier_kf"]
    assert kf.rms_m < 0.6 * table.set_index("variant").loc["rapier_raw"].rms_m


def test_a_navigation_compare_is_the_clis_json(tmp_path):
    nav = ibt.Scenario.load(NAV)
    table = nav.compare(trials=2, out=tmp_path / "py", progress=False)
    cli = json.loads(run_testbed("compare", NAV, "--trials", "2", "--json", "--out", tmp_path / "cli"))
    for row, want in zip(records(table), cli["rows"]):
        assert row == {k: want.get(k) for k in row}
    assert len(table) == len(cli["rows"]) and table.attrs["baseline"] == cli["baseline"]


def test_push_limit_is_the_clis_json():
    s = ibt.Scenario.load(ROOT / "scenarios" / "push_recovery.toml")
    name = s.variants[0]
    table = s.push_limit(variants=[name], trials=1, progress=False)
    cli = json.loads(run_testbed("push-limit", s.path, "--variant", name, "--trials", "1", "--json"))
    assert records(table) == cli["rows"]


# -- the analyses without a scenario ------------------------------------------


def test_allan_of_an_array_is_the_clis_of_its_csv(tmp_path):
    rng = np.random.default_rng(3)
    y = 0.01 * rng.standard_normal(20_000) + np.cumsum(1e-5 * rng.standard_normal(20_000))
    csv = tmp_path / "gyro.csv"
    pd.DataFrame({"gyro_x_deg_per_s": y}).to_csv(csv, index=False, float_format="%.17g")
    got = ibt.allan(y, 100.0, name="gyro_x_deg_per_s")
    run_testbed("allan", csv, "--column", "gyro_x_deg_per_s", "--rate", "100")
    cli = json.loads((tmp_path / "allan" / "allan.json").read_text())
    assert {k: v for k, v in got.items() if k not in ("path", "plot")} == {
        k: v for k, v in cli.items() if k not in ("path", "plot")
    }
    assert got["path"] == "<array>"
    # Strided input is read the same.
    assert ibt.allan(np.stack([y, y], axis=1)[:, 0], 100.0, name="gyro_x_deg_per_s")["adev"] == got["adev"]
    with pytest.raises(ibt.UsageError, match="sample 5 .* every sample must be finite"):
        ibt.allan(np.where(np.arange(20_000) == 5, np.nan, y), 100.0)
    with pytest.raises(ibt.UsageError):
        ibt.allan(y, -1.0)


def test_geometry_fdi_and_params_are_the_clis():
    assert ibt.geometry("dodecahedron") == json.loads(run_testbed("geometry", "--layout", "dodecahedron", "--json"))
    with pytest.raises(ibt.UsageError):
        ibt.geometry("icosahedron")
    got = ibt.fdi_monte_carlo(trials=2000, bias_sigmas=[0.0, 6.0], progress=False)
    cli = json.loads(run_testbed("fdi-monte-carlo", "--trials", "2000", "--bias-sigmas", "0,6", "--json"))
    assert got == cli
    p = ibt.params("plant")
    assert "base_mass_kg" in set(p["key"]) and set(p["table"]) == {"plant"}


# -- progress and interrupts ---------------------------------------------------


def test_progress_is_shown_on_request_only(short, capsys):
    short.compare(trials=1, variants=["rapier_kf"], progress=False)
    assert capsys.readouterr().err == ""
    short.compare(trials=1, variants=["rapier_kf"], progress=True)
    assert "compare bear_balance" in capsys.readouterr().err


@contextlib.contextmanager
def interrupt_after(seconds):
    """Ctrl-C as the interpreter sees it: KeyboardInterrupt in the main
    thread, `seconds` into the block; never after it (a call that ended
    first fails its test, not the next one)."""
    # A shell's background job (bin/test-all runs pytest as one) starts
    # with SIGINT ignored, and interrupt_main then does nothing: Ctrl-C as
    # a terminal user has it, Python's own handler.
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    t = threading.Timer(seconds, _thread.interrupt_main)
    t.start()
    try:
        yield
    finally:
        t.cancel()
        t.join()
        signal.signal(signal.SIGINT, before)


def test_ctrl_c_stops_a_comparison_and_keeps_the_finished_trials(bear):
    # 4 variants × 20 full-length trials: about 20 s on two cores.
    with interrupt_after(4.0), pytest.raises(ibt.Interrupted) as e:
        bear.compare(trials=20, jobs=2, progress=False)
    done = e.value.partial
    assert isinstance(e.value, KeyboardInterrupt)
    assert 0 < len(done) < 80, "stopped before the end, some trials kept"
    assert set(done.columns) >= {"variant", "trial", "rms_m", "fell"}
    # What was kept is what the full comparison measures for those trials.
    row = done.iloc[0]
    assert bear.trial(row.variant, int(row.trial))["rms_m"] == row.rms_m
    # The next call is not stopped by the old request.
    assert bear.with_overrides(SHORT).trial("rapier_kf")["rms_m"] is not None


def test_ctrl_c_stops_a_run(bear):
    long = bear.with_overrides({"duration_s": 2000.0, "rms_end_s": 2000.0})
    with interrupt_after(0.5), pytest.raises(ibt.Interrupted, match="interrupted"):
        long.run("rapier_kf", progress=False)


def test_ctrl_c_stops_a_sweep_and_keeps_the_finished_points(bear):
    # 40 full-length trials: about 9 s on two cores.
    with interrupt_after(3.0), pytest.raises(ibt.Interrupted) as e:
        ibt.sweep(bear, {"controller.kp_per_s2": [6.0, 8.0, 10.0, 12.0]}, trials=10, scheduler="threads",
                  variants=["rapier_kf"], progress=False)
    part = e.value.partial
    assert 0 < len(part) < 40
    first = part.iloc[0]
    assert bear.with_overrides({"controller.kp_per_s2": first["controller.kp_per_s2"]}).trial(
        "rapier_kf", int(first.trial))["rms_m"] == first.rms_m


# -- sweeps --------------------------------------------------------------------


GRID = {"controller.kp_per_s2": [6.0, 12.0], "controller.kv_per_s": [4.0, 6.0]}


@pytest.fixture(scope="module")
def swept(short):
    return ibt.sweep(short, GRID, trials=2, variants=["rapier_kf"], progress=False)


def test_a_sweep_is_one_long_frame_of_its_points(short, swept):
    assert list(swept.columns[:4]) == ["controller.kp_per_s2", "controller.kv_per_s", "variant", "trial"]
    assert len(swept) == 2 * 2 * 2
    assert list(swept["controller.kp_per_s2"]) == [6.0] * 4 + [12.0] * 4
    assert list(swept["trial"]) == [0, 1] * 4
    # Each row is that point's trial, as the scenario with the point set gives it.
    row = swept.iloc[5]
    point = short.with_overrides({k: row[k] for k in GRID})
    assert point.trial("rapier_kf", int(row.trial))["rms_m"] == row.rms_m
    assert swept["rms_m"].nunique() == len(swept), "every point and trial is its own"


@pytest.mark.parametrize("scheduler", ["threads", "processes"])
def test_every_scheduler_gives_the_same_floats(short, swept, scheduler):
    again = ibt.sweep(short, GRID, trials=2, variants=["rapier_kf"], scheduler=scheduler, progress=False)
    pd.testing.assert_frame_equal(again, swept, check_exact=True)


def test_a_bad_point_is_refused_before_anything_runs(short):
    with pytest.raises(ibt.ScenarioError, match="override `controller.kp_per_s2`"):
        ibt.sweep(short, {"controller.kp_per_s2": [6.0, float("nan")]}, progress=False)
    with pytest.raises(ValueError, match="scheduler = 'gpu'"):
        ibt.sweep(short, {"controller.kp_per_s2": [6.0]}, scheduler="gpu", progress=False)
    assert ibt.grid_points([{"a": 1}, {"a": 2, "b": 3}]) == [{"a": 1}, {"a": 2, "b": 3}]


# -- the package ---------------------------------------------------------------


def test_the_package_is_typed_and_documented():
    pkg = pathlib.Path(ibt.__file__).parent
    assert (pkg / "py.typed").is_file() and (pkg / "_native.pyi").is_file()
    for name in ibt.__all__:
        assert getattr(ibt, name).__doc__, f"{name} has no docstring"
    for method in ("load", "from_toml", "with_overrides", "run", "compare", "push_limit", "trial", "check"):
        assert getattr(ibt.Scenario, method).__doc__, method
    # The stubs name every native call.
    stubs = (pkg / "_native.pyi").read_text()
    for name in dir(ibt._native):
        if not name.startswith("_"):
            assert f"def {name}(" in stubs or f"class {name}" in stubs, name
