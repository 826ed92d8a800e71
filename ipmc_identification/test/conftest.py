import pathlib

import pytest
import yaml

from ipmc_sim.model.parameters import load_parameters
from ipmc_sim.model.plant import Plant

REPO = pathlib.Path(__file__).resolve().parents[2]
CONFIG = REPO / 'config'
CHAPTER_NUMBERS = REPO.parent / 'shared' / 'reference' / 'chapter-numbers.yaml'


@pytest.fixture(scope='session')
def params():
    return load_parameters(CONFIG / 'materials' / 'nafion_pt_table_2_2.yaml')


@pytest.fixture(scope='session')
def plant(params):
    return Plant(params.identification_geometry, params)


@pytest.fixture(scope='session')
def chapter():
    if not CHAPTER_NUMBERS.exists():
        pytest.skip(f'chapter numbers not found at {CHAPTER_NUMBERS}')
    return yaml.safe_load(CHAPTER_NUMBERS.read_text())
