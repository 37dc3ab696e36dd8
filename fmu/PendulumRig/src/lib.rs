//! The `PendulumRig` shared library: the FMI 2.0 and FMI 3.0 exports for
//! [`fmu::pendulum_rig::PendulumRigModel`]. `testbed fmu build --model
//! pendulum-rig` packs it.
#![allow(non_snake_case)]

fmu::fmi2_exports!(fmu::pendulum_rig::PendulumRigModel);
fmu::fmi3_exports!(fmu::pendulum_rig::PendulumRigModel);
