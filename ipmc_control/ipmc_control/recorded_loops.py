"""The controller's samples of an experiment bag as a LoopRecord (reads bags through
ipmc_recordings; the loop record itself stays free of them)."""
from ipmc_recordings.bags import BagError, read_experiment
import numpy as np

from .loop_record import LoopRecord, saturation


def read_loop_record(path) -> LoopRecord:
    """The controller's samples of an experiment bag, in experiment order."""
    topic = '/controller_state'
    ctrl = read_experiment(path, [topic]).topics.get(topic)
    if not ctrl:
        raise BagError(f"'{path}' holds no controller states")
    order = np.argsort(ctrl['experiment_sample'], kind='stable')
    stamps = ctrl['stamp_s'][order]
    limited = (ctrl['actuator_limited'][order] if 'actuator_limited' in ctrl
               else np.zeros(order.size, bool))          # bags of before the field
    return LoopRecord(stamps - stamps[0], ctrl['reference'][order],
                      ctrl['measurement'][order], ctrl['output'][order],
                      saturation(ctrl['saturated'][order], limited), str(path))
