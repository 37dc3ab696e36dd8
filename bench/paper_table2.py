"""Benchmark: the paper_table2 grid of the paper's law (its 11 PD variants ×
10 trials of 100 s), ours (`testbed compare`, release) against a NumPy port
of the paper's appendix (bench/peers/paper_table2_numpy.py), run side by side
on this machine. The scenario's MPC variants are left out: the peer has no
MPC.

    cargo build --release -p testbed
    .venv/bin/python bench/paper_table2.py [--runs 20] [--peer-runs 1]
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def timed(cmd):
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout
    return time.perf_counter() - t0, json.loads(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20, help="runs of ours")
    ap.add_argument("--peer-runs", type=int, default=1, help="runs of the NumPy peer (≈1 min each)")
    args = ap.parse_args()
    peer_cmd = [sys.executable, "bench/peers/paper_table2_numpy.py", "--json"]
    ours, peer = [], []
    # The peer's variants name ours: the grid both run.
    w, peer_json = timed(peer_cmd)
    peer.append(w)
    ours_cmd = [str(ROOT / "target/release/testbed"), "compare", "scenarios/paper_table2.toml", "--json"]
    for r in peer_json["rows"]:
        ours_cmd += ["--variant", r["variant"]]
    # Interleave so that load on this shared machine hits both alike.
    for i in range(max(args.runs, args.peer_runs)):
        if 0 < i < args.peer_runs:
            w, peer_json = timed(peer_cmd)
            peer.append(w)
        if i < args.runs:
            w, ours_json = timed(ours_cmd)
            ours.append(w)
    o, p = statistics.median(ours), statistics.median(peer)
    print(f"ours  testbed compare (release): median {o:.4f} s over {len(ours)} runs (min {min(ours):.4f})")
    print(f"peer  NumPy port of appendix A : median {p:.2f} s over {len(peer)} runs")
    print(f"ratio peer/ours: {p / o:.0f}x")
    print()
    print(f"{'variant':<28} {'ours rms_m':>12} {'peer rms_m':>12}")
    peer_rows = {r["variant"]: r for r in peer_json["rows"]}
    for r in ours_json["rows"]:
        q = peer_rows[r["variant"]]
        fmt = lambda v: "fell" if v is None else f"{v:.3e}"
        print(f"{r['variant']:<28} {fmt(r['rms_m']):>12} {fmt(q['rms_m']):>12}")


if __name__ == "__main__":
    main()
