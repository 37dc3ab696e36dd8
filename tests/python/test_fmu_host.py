"""A foreign controller FMU runs in a host process of its own (issue #23):
whatever it does (a segfault, an abort, `_exit`, a doStep that never
returns, memory without bound) fails its trial with the cause, the time,
the call and its last words; the other trials of the comparison complete;
no host outlives the testbed; and hosted = in process, bit for bit."""

import json
import os
import pathlib
import signal
import subprocess
import time

import pytest

from test_foreign_controller import RAW_VARIANTS, ROOT, cli, python_fmus, scenario  # noqa: F401 (fixtures)

TESTBED = ROOT / "target" / "release" / "testbed"

HOSTED = """name = "hosted"
seed = 1
duration_s = 3.0
trials = 2
[plant]
truth = "nonlinear"
[controller]
fmu = "{fmu}"
fmu_call_timeout_s = {timeout_s}
fmu_memory_limit_mb = 1024
[controller.fmu_parameters]
fail_mode = {mode}
fail_at_s = 1.0

[[variants]]
name = "failing"

[[variants]]
name = "healthy"
[variants.controller.fmu_parameters]
fail_mode = 0
"""


def compare_rows(s, *args):
    r = cli("compare", s, "--json", *args)
    assert r.returncode == 0, r.stderr
    return {row["variant"]: row for row in json.loads(r.stdout)["rows"]}


@pytest.mark.parametrize(
    "mode, says",
    [
        (4, ["killed by signal 11 (SIGSEGV, a segmentation fault)", "its stderr ended:", "about to read address 0"]),
        (5, ["killed by signal 6 (SIGABRT, an abort)"]),
        (6, ["exited with code 3 (the FMU ended its process)"]),
        (7, ["did not return within fmu_call_timeout_s = 1.5 s; the host was killed"]),
        (8, ["of its fmu_memory_limit_mb = 1024 (an allocation failed there)"]),
    ],
)
@pytest.mark.parametrize("fixture, do_step", [("MisbehavingController", "fmi2DoStep"), ("MisbehavingController3", "fmi3DoStep")])
def test_a_guest_that_takes_its_process_down_fails_its_trials_only(python_fmus, tmp_path, mode, says, fixture, do_step):
    # FMI 2.0 (PythonFMU) and FMI 3.0 (PythonFMU3) guests alike. Only the
    # hanging guest meets the short timeout: filling 1 GiB takes seconds on
    # a busy machine.
    timeout_s = 1.5 if mode == 7 else 60.0
    body = HOSTED.format(fmu=python_fmus[fixture], mode=mode, timeout_s=timeout_s)
    s = scenario(tmp_path, f"host{mode}", body)
    rows = compare_rows(s)
    failing, healthy = rows["failing"], rows["healthy"]
    assert [f["trial"] for f in failing["failed_trials"]] == [0, 1]
    for f in failing["failed_trials"]:
        assert f["time_s"] == pytest.approx(1.0)
        assert "at t = 1 s" in f["error"] and do_step in f["error"], f["error"]
        for text in says:
            assert text in f["error"], (text, f["error"])
    # A fresh host per trial: the healthy variant balances through all of
    # its trials beside the failures.
    assert healthy["failed_trials"] == [] and healthy["fell_trials"] == 0
    assert healthy["rms_m"] is not None and all(x is not None for x in healthy["rms_m_per_trial"])


def test_run_keeps_the_recording_up_to_a_crash(python_fmus, tmp_path):
    s = scenario(tmp_path, "crash", HOSTED.format(fmu=python_fmus["MisbehavingController"], mode=4, timeout_s=60.0))
    r = cli("run", s, "--out", tmp_path / "runs", "--variant", "failing")
    assert r.returncode == 1
    csv_path = tmp_path / "runs" / "hosted" / "failing" / "timeseries.csv"
    assert f"the recording so far is in {csv_path}" in r.stderr, r.stderr
    assert "SIGSEGV" in r.stderr
    with open(csv_path) as f:
        lines = f.read().splitlines()
    # The header, then every step up to t = 1 s (100 steps of 10 ms and t = 0).
    assert len(lines) == 102 and lines[-1].startswith("1,"), lines[-1]


def hosts_of(pid):
    """The testbed-fmu-host processes whose parent is `pid`."""
    found = []
    for entry in pathlib.Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            exe = os.readlink(entry / "exe")
        except OSError:
            continue
        # The parent pid is the 4th field after the parenthesised name.
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == pid and exe.endswith("testbed-fmu-host"):
            found.append(int(entry.name))
    return found


def alive(pid):
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize(
    "sig, fixture", [(signal.SIGTERM, "MisbehavingController"), (signal.SIGINT, "MisbehavingController3")]
)
def test_no_host_outlives_the_testbed(python_fmus, tmp_path, sig, fixture):
    # A guest (FMI 2.0 or 3.0) that hangs in doStep far longer than the
    # test: only the testbed's end can end its host.
    body = HOSTED.format(fmu=python_fmus[fixture], mode=7, timeout_s=3600.0)
    s = scenario(tmp_path, "orphan", body)
    testbed = subprocess.Popen(
        [TESTBED, "compare", s, "--jobs", "2"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        # As from a terminal: a shell's background job (bin/test-all runs
        # these tests as one) would hand the testbed SIGINT ignored.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    hosts = []
    deadline = time.monotonic() + 60
    while len(hosts) < 2 and time.monotonic() < deadline:
        hosts = hosts_of(testbed.pid)
        time.sleep(0.05)
    assert len(hosts) == 2, f"the testbed started no hosts: {hosts}"
    time.sleep(1.5)  # both guests are now in their endless doStep
    assert testbed.poll() is None
    testbed.send_signal(sig)
    testbed.wait(timeout=30)
    deadline = time.monotonic() + 10
    while any(alive(h) for h in hosts) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [h for h in hosts if alive(h)], "a host outlived the testbed"


@pytest.mark.parametrize("variants", [RAW_VARIANTS, ["linear_kf", "nonlinear_kf"]])
def test_hosted_is_in_process_bit_for_bit(python_fmus, fmu_path, variants):
    args = ["scenarios/paper_table2.toml", "--trials", "2"]
    for v in variants:
        args += ["--variant", v]
    # The PythonFMU runs the raw law only; the testbed's own FMU runs both.
    fmus = [fmu_path] + ([python_fmus["PdZmpController"]] if variants == RAW_VARIANTS else [])
    for fmu in fmus:
        out = {}
        for host in ["process", "in_process"]:
            r = cli("compare", *args, "--json", "--controller-fmu", fmu, "--fmu-host", host)
            assert r.returncode == 0, r.stderr
            out[host] = r.stdout
        assert out["process"] == out["in_process"], fmu


def test_a_bad_hosting_key_is_refused_with_its_line_and_range(python_fmus, tmp_path):
    body = HOSTED.format(fmu=python_fmus["MisbehavingController"], mode=0, timeout_s=-1.0)
    s = scenario(tmp_path, "badkey", body)
    r = cli("check", s)
    assert r.returncode == 2
    assert "badkey.toml:9" in r.stderr and "fmu_call_timeout_s" in r.stderr and "allowed: 0 < fmu_call_timeout_s <= 86400" in r.stderr, r.stderr
    body = HOSTED.format(fmu=python_fmus["MisbehavingController"], mode=0, timeout_s=1.0)
    s = scenario(tmp_path, "badhost", body.replace("fmu_memory_limit_mb = 1024", 'fmu_host = "elsewhere"'))
    r = cli("check", s)
    assert r.returncode == 2 and "fmu_host" in r.stderr and "process" in r.stderr, r.stderr
