"""The controller's samples of an experiment bag as a LoopRecord (reads bags through
ipmc_recordings; the loop record itself stays free of them)."""
from typing import Optional

from ipmc_recordings.bags import BagError, ExperimentData, read_experiment
import numpy as np

from .loop_record import LoopRecord, saturation

TOPIC = '/controller_state'


def read_loop_record(path) -> LoopRecord:
    """The controller's samples of an experiment bag, in experiment order."""
    record = loop_record_of(read_experiment(path, [TOPIC]), path)
    if record is None:
        raise BagError(f"'{path}' holds no controller states")
    return record


def loop_record_of(data: ExperimentData, path) -> Optional[LoopRecord]:
    """The controller's samples of a bag already read; None for an open-loop bag."""
    ctrl = data.topics.get(TOPIC)
    if not ctrl:
        return None
    order = np.argsort(ctrl['experiment_sample'], kind='stable')
    stamps = ctrl['stamp_s'][order]
    limited = (ctrl['actuator_limited'][order] if 'actuator_limited' in ctrl
               else np.zeros(order.size, bool))          # bags of before the field
    return LoopRecord(stamps - stamps[0], ctrl['reference'][order],
                      ctrl['measurement'][order], ctrl['output'][order],
                      saturation(ctrl['saturated'][order], limited), str(path))
