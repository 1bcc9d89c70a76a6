"""Shared by the SSP and OSP-IS tests: step a libcosim execution built from
a system structure file and record the plant's depth."""

import numpy as np


def plant_depth(make, steps: int):
    """``make()`` builds a CosimExecution; returns plant.z after each of
    ``steps`` steps."""
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = make()
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    plant = ex.slave_index_from_instance_name("plant")
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
    z = np.empty(steps)
    for k in range(steps):
        assert ex.step()
        z[k] = observer.last_real_values(plant, [vr["z"]])[0]
    return z
