"""Drive the BalanceController FMU from Python.

- :class:`BalanceControllerFMU` wraps fmpy's ``FMU2Slave``: parameters by
  name, one call per communication step.
- :class:`LinearPlant` is the robot-balance paper's plant (Eq. 12) in NumPy.
- :func:`closed_loop_rms` closes the loop plant → noisy measurement → FMU →
  plant, exactly in the order the Rust testbed does.
- :func:`sweep_kp` spreads a Kp sweep over dask partitions, one FMU instance
  per partition, reset between runs: the path past one machine.
"""

from .fmu import DIRECT_STATE_INPUTS, BalanceControllerFMU, enumerations
from .loop import closed_loop_rms
from .plant import PAPER_SIGMA, LinearPlant
from .sweep import sweep_kp

__all__ = [
    "BalanceControllerFMU",
    "DIRECT_STATE_INPUTS",
    "enumerations",
    "LinearPlant",
    "PAPER_SIGMA",
    "closed_loop_rms",
    "sweep_kp",
]
