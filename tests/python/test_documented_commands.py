"""Every command the README and the guide in docs/ show, every example script,
and every command a scenario file's header suggests runs as written.

The shell blocks run in order, the README's first and then each chapter's of
docs/src in SUMMARY.md's order, in one scratch folder that sees the
repository's `scenarios/` and `target/` (so `runs/` lands in the scratch),
because later commands read what earlier ones wrote (`characterize` after
`run`, a chapter after the README). A command shown on more than one page
runs once, where it is first shown. A command whose comment says "(exits 2)"
is meant to show an error and must exit 2; every other must exit 0, and none
may print a traceback or a panic.

What is not run as written, and why:
- `bin/test-all`: it is the test suite this file belongs to.
- `compare` and `push-limit` run with `--trials 1` (`SHORTENED`): they are
  studies over seeded trials (the whole README took ≈2 min with them as
  written); one trial runs every variant through the same code, and the
  figures of the full studies are the closed-loop tests' to check.
- `allan_static_30h` runs for 3 h instead of 30 (`SHORTENED_SCENARIOS`): 30
  h is 10.8 M rows and 1.2 GB of CSV; its commands are the 3-h ones'.
- A scenario header whose every command the README or docs/ also show is
  run once, with theirs.
The examples on "your own" recordings (`my_log.csv`, `my_rig.csv`) run on
files this test makes from the testbed's own runs (see `FIXTURES`).
"""

import os
import re
import shlex
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

#: Commands run elsewhere, with the reason.
NOT_RUN = {"bin/test-all": "it is the test suite this test belongs to"}


def shell_lines(markdown):
    """(command, expected exit code) for each line of every ```sh block."""
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", markdown, re.S):
        for line in block.splitlines():
            command, _, comment = line.partition("  #")
            command = command.strip()
            if command:
                lines.append((command, 2 if "(exits 2)" in comment else 0))
    return lines


#: Subcommands that run studies over trials, and what shortens them.
SHORTENED = {"compare": "--trials 1", "push-limit": "--trials 1"}

#: Scenarios too long to run in the suite, and the duration they run for.
SHORTENED_SCENARIOS = {"allan_static_30h": 10_800.0}


def shortened(command):
    """`command` with `SHORTENED`'s option added to each of its studies."""
    parts = []
    for part in command.split("&&"):
        words = part.split()
        # The subcommand: the word after the program's name.
        at = next((i for i, w in enumerate(words) if w.endswith("testbed")), None)
        sub = words[at + 1] if at is not None and at + 1 < len(words) else None
        if sub in SHORTENED and "--trials" not in words:
            part = part.rstrip() + " " + SHORTENED[sub] + " "
        parts.append(part)
    return "&&".join(parts).strip()


def scratch_folder(tmp_path):
    """A folder that sees the repository's scenarios (the long ones
    shortened), build outputs and test fixtures."""
    (tmp_path / "target").symlink_to(ROOT / "target")
    # The test fixtures the README builds from (a PythonFMU controller).
    (tmp_path / "tests").symlink_to(ROOT / "tests")
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    for path in (ROOT / "scenarios").iterdir():
        duration_s = SHORTENED_SCENARIOS.get(path.stem)
        if duration_s is None:
            (scenarios / path.name).symlink_to(path)
            continue
        text, n = re.subn(r"(?m)^duration_s = .*$", f"duration_s = {duration_s}", path.read_text())
        assert n == 1, f"{path.name}: no top-level duration_s to shorten"
        (scenarios / path.name).write_text(text)
    return tmp_path


def run_line(command, cwd, env=None):
    # bin/ and .venv/ are the repository's: the command runs there, its
    # relative paths in the scratch folder.
    command = re.sub(r"(?<![\w/.])bin/", f"{ROOT}/bin/", command)
    command = command.replace(".venv/bin/python", sys.executable)
    return subprocess.run(["bash", "-c", command], cwd=cwd, capture_output=True, text=True, env=env)


def check(result, command, expected):
    problems = [text for text in ("Traceback", "panicked") if text in result.stderr]
    assert result.returncode == expected and not problems, (
        f"`{command}` exited {result.returncode} (expected {expected}){' with ' + ', '.join(problems) if problems else ''}\n"
        f"stdout: {result.stdout[-2000:]}\nstderr: {result.stderr[-2000:]}"
    )


def make_my_log(folder):
    """`my_log.csv`: a gyro column `gz` sampled at 200 Hz (white noise and a
    bias random walk), as a user's own log might be."""
    rng = np.random.default_rng(1)
    n = 20_000
    gz = 0.05 * rng.standard_normal(n) + np.cumsum(1e-4 * rng.standard_normal(n))
    np.savetxt(folder / "my_log.csv", np.column_stack([np.arange(n) / 200.0, gz]), delimiter=",", header="t,gz", comments="")


def make_my_rig(folder):
    """`my_rig.csv`: the static sweep's recording under a user's own column
    names."""
    text = (folder / "runs" / "static_sweep" / "timeseries.csv").read_text()
    header, rest = text.split("\n", 1)
    renamed = {"theta_true_deg": "encoder_true", "theta_imu_deg": "imu_deg", "theta_encoder_deg": "enc_deg"}
    header = ",".join(renamed.get(c, c) for c in header.split(","))
    (folder / "my_rig.csv").write_text(header + "\n" + rest)


#: Files a documented command reads that no page makes, by name.
FIXTURES = {"my_log.csv": make_my_log, "my_rig.csv": make_my_rig}

DOCS = ROOT / "docs" / "src"


def documented_pages():
    """README.md, then the guide's chapters in SUMMARY.md's order."""
    summary = (DOCS / "SUMMARY.md").read_text()
    chapters = re.findall(r"\]\(([^)#\s]+\.md)\)", summary)
    assert chapters, "docs/src/SUMMARY.md lists no chapter"
    return [ROOT / "README.md", *(DOCS / c for c in chapters)]


def documented_commands():
    """(page, command, expected exit code) of every page's shell blocks in
    order, each command once: where it is first shown."""
    seen = set()
    commands = []
    for page in documented_pages():
        for command, expected in shell_lines(page.read_text()):
            if command not in seen:
                seen.add(command)
                commands.append((page.relative_to(ROOT).as_posix(), command, expected))
    return commands


def test_every_documented_command_runs_as_written(tmp_path):
    folder = scratch_folder(tmp_path)
    ran = {}
    for page, command, expected in documented_commands():
        if command in NOT_RUN:
            continue
        # Outputs a page sends to /tmp go to the scratch folder, so a
        # second run of the test does not meet the first one's folder.
        command = command.replace("/tmp/runs", str(folder / "tmp_runs"))
        for name, make in FIXTURES.items():
            if name in command and not (folder / name).exists():
                make(folder)
        check(run_line(shortened(command), folder), f"{page}: {command}", expected)
        ran[page] = ran.get(page, 0) + 1
    assert ran.get("README.md", 0) >= 10, f"only {ran.get('README.md', 0)} README commands found: did the blocks move?"
    assert sum(ran.values()) >= 35, f"only {sum(ran.values())} documented commands found: did the blocks move? {ran}"


def test_every_page_with_commands_is_run():
    # A chapter left out of SUMMARY.md would have its commands left out
    # here: every page of docs/src with a shell block is one of the pages.
    pages = set(documented_pages())
    for path in DOCS.rglob("*.md"):
        if shell_lines(path.read_text()):
            assert path in pages, f"{path.relative_to(ROOT)} has shell commands but is not in SUMMARY.md"


def scenario_header_commands(path):
    """The `testbed …` (and `bench …`) commands in a scenario file's header
    comment."""
    commands = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        m = re.match(r"#\s+((?:testbed|bench)\s.*?)(\s+#.*)?$", line)
        if m:
            commands.append("bin/" + m.group(1).strip())
    return commands


SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


DOCUMENTED_COMMANDS = {command for _, command, _ in documented_commands()}


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_scenario_header_command_runs(path, tmp_path):
    folder = scratch_folder(tmp_path)
    commands = scenario_header_commands(path)
    # Later commands may read an earlier one's output: all run, unless the
    # README and docs/ run every one of them.
    if all(c in DOCUMENTED_COMMANDS for c in commands):
        return
    for command in commands:
        check(run_line(shortened(command), folder), command, 0)


def test_shortening_adds_one_trial_to_studies_only():
    assert shortened("bin/testbed compare a.toml") == "bin/testbed compare a.toml --trials 1"
    assert shortened("bin/testbed compare a.toml --trials 3") == "bin/testbed compare a.toml --trials 3"
    assert shortened("bin/testbed run a.toml && bin/testbed push-limit b.toml") == (
        "bin/testbed run a.toml && bin/testbed push-limit b.toml --trials 1"
    )
    assert shortened("bin/testbed run a.toml --variant compare") == "bin/testbed run a.toml --variant compare"


def test_every_scenario_documents_how_to_run_it():
    for path in SCENARIOS:
        assert scenario_header_commands(path), f"{path.name}: its header names no `testbed` (or `bench`) command"


EXAMPLES = sorted((ROOT / "python" / "examples").glob("*.py"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_every_example_runs_as_a_script(path, fmu_path, tmp_path):
    # As the docs run them: the interpreter of .venv, a fresh process.
    result = subprocess.run(
        [sys.executable, str(path), str(fmu_path)], cwd=tmp_path, capture_output=True, text=True, env=dict(os.environ)
    )
    check(result, shlex.join([sys.executable, str(path), str(fmu_path)]), 0)
    assert result.stdout.strip(), f"{path.name} printed nothing"
