"""The FMI 3.0 FMUs (`testbed fmu build --fmi 3`, issue #23 part 2) in an
independent master, fmpy: each validates with no problem, simulates, and
gives FMI 2.0's numbers bit for bit (one library serves both standards).
And the Reference FMUs' `fmusim`, when it can be built."""

import os
import pathlib
import shutil
import subprocess
import sys
import tarfile
import urllib.request

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import run_testbed

MODELS = ["balance-controller", "bear-plant", "pendulum-rig", "pass-through"]


def build(model, fmi):
    path = pathlib.Path(run_testbed("fmu", "build", "--release", "--fmi", fmi, "--model", model).strip())
    assert path.is_file(), path
    return path


@pytest.fixture(scope="session")
def fmi3_fmus():
    return {m: build(m, "3") for m in MODELS}


@pytest.fixture(scope="session")
def fmi2_fmus():
    return {m: build(m, "2") for m in MODELS}


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_finds_nothing_wrong_with_a_30_fmu(fmi3_fmus, model):
    path = fmi3_fmus[model]
    assert path.parent.name == "fmi3"
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.fmiVersion == "3.0" and md.coSimulation is not None
    assert [v.name for v in md.modelVariables if v.causality == "independent"] == ["time"]


# The plant under a varying command and a push, with noisy sensors: fmpy
# drives the FMI 3.0 and the FMI 2.0 archive alike.
PLANT_INPUT = np.array(
    [(t, 0.3 * np.sin(3.0 * t), 40.0 if 0.2 <= t < 0.26 else 0.0) for t in np.arange(0.0, 0.6, 1e-3)],
    dtype=[("time", float), ("u_m_per_s", float), ("disturbance_force_n", float)],
)
PLANT_START = {"imu.preset": 1, "seed": 11, "trial": 2, "odometry.sigma_position_m": 1e-3, "plant.x_cm_0_m": 0.05}
PLANT_OUTPUTS = ["x_cm_true_m", "x_zmp_true_m", "x_cm_meas_m", "tread_speed_m_per_s", "imu_gyro_x_rad_per_s"]


def simulate_plant(path):
    return simulate_fmu(
        str(path),
        stop_time=0.5,
        step_size=1e-3,
        output_interval=1e-3,
        input=PLANT_INPUT,
        start_values=PLANT_START,
        output=PLANT_OUTPUTS,
    )


def test_the_30_bear_plant_simulates_as_the_20_one_bit_for_bit(fmi3_fmus, fmi2_fmus):
    three, two = simulate_plant(fmi3_fmus["bear-plant"]), simulate_plant(fmi2_fmus["bear-plant"])
    assert len(three) == len(two) == 501
    for name in PLANT_OUTPUTS:
        assert np.array_equal(three[name], two[name]), name
    # The run moved and drew noise: the equality says something.
    assert np.ptp(three["x_cm_true_m"]) > 1e-3 and np.any(three["imu_gyro_x_rad_per_s"] != 0.0)


def test_the_30_controller_simulates_in_fmpy(fmi3_fmus):
    # The paper's raw law on a held lean: the command follows Eq. 13-15.
    r = simulate_fmu(
        str(fmi3_fmus["balance-controller"]),
        stop_time=1.0,
        step_size=0.01,
        output_interval=0.01,
        start_values={"estimator": 1, "x_cm_meas_m": 0.02},
        output=["u_m_per_s", "x_zmp_des_m"],
    )
    assert len(r) == 101
    # Eq. 14: x_zmp_des = -(m z / F)(-kp x_cm) + x_cm = (1 + 0.8) · 0.02.
    assert r["x_zmp_des_m"][-1] == pytest.approx(0.036, rel=1e-12)
    assert r["u_m_per_s"][-1] == pytest.approx(10.0 * 0.036, rel=1e-12)


# The Reference FMUs' importer, fmusim, from the last release that ships its
# sources (v0.0.39; it has since moved to a repository of its own): the
# binary FMUSIM names or the PATH has, else built by upstream's own recipe
# (its build scripts fetch cvode, libxml2 and zlib, then CMake with
# WITH_FMUSIM). Where the sources cannot be fetched (this project's CI
# reaches PyPI, crates.io and Debian, not GitHub) or the build fails, the
# test is skipped with the reason. docs/src/fmi3.md gives a recipe on the
# system's libraries that was checked by hand.
REFERENCE_FMUS = "https://github.com/modelica/Reference-FMUs/archive/refs/tags/v0.0.39.tar.gz"


@pytest.fixture(scope="session")
def fmusim(tmp_path_factory):
    """The fmusim binary, found or built once; skips with the reason."""
    found = os.environ.get("FMUSIM") or shutil.which("fmusim")
    if found:
        return found
    if shutil.which("cmake") is None:
        pytest.skip("fmusim: not on the PATH (set FMUSIM), and no cmake to build it from the Reference FMUs' sources")
    where = tmp_path_factory.mktemp("reference-fmus")
    try:
        with urllib.request.urlopen(REFERENCE_FMUS, timeout=10) as r:
            (where / "src.tar.gz").write_bytes(r.read())
    except OSError as e:
        pytest.skip(f"fmusim: the Reference FMUs' release sources ({REFERENCE_FMUS}) cannot be fetched here: {e}")
    with tarfile.open(where / "src.tar.gz") as t:
        t.extractall(where, filter="data")
    src = next(where.glob("Reference-FMUs-*"))
    steps = [[sys.executable, str(src / "build" / f"build_{dep}.py")] for dep in ("cvode", "libxml2", "zlib")]
    steps += [
        ["cmake", "-S", str(src), "-B", str(where / "build"), "-D", "FMI_VERSION=3", "-D", "FMI_ARCHITECTURE=x86_64",
         "-D", "WITH_FMUSIM=ON", "-D", f"CMAKE_INSTALL_PREFIX={where / 'install'}"],
        ["cmake", "--build", str(where / "build"), "--target", "install", "-j2"],
    ]
    for step in steps:
        done = subprocess.run(step, capture_output=True, text=True, cwd=src)
        if done.returncode != 0:
            pytest.skip(f"fmusim: `{' '.join(step[:3])}` failed building it from the Reference FMUs' sources: {done.stderr[-300:]}")
    return str(next((where / "install").rglob("fmusim")))


@pytest.mark.parametrize("model", MODELS)
def test_the_reference_fmus_fmusim_simulates_each_30_fmu(fmi3_fmus, fmusim, tmp_path, model):
    sim = fmusim
    out = tmp_path / "out.csv"
    done = subprocess.run(
        [sim, "--interface-type", "cs", "--output-interval", "0.01", "--stop-time", "0.5", "--output-file", str(out),
         str(fmi3_fmus[model])],
        capture_output=True,
        text=True,
    )
    # fmusim checks the description against the FMI 3.0 schema and its own
    # rules first, and says what it finds.
    assert done.returncode == 0 and done.stdout == "" and done.stderr == "", (done.stdout, done.stderr)
    rows = out.read_text().splitlines()
    assert len(rows) == 52, rows[:3]
    assert rows[0].startswith('"time"') or rows[0].startswith("time"), rows[0]
