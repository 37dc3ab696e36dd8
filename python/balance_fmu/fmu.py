"""The BalanceController FMU behind a small Python interface (fmpy)."""

import shutil

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

#: The ``estimator`` enumeration of the FMU (its EstimatorKind type).
ESTIMATOR = {"raw": 1, "steady_state_kf": 2, "time_varying_kf": 3}
#: The ``measurement_mode`` enumeration (MeasurementMode).
MEASUREMENT_MODE = {"direct_states": 1, "imu_odometry": 2}

INPUTS = ("x_cm_meas_m", "x_cm_dot_meas_m_per_s", "x_zmp_meas_m")
OUTPUTS = (
    "u_m_per_s",
    "x_cm_est_m",
    "x_cm_dot_est_m_per_s",
    "x_zmp_est_m",
    "x_zmp_des_m",
    "x_cm_dd_des_m_per_s2",
    "innovation_x_cm_m",
    "innovation_x_cm_dot_m_per_s",
    "innovation_x_zmp_m",
    "nis",
)


class BalanceControllerFMU:
    """One instance of the FMU, unpacked into a temporary folder.

    ``start(**parameters)`` resets the instance, sets parameters by name and
    initializes it at t = 0; ``step(t, h, y)`` sets the measurement ``y``
    (x_cm, x_cm_dot, x_zmp), steps, and returns the tread-speed command.
    """

    def __init__(self, path, instance_name="balance"):
        self.path = str(path)
        self.model = read_model_description(self.path)
        self._unzipdir = extract(self.path)
        self.variables = {v.name: v for v in self.model.modelVariables}
        self.slave = FMU2Slave(
            guid=self.model.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=self.model.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.slave.instantiate()
        self._in = [self.variables[n].valueReference for n in INPUTS]
        self._out = [self.variables[n].valueReference for n in OUTPUTS]
        self._u = self._out[0]

    def vr(self, name):
        return self.variables[name].valueReference

    def set_parameters(self, **parameters):
        """Sets parameters by name; enumerations take their item name too."""
        for name, value in parameters.items():
            v = self.variables.get(name)
            if v is None:
                raise KeyError(f"the FMU has no variable {name!r}")
            if name == "estimator" and isinstance(value, str):
                value = ESTIMATOR[value]
            if name == "measurement_mode" and isinstance(value, str):
                value = MEASUREMENT_MODE[value]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.slave.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.slave.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: unsupported type {v.type}")

    def start(self, **parameters):
        """Reset, set ``parameters``, initialize; returns the first command."""
        self.slave.reset()
        self.slave.setupExperiment(startTime=0.0)
        self.set_parameters(**parameters)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        return self.slave.getReal([self._u])[0]

    def step(self, t, h, y):
        """Measurement ``y`` in, one communication step, command out."""
        self.slave.setReal(self._in, [float(y[0]), float(y[1]), float(y[2])])
        self.slave.doStep(t, h)
        return self.slave.getReal([self._u])[0]

    def outputs(self):
        return dict(zip(OUTPUTS, self.slave.getReal(self._out)))

    def close(self):
        try:
            self.slave.terminate()
        except FMICallException:
            # A failed call left the instance in the error state, where FMI
            # 2.0 §2.1.6 forbids fmi2Terminate; freeing it is still allowed.
            pass
        self.slave.freeInstance()
        shutil.rmtree(self._unzipdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
