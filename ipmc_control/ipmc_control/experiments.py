"""Experiments on disk, whatever made them (pure: reads bags through ipmc_recordings): a live
bag (plant_sim or the driver), an imported bag (import_csv), or a lab CSV recording not yet
imported (NAME.yaml + NAME.csv). Each loads as one Experiment: its Recording, the controller's
LoopRecord when it ran closed loop, and the bag's description.
"""
from dataclasses import dataclass, field
import pathlib
from typing import List, Optional, Union

from ipmc_recordings.bag_recording import (
    device_recording_of,
    is_device_run,
    metadata_of,
    recording_of,
)
from ipmc_recordings.bags import BagError, read_experiment
from ipmc_recordings.csv_format import (
    DEVICE_FORMAT,
    csv_format_of,
    files_of,
    read_csv_recording,
    read_device_csv,
)
from ipmc_recordings.loading import is_bag, is_csv_recording
from ipmc_recordings.recording import DeviceRecording, Recording

from .loop_record import LoopRecord
from .recorded_loops import loop_record_of


@dataclass(frozen=True)
class Experiment:
    path: pathlib.Path
    id: str
    recording: Union[Recording, DeviceRecording]   # a device's run: every strip, the shaft
    loop: Optional[LoopRecord]            # None: open loop (no reference)
    metadata: dict = field(default_factory=dict)
    warnings: tuple = ()                  # of reading it (a CSV's gaps, unknown columns)

    @property
    def is_device(self) -> bool:
        """A run of a device of several strips (the stepper motor), not one strip's."""
        return isinstance(self.recording, DeviceRecording)

    @property
    def source(self) -> str:
        """'plant_sim', 'driver', 'csv' (a CSV file) or 'import' (its bag)."""
        info = self.recording.info
        if info.source == 'csv' and is_bag(self.path):
            return 'import'
        return info.source


def _loop_of_csv(recording: Recording) -> Optional[LoopRecord]:
    if not recording.measured('reference_m'):
        return None
    t = recording.time_s
    return LoopRecord(t - t[0], recording.reference_m, recording.displacement_m,
                      recording.input_voltage_v, [False] * len(recording),
                      recording.info.source_file)


def load_experiment(path) -> Experiment:
    """The experiment of a bag folder or of a CSV recording (its stem, .csv or .yaml)."""
    path = pathlib.Path(path)
    if is_bag(path):
        data = read_experiment(path)
        meta = metadata_of(data)
        if is_device_run(data):
            return Experiment(path, str(meta.get('experiment_id', path.name)),
                              device_recording_of(data, path), None, meta)
        recording = recording_of(data, path)
        return Experiment(path, str(meta.get('experiment_id', path.name)), recording,
                          loop_record_of(data, path), meta)
    if is_csv_recording(path):
        yaml_path, _ = files_of(path)
        if csv_format_of(path) == DEVICE_FORMAT:
            device, warnings = read_device_csv(path)
            return Experiment(yaml_path.with_suffix(''), yaml_path.stem, device, None, {},
                              tuple(warnings))
        recording, warnings = read_csv_recording(path)
        return Experiment(yaml_path.with_suffix(''), yaml_path.stem, recording,
                          _loop_of_csv(recording), {}, tuple(warnings))
    raise BagError(f"'{path}' is neither an experiment bag (a folder with metadata.yaml) "
                   'nor a CSV recording (NAME.yaml with a recording: section)')


def find_experiments(folder) -> List[pathlib.Path]:
    """Every bag and CSV recording under `folder`, sorted by path. A CSV recording that
    has been imported is listed where its bag is, and where its CSV is: both are on disk."""
    folder = pathlib.Path(folder)
    if not folder.is_dir():
        raise BagError(f"'{folder}' is not a folder")
    bags = sorted(p.parent for p in folder.rglob('metadata.yaml'))
    stems = sorted(p.with_suffix('') for p in folder.rglob('*.yaml')
                   if p.name != 'metadata.yaml' and p.with_suffix('.csv').is_file()
                   and is_csv_recording(p))
    return sorted(bags + stems)
