"""Parameter sweeps of the FMU on dask, the pattern of fmpy's own
``parameter_variation`` example: one FMU instance per partition, reset
between runs. With a ``dask.distributed.Client`` connected, the same call
runs on a cluster (every worker needs ``balance_fmu`` installed and the FMU
file at the same path)."""

import dask.bag as db

from .fmu import BalanceControllerFMU
from .loop import closed_loop_rms


def _partition(kps, fmu_path, loop_args):
    fmu = BalanceControllerFMU(fmu_path, instance_name="sweep")
    try:
        # closed_loop_rms starts with fmu.start(), which resets the instance.
        return [(kp, closed_loop_rms(fmu, kp_per_s2=kp, **loop_args)) for kp in kps]
    finally:
        fmu.close()


def sweep_kp(fmu_path, kps, npartitions=2, scheduler="processes", **loop_args):
    """[(kp, rms_m or None)] for each Kp, sorted by Kp.

    ``scheduler`` is passed to dask's ``compute``: "processes" (the default
    of dask.bag), "threads", "synchronous", or None to use a connected
    distributed client.
    """
    bag = db.from_sequence(list(kps), npartitions=npartitions)
    results = bag.map_partitions(_partition, str(fmu_path), loop_args).compute(scheduler=scheduler)
    return sorted(results)
