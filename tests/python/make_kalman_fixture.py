"""Writes tests/fixtures/kalman_gain_paper.json: the steady-state Kalman filter
of the robot-balance paper's appendix, computed independently of our Rust code
with SciPy's `solve_discrete_are` (Schur method).

MATLAB's `[kalmf, L, P, M] = kalman(Plant2, Q, R)` for the discrete plant
x[k+1] = A x + B u + G w, y = C x + v returns
    P = the stabilising solution of P = A P A' - A P C' (C P C' + R)^-1 C P A' + G Q G'
    L = A P C' (C P C' + R)^-1
    M = P C' (C P C' + R)^-1
and so does this script, for all three states measured and for the CM velocity
unmeasured. Run:  python tests/python/make_kalman_fixture.py
"""
import json
import math
import pathlib

import numpy as np
import scipy.linalg

DT = 0.01
M_KG = 100.0
FZ_N = 1000.0
Z_CM_M = 1.0
Q = 1e-9
R = (1.848 / 6 * math.pi / 180) ** 2

A = np.array([[1, DT, 0], [DT * FZ_N / (M_KG * Z_CM_M), 1, -DT * FZ_N / (M_KG * Z_CM_M)], [0, 0, 1.0]])
G = np.array([[0.0], [0.0], [DT]])


def kalman(rows, r_diag):
    C = np.eye(3)[rows]
    Rn = np.diag(r_diag)
    P = scipy.linalg.solve_discrete_are(A.T, C.T, G @ G.T * Q, Rn)
    S = C @ P @ C.T + Rn
    L = A @ P @ C.T @ np.linalg.inv(S)
    Mg = P @ C.T @ np.linalg.inv(S)
    residual = A @ P @ A.T - A @ P @ C.T @ np.linalg.inv(S) @ C @ P @ A.T + G @ G.T * Q - P
    return {
        "measured_rows": rows,
        "r_diag": list(r_diag),
        "P": P.tolist(),
        "L": L.tolist(),
        "M": Mg.tolist(),
        "residual_norm": float(np.linalg.norm(residual)),
    }


def fixture():
    return {
        "generator": "tests/python/make_kalman_fixture.py, scipy.linalg.solve_discrete_are",
        "scipy_version": scipy.__version__,
        "dt_s": DT,
        "mass_kg": M_KG,
        "vertical_force_n": FZ_N,
        "z_cm_m": Z_CM_M,
        "q": Q,
        "cases": {
            "all_states": kalman([0, 1, 2], [R, R, R]),
            "no_velocity": kalman([0, 2], [R, R]),
            "impact_raised_r": kalman([0, 1, 2], [(10 * math.pi / 180) ** 2, R, R]),
        },
    }


PATH = pathlib.Path(__file__).resolve().parents[1] / "fixtures" / "kalman_gain_paper.json"

if __name__ == "__main__":
    PATH.write_text(json.dumps(fixture(), indent=2) + "\n")
    print(f"wrote {PATH}")
