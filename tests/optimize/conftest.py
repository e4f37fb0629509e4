"""Fixtures for the optimize tests (helpers are in optimize_cases.py)."""

from __future__ import annotations

import pytest
from optimize_cases import PAPER_PROBLEM

from skijump.core.records import TakeoffProblem
from skijump.ingest import read_problem


@pytest.fixture(scope="session")
def paper_problem() -> TakeoffProblem:
    return read_problem(PAPER_PROBLEM)
