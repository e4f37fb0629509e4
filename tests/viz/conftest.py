"""Fixtures: the synthetic jump of viz_synthetic.py, written into tmp_path."""

import pytest
from viz_synthetic import make_records


@pytest.fixture
def records(tmp_path):
    return make_records(tmp_path)


@pytest.fixture
def records_without_video(tmp_path):
    return make_records(tmp_path, video=False, pixels=False)

