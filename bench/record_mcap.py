"""What `--record mcap` costs a run (issue #26): the same `testbed run`
with and without it, alternated so that both see the same machine, and the
median of each. Peer: the run recording its CSV only.

    .venv/bin/python bench/record_mcap.py --runs 10
    .venv/bin/python bench/record_mcap.py --runs 5 --all --jobs default   # every variant on every core
    .venv/bin/python bench/record_mcap.py --runs 20 --scenario scenarios/nav_redundancy.toml --variant extended_10
"""

import argparse
import pathlib
import statistics
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--scenario", default="scenarios/bear_impact.toml")
    p.add_argument("--variant", action="append", default=None)
    p.add_argument("--all", action="store_true", help="every variant of the scenario (default: imu_imm)")
    p.add_argument("--jobs", default="1", help="testbed run --jobs N, or `default` (every core)")
    p.add_argument("--testbed", default=str(ROOT / "target" / "release" / "testbed"))
    a = p.parse_args()
    variants = a.variant or ([] if a.all else ["imu_imm"])
    jobs = [] if a.jobs == "default" else ["--jobs", a.jobs]
    times = {"csv": [], "csv+mcap": []}
    with tempfile.TemporaryDirectory() as out:
        for _ in range(a.runs):
            for mode, extra in (("csv", []), ("csv+mcap", ["--record", "mcap"])):
                args = [a.testbed, "run", a.scenario, "--out", out, "--overwrite", *jobs, *extra]
                for v in variants:
                    args += ["--variant", v]
                start = time.perf_counter()
                subprocess.run(args, check=True, capture_output=True, cwd=ROOT)
                times[mode].append(time.perf_counter() - start)
    base, mcap = statistics.median(times["csv"]), statistics.median(times["csv+mcap"])
    print(f"{a.scenario} {' '.join(variants) or 'every variant'} (jobs {a.jobs}): {a.runs} runs each, alternated")
    print(f"  csv only      median {base:.3f} s (min {min(times['csv']):.3f})")
    print(f"  csv + mcap    median {mcap:.3f} s (min {min(times['csv+mcap']):.3f})")
    print(f"  mcap costs    {100 * (mcap / base - 1):+.1f} % of the run's wall time")


if __name__ == "__main__":
    main()
