import pathlib

import pytest
import yaml

REPO = pathlib.Path(__file__).resolve().parents[2]
CHAPTER_NUMBERS = REPO.parent / 'shared' / 'reference' / 'chapter-numbers.yaml'


@pytest.fixture(scope='session')
def chapter():
    # The chapter's numbers live beside the repository (as in ipmc_sim/test/conftest.py).
    if not CHAPTER_NUMBERS.exists():
        pytest.skip(f'chapter numbers not found at {CHAPTER_NUMBERS}')
    return yaml.safe_load(CHAPTER_NUMBERS.read_text())
