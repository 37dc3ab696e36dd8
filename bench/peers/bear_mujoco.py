"""Peer of `bin/bench rtf`: the BEAR chain in MuJoCo, a velocity-driven
slider (the tracked base) carrying a hinge (the body on its link), stepped
with a constant tread-speed command and nothing else in the loop.

Usage: bear_mujoco.py [--duration-s S] [--rounds N] [--dt-s H] [--u-m-per-s U]
                      [--x-cm-0-m X] [--mass-kg M] [--base-mass-kg MB]
                      [--link-length-m L] [--gravity-m-per-s2 G] [--kv-n-s-per-m KV]

Each round resets the model to the lean of --x-cm-0-m and advances it
S / H steps in one `mujoco.mj_step(m, d, nstep=...)`, so that the timed
loop runs in C and no Python runs per step. Prints one JSON object: the
best and median wall time of a round, the best per step, and the final
state of the last round (for the sanity check of tests/python).

The geometry is the testbed's (models::balance::bear): z up here instead of
y, so the hinge turns about y, a positive angle leaning the body toward +x.
The body is a point mass (inertia 1e-6 kg·m²) at the top of a massless
link; the base has the unit inertia the Rapier base has (it cannot turn, so
it does not matter). No joint damping, no contacts.
"""

import argparse
import json
import math
import statistics
import time

import mujoco


def model_xml(a):
    # implicitfast integrates the velocity actuator's damping implicitly:
    # a stiff tread-speed loop (kv·dt ≫ mass) stays stable at 1 ms.
    return f"""
<mujoco model="bear">
  <option timestep="{a.dt_s!r}" gravity="0 0 {-a.gravity_m_per_s2!r}" integrator="implicitfast">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="base">
      <joint name="slide" type="slide" axis="1 0 0" damping="0"/>
      <inertial pos="0 0 0" mass="{a.base_mass_kg!r}" diaginertia="1 1 1"/>
      <body name="body">
        <joint name="hinge" type="hinge" axis="0 1 0" pos="0 0 0" damping="0"/>
        <inertial pos="0 0 {a.link_length_m!r}" mass="{a.mass_kg!r}" diaginertia="1e-6 1e-6 1e-6"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="tread" joint="slide" kv="{a.kv_n_s_per_m!r}"/>
  </actuator>
</mujoco>
"""


def reset(m, d, a):
    mujoco.mj_resetData(m, d)
    d.qpos[1] = math.asin(a.x_cm_0_m / a.link_length_m)
    d.ctrl[0] = a.u_m_per_s
    mujoco.mj_forward(m, d)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration-s", type=float, default=100.0)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--dt-s", type=float, default=0.001)
    p.add_argument("--u-m-per-s", type=float, default=0.0)
    p.add_argument("--x-cm-0-m", type=float, default=0.1)
    p.add_argument("--mass-kg", type=float, default=100.0)
    p.add_argument("--base-mass-kg", type=float, default=50.0)
    p.add_argument("--link-length-m", type=float, default=1.0)
    p.add_argument("--gravity-m-per-s2", type=float, default=9.806)
    # The speed error decays in (base + body mass) / kv ≈ 0.15 ms, under a
    # step: as tight as Rapier's motor at factor 1e6.
    p.add_argument("--kv-n-s-per-m", type=float, default=1e6)
    a = p.parse_args()
    m = mujoco.MjModel.from_xml_string(model_xml(a))
    d = mujoco.MjData(m)
    steps = round(a.duration_s / a.dt_s)
    times = []
    for _ in range(max(a.rounds, 1)):
        reset(m, d, a)
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=steps)
        times.append(time.perf_counter() - t0)
    lean = float(d.qpos[1])
    print(json.dumps({
        "mujoco": mujoco.__version__,
        "integrator": "implicitfast",
        "steps": steps,
        "dt_s": a.dt_s,
        "rounds": len(times),
        "best_s": min(times),
        "median_s": statistics.median(times),
        "us_per_step": min(times) / steps * 1e6,
        "final": {
            "t_s": float(d.time),
            "base_x_m": float(d.qpos[0]),
            "base_speed_m_per_s": float(d.qvel[0]),
            "lean_rad": lean,
            "lean_rate_rad_per_s": float(d.qvel[1]),
            "x_cm_m": float(d.qpos[0]) + a.link_length_m * math.sin(lean),
        },
    }))


if __name__ == "__main__":
    main()
