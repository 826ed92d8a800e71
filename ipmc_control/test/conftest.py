import pathlib

import pytest
import yaml

CHAPTER = pathlib.Path(__file__).resolve().parents[2].parent / 'shared' / 'reference' / \
    'chapter-numbers.yaml'


@pytest.fixture(scope='session')
def chapter():
    return yaml.safe_load(CHAPTER.read_text())
