"""Benchmark: fmpy's simulate_fmu over 100 s at 10 ms steps for the
BalanceController FMU, against the PassThrough FMU (same inputs and outputs,
no computation) with the same input table, run side by side and
interleaved. Target: ours ≤ 1.2× the pass-through.

    bin/testbed fmu build --release && bin/testbed fmu build --release --model pass-through
    .venv/bin/python bench/fmu_simulate.py [--runs 7]
"""
import argparse
import pathlib
import statistics
import time

import numpy as np
from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[1]
# Every input of both FMUs; the IMU-mode ones stay 0 (direct-state mode).
INPUTS = [
    "x_cm_meas_m",
    "x_cm_dot_meas_m_per_s",
    "x_zmp_meas_m",
    "imu_pitch_rad",
    "imu_pitch_rate_rad_per_s",
    "tread_position_m",
    "tread_speed_m_per_s",
]
OUTPUTS = ["u_m_per_s", "x_cm_est_m", "x_cm_dot_est_m_per_s", "x_zmp_est_m", "nis"]


def input_table():
    t = np.arange(0, 10001) * 0.01
    rng = np.random.default_rng(1)
    table = np.zeros(len(t), dtype=[("time", np.float64)] + [(n, np.float64) for n in INPUTS])
    table["time"] = t
    table["x_cm_meas_m"] = 0.1 * np.exp(-t) + 5e-3 * rng.standard_normal(len(t))
    table["x_cm_dot_meas_m_per_s"] = -0.1 * np.exp(-t) + 5e-3 * rng.standard_normal(len(t))
    table["x_zmp_meas_m"] = 5e-3 * rng.standard_normal(len(t))
    return table


def run(path, table):
    t0 = time.perf_counter()
    result = simulate_fmu(str(path), start_time=0.0, stop_time=100.0, output_interval=0.01, input=table, output=OUTPUTS)
    elapsed = time.perf_counter() - t0
    assert len(result) == 10001
    return elapsed


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    ours = ROOT / "target/fmu/BalanceController.fmu"
    peer = ROOT / "target/fmu/PassThrough.fmu"
    table = input_table()
    run(ours, table), run(peer, table)  # warm the page cache and imports
    a, b = [], []
    for _ in range(args.runs):
        a.append(run(ours, table))
        b.append(run(peer, table))
    ma, mb = statistics.median(a), statistics.median(b)
    print(f"BalanceController: median {ma:.3f} s over {args.runs} runs (min {min(a):.3f})")
    print(f"PassThrough (peer): median {mb:.3f} s over {args.runs} runs (min {min(b):.3f})")
    print(f"ratio ours/peer: {ma / mb:.3f}x  (target <= 1.2x)")


if __name__ == "__main__":
    main()
