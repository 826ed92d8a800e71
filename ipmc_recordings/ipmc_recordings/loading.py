"""Any recording on disk, by its path (pure): an experiment bag (live or imported) or a CSV
recording not yet imported (NAME, NAME.csv or NAME.yaml)."""
import pathlib
from typing import List, Tuple

import yaml

from .bag_recording import read_bag_recording
from .bags import BagError
from .csv_format import files_of, read_csv_recording
from .recording import Recording


def is_bag(path) -> bool:
    return (pathlib.Path(path) / 'metadata.yaml').is_file()


def is_csv_recording(path) -> bool:
    """NAME.yaml with a `recording:` section beside it (the ipmc-csv-1 metadata file)."""
    yaml_path, _ = files_of(path)
    if not yaml_path.is_file():
        return False
    try:
        document = yaml.safe_load(yaml_path.read_text())
    except (OSError, yaml.YAMLError):
        return False
    return isinstance(document, dict) and isinstance(document.get('recording'), dict)


def load_recording(path) -> Tuple[Recording, str, List[str]]:
    """(the recording, its name, warnings of reading it) of a bag or a CSV recording; the
    name is the bag's folder or the CSV's stem."""
    path = pathlib.Path(path)
    if is_bag(path):
        return read_bag_recording(path), path.name, []
    if is_csv_recording(path):
        recording, warnings = read_csv_recording(path)
        return recording, files_of(path)[0].stem, warnings
    raise BagError(f"'{path}' is neither an experiment bag (a folder with metadata.yaml) "
                   'nor a CSV recording (NAME.yaml with a recording: section)')
