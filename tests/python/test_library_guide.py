"""The Python chapter of the guide (docs/src/python.md) and the README's
Python example run as written: their ```python blocks in order, in one
namespace each, from the repository's root, with what their comments
promise."""

import contextlib
import io
import os
import re

from conftest import ROOT

GUIDE = ROOT / "docs" / "src" / "python.md"


def run_blocks(page):
    """Runs the page's Python blocks; returns their namespace and output."""
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), re.S)
    namespace = {}
    out = io.StringIO()
    here = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out):
            for block in blocks:
                exec(compile(block, str(page), "exec"), namespace)
    finally:
        os.chdir(here)
    return len(blocks), namespace, out.getvalue()


def test_the_readme_python_example_runs_as_written():
    n, namespace, _ = run_blocks(ROOT / "README.md")
    assert n == 1
    assert namespace["kf"].rms_m < namespace["table"].set_index("variant").rms_m["rapier_raw"]
    assert len(namespace["swept"]) == 3 * 2 * 4


def test_the_python_chapter_runs_as_written():
    n, namespace, text = run_blocks(GUIDE)
    assert n >= 5
    # What the comments say the blocks print.
    assert "plant.dt_s | override `plant.dt_s` = -0.001: -0.001 is out of range; allowed: 0 < dt_s <= 1" in text
    assert namespace["bear"].kind == "balance" and namespace["run"].fell is False
    limits = namespace["limits"].set_index("variant").survived_n_s
    assert round(limits["pd_kf"]) == 148 and round(limits["mpc_kf"]) == 196
    assert abs(namespace["report"]["params"]["white_noise"] / 1e-3 - 1) < 0.05
    assert namespace["folder"].joinpath("timeseries.csv").is_file()
    assert sorted(p.name for p in namespace["mcap_folder"].iterdir()) == ["cm_position.svg", "run.mcap", "summary.json"]
    assert len(namespace["swept"]) == 3 * 2 * 2
