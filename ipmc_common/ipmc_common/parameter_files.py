"""ROS 2 parameter files (`node: ros__parameters: ...`), and experiment files laid over a
base (pure).

An experiment file names the files it is laid over in its `rig` section:

    rig:
      ros__parameters:
        base_files: [simulated_rig.yaml]     # relative to this file; the first lies lowest

The nodes of a run get every file of the chain in order (`--params-file BASE --params-file
EXPERIMENT`), and rcl lets a later file's value win, parameter by parameter: nested
mappings merge key by key, anything else (numbers, strings, lists) is replaced whole.
`load_document` merges the same chain the same way for the tools that read the files
themselves (the job CLIs, the device emulator, the offline studies).
"""
import pathlib
from typing import Dict, List

import yaml

from .errors import ConfigError

BASE_SECTION = 'rig'        # the section that names the base files, read by rig.sh and here
BASE_KEY = 'base_files'


def read_yaml_file(path, what: str):
    """The parsed document of a YAML file; `what` names the file in errors ('parameter file')."""
    path = pathlib.Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except OSError as err:
        raise ConfigError(f"cannot read {what} '{path}': {err.strerror}") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{what} '{path}' is not valid YAML: {err}") from err


def _parameter_document(path: pathlib.Path) -> dict:
    document = read_yaml_file(path, 'parameter file')
    if document is None:
        return {}
    if not isinstance(document, dict):
        raise ConfigError(f"parameter file '{path}' must be a mapping of node sections, got "
                          f'{type(document).__name__}')
    for name, head in document.items():
        if not (isinstance(head, dict) and set(head) == {'ros__parameters'}
                and isinstance(head['ros__parameters'], (dict, type(None)))):
            raise ConfigError(f"parameter file '{path}': section '{name}' must hold exactly "
                              "'ros__parameters:' with a mapping under it")
    return document


def _base_files(path: pathlib.Path, document: dict) -> List[pathlib.Path]:
    params = (document.get(BASE_SECTION) or {}).get('ros__parameters') or {}
    bases = params.get(BASE_KEY, [])
    if not (isinstance(bases, list) and all(isinstance(b, str) and b for b in bases)):
        raise ConfigError(f"'{path}': '{BASE_SECTION}.{BASE_KEY}' must be a list of file "
                          f'names (relative to the file), got {bases!r}')
    return [(path.parent / b).resolve() for b in bases]


def file_chain(path) -> List[pathlib.Path]:
    """The files to load for `path`, lowest first: its bases (each after its own bases),
    then `path` itself. A file that names itself, directly or not, is refused."""
    def walk(p: pathlib.Path, seen: tuple) -> List[pathlib.Path]:
        if p in seen:
            raise ConfigError(f"parameter file '{p}' is its own base: "
                              + ' -> '.join(str(s) for s in seen + (p,)))
        chain = []
        for base in _base_files(p, _parameter_document(p)):
            chain += [f for f in walk(base, seen + (p,)) if f not in chain]
        return chain + [p]
    return walk(pathlib.Path(path).resolve(), ())


def merge(lower: dict, upper: dict) -> dict:
    """`upper` laid over `lower` as rcl does: mappings key by key, anything else replaced."""
    merged = dict(lower)
    for key, value in upper.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def load_document(path) -> dict:
    """The merged document of `path` and its base files (without the base_files key)."""
    merged: Dict = {}
    for p in file_chain(path):
        merged = merge(merged, _parameter_document(p))
    rig = (merged.get(BASE_SECTION) or {}).get('ros__parameters')
    if isinstance(rig, dict):
        rig.pop(BASE_KEY, None)
        if not rig:
            del merged[BASE_SECTION]
    return merged


def section(document, name: str, accepted=None, required: bool = True) -> dict:
    """The `name: ros__parameters:` mapping of a document ({} when absent and not required);
    with `accepted`, unknown keys are refused."""
    head = document.get(name) if isinstance(document, dict) else None
    if head is None and not required:
        return {}
    params = head.get('ros__parameters') if isinstance(head, dict) else None
    if params is None and isinstance(head, dict) and 'ros__parameters' in head:
        params = {}
    if not isinstance(params, dict):
        raise ConfigError(f"needs a '{name}: ros__parameters:' section with a mapping")
    if accepted is not None:
        unknown = sorted(set(params) - set(accepted))
        if unknown:
            raise ConfigError(f"unknown key(s) in '{name}': {', '.join(unknown)} "
                              f"(accepted: {', '.join(sorted(accepted))})")
    return params
