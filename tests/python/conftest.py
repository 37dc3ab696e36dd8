import json
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The test helpers and fixture generators sit beside the tests.
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))


def run_testbed(*args):
    """Runs the testbed CLI (built by bin/testbed) and returns its stdout."""
    out = subprocess.run([str(ROOT / "bin" / "testbed"), *map(str, args)], check=True, capture_output=True, text=True, cwd=ROOT)
    return out.stdout


def assert_tree_reaches_world(parents):
    """Every frame of a {child: parent} tree leads to `world`, with no loop
    (the /tf of an MCAP recording, as read back)."""
    for frame in parents:
        seen = set()
        while frame in parents:
            assert frame not in seen, "a loop"
            seen.add(frame)
            frame = parents[frame]
        assert frame == "world", f"{frame} does not reach world"


def run_bench(*args):
    """Runs the benchmark harness (built by bin/bench) and returns its stdout."""
    out = subprocess.run([str(ROOT / "bin" / "bench"), *map(str, args)], check=True, capture_output=True, text=True, cwd=ROOT)
    return out.stdout


@pytest.fixture(scope="session")
def fmu_path():
    """target/fmu/BalanceController.fmu, freshly built (release)."""
    path = pathlib.Path(run_testbed("fmu", "build", "--release").strip())
    assert path.is_file(), path
    return path


@pytest.fixture(scope="session")
def passthrough_fmu_path():
    path = pathlib.Path(run_testbed("fmu", "build", "--release", "--model", "pass-through").strip())
    assert path.is_file(), path
    return path


@pytest.fixture(scope="session")
def bear_plant_fmu_path():
    """target/fmu/BearPlant.fmu, freshly built (release)."""
    path = pathlib.Path(run_testbed("fmu", "build", "--release", "--model", "bear-plant").strip())
    assert path.is_file(), path
    return path


@pytest.fixture(scope="session")
def pendulum_rig_fmu_path():
    """target/fmu/PendulumRig.fmu, freshly built (release)."""
    path = pathlib.Path(run_testbed("fmu", "build", "--release", "--model", "pendulum-rig").strip())
    assert path.is_file(), path
    return path


@pytest.fixture(scope="session")
def paper_table2_rows():
    """The Foundation issue's figures, from `testbed compare` in process."""
    rows = json.loads(run_testbed("compare", "scenarios/paper_table2.toml", "--json"))["rows"]
    return {r["variant"]: r for r in rows}
