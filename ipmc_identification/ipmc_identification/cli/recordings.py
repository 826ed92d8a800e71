"""The recordings a CLI is given, read and prepared for the model (calibrate, diagnose)."""
import sys
from typing import List, Sequence, Set

from ipmc_recordings.loading import load_recording

from ..calibration.predictions import RecordingModel


def recording_models(paths: Sequence[str], taken: Set[str], tool: str) -> List[RecordingModel]:
    """Each path (a bag or a CSV recording) as a RecordingModel named after the recording,
    made unique among `taken` (which it extends) by a suffix _2, _3, ...; the readers'
    warnings go to stderr led by the tool's name."""
    out = []
    for path in paths:
        recording, name, warnings = load_recording(path)
        for warning in warnings:
            print(f'{tool}: {warning}', file=sys.stderr)
        unique, n = name, 2
        while unique in taken:
            unique, n = f'{name}_{n}', n + 1
        taken.add(unique)
        out.append(RecordingModel.of(unique, recording))
    return out
