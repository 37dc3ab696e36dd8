"""The peer of `testbed compare scenarios/paper_table2.toml`: a straightforward
NumPy port of the robot-balance paper's appendix A (its `pendsim`, `ComputeU`
and the `kalman`/`lsim` loop), run over the same grid of variants × trials.

It is a benchmark peer and a cross-check, not part of the product: its RMS
figures should agree with ours to within trial noise (different RNGs).

    .venv/bin/python bench/peers/paper_table2_numpy.py [--trials N] [--json]
"""
import argparse
import json
import math
import sys
import time

import numpy as np
import scipy.linalg

DT, CDT, M, KZ, Q = 0.01, 0.1, 100.0, 1000.0, 1e-9
L_M, G = 1.0, 9.806
R = (1.848 / 6 * math.pi / 180) ** 2
KP, KV, K1 = 8.0, 5.0, 10.0
A = np.array([[1, DT, 0], [DT * KZ / M, 1, -KZ / M * DT], [0, 0, 1.0]])
B = np.array([0, 0, DT])
GW = np.array([[0], [0], [DT]])

# name: (truth, estimator, velocity measured, noise, impact offset, R on x_cm)
GRID = {
    "linear_raw": ("linear", "raw", True, "gauss", 0.0, R),
    "linear_kf": ("linear", "kf", True, "uniform", 0.0, R),
    "nonlinear_raw": ("nonlinear", "raw", True, "gauss", 0.0, R),
    "nonlinear_kf": ("nonlinear", "kf", True, "gauss", 0.0, R),
    "linear_kf_no_velocity": ("linear", "kf", False, "gauss", 0.0, R),
    "nonlinear_kf_no_velocity": ("nonlinear", "kf", False, "gauss", 0.0, R),
    "nonlinear_raw_no_velocity": ("nonlinear", "raw", False, "gauss", 0.0, R),
    "impact_kf": ("nonlinear", "kf", True, "gauss", 0.1736, R),
    "impact_kf_raised_r": ("nonlinear", "kf", True, "gauss", 0.1736, (10 * math.pi / 180) ** 2),
    "linear_kf_gaussian": ("linear", "kf", True, "gauss", 0.0, R),
    "nonlinear_time_varying_kf": ("nonlinear", "tvkf", True, "gauss", 0.0, R),
}


def compute_u(x):
    acc = KP * (0 - x[0]) - KV * x[1]
    return K1 * (-(M / KZ) * acc + x[0] - x[2])


def pendsim(u, u_last, x_last):
    n = len(u)
    xzd = u.copy()
    xzd[0] = u_last
    fx = np.concatenate([np.diff(xzd / DT), [0.0]]) * M
    j = M * L_M**2
    th = np.zeros(n)
    thd = np.zeros(n)
    th[0] = math.acos((x_last[0] - x_last[2]) / L_M)
    thd[0] = (x_last[1] - u_last) / (-L_M * math.sin(th[0]))
    for i in range(n - 1):
        tdd = (-M * G * L_M * math.cos(th[i]) + fx[i] * L_M * math.sin(th[i])) / j
        thd[i + 1] = thd[i] + tdd * DT
        th[i + 1] = th[i] + thd[i + 1] * DT
    xz = np.concatenate([[0.0], np.cumsum((u[1:] + u[:-1]) / 2)]) * DT + x_last[2]
    xc = xz + L_M * np.cos(th)
    xcd = np.concatenate([[u_last], u[1:]]) - L_M * thd * np.sin(th)
    return np.stack([xc, xcd, xz], 1)


def linsim(u, x_last):
    x = np.zeros((len(u), 3))
    x[0] = x_last
    for i in range(len(u) - 1):
        x[i + 1] = A @ x[i] + B * u[i]
    return x


def trial(seed, truth, est, vel, noise, offset, r_cm, duration_s=100.0):
    rng = np.random.default_rng(seed)
    idx = [0, 1, 2] if vel else [0, 2]
    C = np.eye(3)[idx]
    Rm = np.diag([r_cm] + [R] * (len(idx) - 1))
    P = scipy.linalg.solve_discrete_are(A.T, C.T, GW @ GW.T * Q, Rm)
    S = C @ P @ C.T + Rm
    Lg = A @ P @ C.T @ np.linalg.inv(S)
    Pt = np.eye(3) * 1e-2
    x = np.array([0.1, 0.0, 0.0])
    xe = x.copy()
    yl = x.copy()
    nper = int(round(CDT / DT))
    u_last = 0.0
    xs = [x[0]]
    for _ in range(int(round(duration_s / CDT))):
        u = compute_u(yl if est == "raw" else xe)
        uu = np.full(nper + 1, u)
        X = pendsim(uu, u_last, x) if truth == "nonlinear" else linsim(uu, x)
        e = rng.standard_normal(X.shape) if noise == "gauss" else rng.random(X.shape) - 0.5
        Y = X + e * math.sqrt(R)
        Y[:, 0] += offset
        for i in range(nper):
            y = Y[i][idx]
            if est == "raw":
                yl = Y[i].copy()
                if not vel:
                    yl[1] = (Y[i, 0] - (Y[i - 1, 0] if i else xs[-1])) / DT
            elif est == "kf":
                xe = A @ xe + B * u + Lg @ (y - C @ xe)
            else:
                St = C @ Pt @ C.T + Rm
                K = Pt @ C.T @ np.linalg.inv(St)
                xp = xe + K @ (y - C @ xe)
                Pp = (np.eye(3) - K @ C) @ Pt
                xe = A @ xp + B * u
                Pt = A @ Pp @ A.T + GW @ GW.T * Q
        if np.abs(X[:, 0] - X[:, 2]).max() > L_M * 0.5:
            return None
        u_last = u
        x = X[-1]
        xs.extend(X[1:, 0])
    xs = np.array(xs)
    t = np.arange(len(xs)) * DT
    return float(np.sqrt(np.mean(xs[t >= 5 - 1e-9] ** 2)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = []
    for name, spec in GRID.items():
        per = [trial(s, *spec) for s in range(args.trials)]
        ok = [r for r in per if r is not None]
        rows.append({"variant": name, "rms_m": sum(ok) / len(ok) if ok else None, "fell_trials": len(per) - len(ok)})
    wall = time.perf_counter() - t0
    if args.json:
        json.dump({"rows": rows, "wall_s": wall}, sys.stdout)
    else:
        for r in rows:
            print(f"{r['variant']:<28} {r['rms_m']!s:>24} fell {r['fell_trials']}")
        print(f"wall {wall:.2f} s")


if __name__ == "__main__":
    main()
