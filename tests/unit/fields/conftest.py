import pathlib

import pytest

STUDIES = pathlib.Path(__file__).resolve().parents[3] / "studies" / "fields"


@pytest.fixture
def studies() -> pathlib.Path:
    return STUDIES
