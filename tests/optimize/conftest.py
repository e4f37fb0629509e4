"""Fixtures for the optimize tests: the paper's worked example and perturbed versions of it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from skijump.core.records import ForceCoefficients, TakeoffProblem
from skijump.ingest import read_problem

REPO = Path(__file__).resolve().parents[2]
PAPER_PROBLEM = REPO / "sample_data" / "paper-example" / "problem.toml"
TABLE1_CSV = REPO / "tests" / "data" / "table1.csv"


@pytest.fixture(scope="session")
def paper_problem() -> TakeoffProblem:
    return read_problem(PAPER_PROBLEM)


def perturbed(problem: TakeoffProblem, seed: int) -> TakeoffProblem:
    """The worked example with inputs scattered by a few percent (and a few degrees)."""
    rng = np.random.default_rng(seed)

    def scale(x, spread=0.1):
        return np.asarray(x) * (1 + spread * rng.uniform(-1, 1, np.shape(x)))

    return dataclasses.replace(
        problem,
        inertia_kgm2=scale(problem.inertia_kgm2, 0.3),
        frontal_area_m2=scale(problem.frontal_area_m2, 0.3),
        force=ForceCoefficients.from_array(scale(problem.force.as_array(), 0.02)),
        lift_drag_ratio=scale(problem.lift_drag_ratio, 0.5),
        initial_velocity_mps=problem.initial_velocity_mps + [rng.uniform(-1, 1),
                                                             rng.uniform(0, 0.5)],
        initial_posture_rad=problem.initial_posture_rad + np.radians(rng.uniform(-3, 3, 4)),
        final_posture_rad=problem.final_posture_rad + np.radians(rng.uniform(-3, 3, 4)),
        friction_coefficient=float(rng.uniform(0, 0.05)),
        total_mass_kg=float(scale(problem.total_mass_kg, 0.1)),
    )
