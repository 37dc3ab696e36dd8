"""Controller FMUs built by another tool, PythonFMU, in the testbed's master
(issue #12 parts 2 and 3; docs/src/controller-interface.md).

The fixtures are Python classes in fixtures/controllers/, built into FMUs
here with `pythonfmu build`, as their authors would build them."""

import csv
import json
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import ROOT, run_testbed

FIXTURES = pathlib.Path(__file__).resolve().parent / "fixtures" / "controllers"
RAW_VARIANTS = ["linear_raw", "nonlinear_raw", "nonlinear_raw_no_velocity"]


def cli(*args, cwd=ROOT):
    """The testbed CLI, its exit code, stdout and stderr; the Python runtime
    PythonFMU's binaries need is this interpreter's."""
    env = dict(os.environ, TESTBED_PYTHON=sys.executable)
    return subprocess.run(
        [str(ROOT / "bin" / "testbed"), *map(str, args)], capture_output=True, text=True, cwd=cwd, env=env
    )


# Each fixture: its builder, its script and the module it shares with its
# twin of the other standard.
BUILT = [
    ("pythonfmu", "pd_zmp_controller.py", "pd_zmp_law.py", "PdZmpController"),
    ("pythonfmu", "misbehaving_controller.py", "misbehaviour.py", "MisbehavingController"),
    ("pythonfmu3", "pd_zmp_controller3.py", "pd_zmp_law.py", "PdZmpController3"),
    ("pythonfmu3", "misbehaving_controller3.py", "misbehaviour.py", "MisbehavingController3"),
]


@pytest.fixture(scope="session")
def python_fmus(tmp_path_factory):
    """The fixtures as FMUs: PythonFMU's for FMI 2.0, PythonFMU3's for FMI
    3.0 (the names ending in 3)."""
    out = tmp_path_factory.mktemp("pythonfmu")
    built = {}
    for builder, source, shared, name in BUILT:
        subprocess.run(
            [sys.executable, "-m", builder, "build", "-f", str(FIXTURES / source), str(FIXTURES / shared), "-d", str(out)],
            check=True,
            capture_output=True,
        )
        built[name] = out / f"{name}.fmu"
        assert built[name].is_file()
    return built


def compare_json(*args):
    r = cli("compare", *args, "--json")
    assert r.returncode == 0, r.stderr
    return {row["variant"]: row for row in json.loads(r.stdout)["rows"]}


def variant_args():
    return [a for v in RAW_VARIANTS for a in ("--variant", v)]


@pytest.mark.parametrize(
    "fixture, host",
    [("PdZmpController", "process"), ("PdZmpController3", "process"), ("PdZmpController3", "in_process")],
)
def test_a_pythonfmu_pd_law_gives_the_in_process_raw_figures(python_fmus, fixture, host):
    # FMI 2.0 (PythonFMU) and FMI 3.0 (PythonFMU3) alike, hosted or not.
    args = ["scenarios/paper_table2.toml", *variant_args(), "--trials", "3"]
    in_process = compare_json(*args)
    foreign = compare_json(*args, "--controller-fmu", python_fmus[fixture], "--fmu-host", host)
    for name in RAW_VARIANTS:
        a, b = in_process[name], foreign[name]
        assert a["fell_trials"] == b["fell_trials"], name
        assert b["failed_trials"] == []
        for x, y in zip(a["rms_m_per_trial"], b["rms_m_per_trial"]):
            if x is None:
                assert y is None, name
            else:
                assert abs(x - y) <= 1e-12, (name, x, y)
        # The FMU takes no `estimator` parameter: the report does not claim one.
        assert b["estimator"] == "fmu" and b["law"] == "fmu"
        assert b["controller_fmu"].endswith(f"{fixture}.fmu")
    # The raw variants with velocity stand; the paper's no-velocity case falls.
    assert in_process["nonlinear_raw"]["fell_trials"] == 0
    assert in_process["nonlinear_raw_no_velocity"]["fell_trials"] == 3


def test_jobs_do_not_change_a_foreign_fmus_figures(python_fmus):
    args = ["scenarios/paper_table2.toml", "--variant", "nonlinear_raw", "--trials", "4"]
    fmu = ["--controller-fmu", python_fmus["PdZmpController"]]
    one = compare_json(*args, *fmu, "--jobs", "1")
    two = compare_json(*args, *fmu, "--jobs", "2")
    assert one == two


def scenario(tmp_path, name, body):
    path = tmp_path / f"{name}.toml"
    path.write_text(body)
    return path


def test_fmu_parameters_reach_the_fmu(python_fmus, tmp_path):
    # Halving the command is halving k1 (a power of two scales exactly).
    fmu = python_fmus["PdZmpController"]
    base = 'name = "gain"\nseed = 5\nduration_s = 30.0\ntrials = 2\n[plant]\ntruth = "nonlinear"\n[estimator]\nkind = "raw"\n'
    halved = scenario(
        tmp_path, "halved", base + f'[controller]\nfmu = "{fmu}"\n[controller.fmu_parameters]\ncommand_gain = 0.5\n'
    )
    k1_half = scenario(tmp_path, "k1_half", base + "[controller]\nk1_per_s = 5.0\n")
    plain = scenario(tmp_path, "plain", base)
    a = compare_json(halved)["default"]
    b = compare_json(k1_half)["default"]
    c = compare_json(plain)["default"]
    assert a["fell_trials"] == b["fell_trials"] == 0
    for x, y in zip(a["rms_m_per_trial"], b["rms_m_per_trial"]):
        assert abs(x - y) <= 1e-12
    assert abs(a["rms_m"] - c["rms_m"]) > 1e-6, "the parameter changed nothing"


def test_optional_outputs_are_recorded_only_when_the_fmu_has_them(python_fmus, tmp_path):
    fmu = python_fmus["PdZmpController"]
    s = scenario(tmp_path, "rec", 'name = "rec"\nduration_s = 2.0\n[estimator]\nkind = "raw"\n')
    r = cli("run", s, "--out", tmp_path / "runs", "--controller-fmu", fmu)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "runs" / "rec" / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 201
    last = rows[-1]
    # It has u, x_zmp_des and x_cm_est; not the KF's innovations or NIS.
    assert float(last["u_m_per_s"]) != 0.0 and last["x_zmp_des_m"] != "" and last["x_cm_est_m"] != ""
    for absent in ["x_cm_dot_est_m_per_s", "x_zmp_est_m", "innovation_x_cm_m", "nis", "mpc_status"]:
        assert all(row[absent] == "" for row in rows), absent


MISBEHAVING = """name = "misbehaving"
seed = 1
duration_s = 10.0
trials = 2
[plant]
truth = "nonlinear"
[controller]
fmu = "{fmu}"
[controller.fmu_parameters]
fail_mode = {mode}
fail_at_s = 2.5
"""


@pytest.mark.parametrize(
    "mode, says",
    [
        (1, ["at t = 2.5 s", "fmi2DoStep returned fmi2Fatal", "the FMU logged", "deliberate failure at t = 2.50 s"]),
        (2, ["at t = 2.5 s", "fmi2DoStep returned fmi2Discard"]),
        (3, ["at t = 2.51 s", "output `u_m_per_s` is NaN"]),
    ],
)
def test_a_failing_fmu_fails_its_trials_and_compare_goes_on(python_fmus, tmp_path, mode, says):
    s = scenario(tmp_path, f"mis{mode}", MISBEHAVING.format(fmu=python_fmus["MisbehavingController"], mode=mode))
    row = compare_json(s)["default"]
    assert [f["trial"] for f in row["failed_trials"]] == [0, 1]
    assert row["rms_m"] is None and row["fell_trials"] == 0
    for f in row["failed_trials"]:
        for text in says:
            assert text in f["error"], (text, f["error"])


@pytest.mark.parametrize("mode, says", [(1, "deliberate failure"), (2, "fmi2Discard"), (3, "is NaN")])
def test_run_keeps_the_recording_up_to_the_failure(python_fmus, tmp_path, mode, says):
    s = scenario(tmp_path, "mis", MISBEHAVING.format(fmu=python_fmus["MisbehavingController"], mode=mode))
    r = cli("run", s, "--out", tmp_path / "runs")
    assert r.returncode == 1
    csv_path = tmp_path / "runs" / "misbehaving" / "timeseries.csv"
    assert f"the recording so far is in {csv_path}" in r.stderr
    assert says in r.stderr
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    # Every step up to t = 2.5 s: the doStep from there failed, or the
    # command read at 2.51 s was NaN before that step was recorded.
    assert len(rows) == 251 and float(rows[-1]["t_s"]) == 2.5
    assert all(float(row["u_m_per_s"]) == float(row["u_m_per_s"]) for row in rows), "a NaN reached the recording"


def test_a_missing_interface_variable_is_one_error_naming_every_one(python_fmus):
    # The PD FMU reads direct states; an IMU scenario needs four other inputs.
    r = cli("compare", "scenarios/bear_impact.toml", "--trials", "1", "--controller-fmu", python_fmus["PdZmpController"])
    assert r.returncode == 2
    for name in ["imu_pitch_rad", "imu_pitch_rate_rad_per_s", "tread_position_m", "tread_speed_m_per_s"]:
        assert f"`{name}`" in r.stderr
    assert "measurement_mode = imu_odometry" in r.stderr
    assert "docs/src/controller-interface.md" in r.stderr


@pytest.mark.parametrize(
    "line, says",
    [
        ("nonsense = 1.0", ["has no variable `nonsense`", "`fail_mode` (Integer)", "`fail_at_s` (Real)"]),
        ("fail_mode = 1.5", ["fmu_parameters.fail_mode", "invalid type: a float `1.5`, expected an integer", "declares `fail_mode` Integer"]),
        ("u_m_per_s = 2.0", ["`u_m_per_s` is Real output", "not a parameter"]),
    ],
)
def test_fmu_parameters_are_checked_against_the_model_description(python_fmus, tmp_path, line, says):
    body = f'name = "bad"\nduration_s = 1.0\n[controller]\nfmu = "{python_fmus["MisbehavingController"]}"\n'
    s = scenario(tmp_path, "bad", body + f"[controller.fmu_parameters]\n{line}\n")
    r = cli("compare", s)
    assert r.returncode == 2
    assert f"{s}:6" in r.stderr
    for text in says:
        assert text in r.stderr, (text, r.stderr)
