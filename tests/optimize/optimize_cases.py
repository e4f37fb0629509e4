"""The optimize tests' cases: the paper's worked example, perturbed versions, exhaustive search."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from skijump.core.records import ForceCoefficients, TakeoffProblem
from skijump.optimize.solve import MOMENTUM_MODELS
from skijump.optimize.stage import StageProgram

REPO = Path(__file__).resolve().parents[2]
PAPER_PROBLEM = REPO / "sample_data" / "paper-example" / "problem.toml"
TABLE1_CSV = REPO / "tests" / "data" / "table1.csv"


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


def stage_programs(problem, solution):
    """NP(1..n) as met along ``solution`` (each from the previous row)."""
    momentum = MOMENTUM_MODELS[problem.angular_momentum]
    return [StageProgram.from_problem(problem, j, solution.posture_rad[j - 1],
                                      solution.velocity_mps[j - 1],
                                      momentum(problem, solution.posture_rad[j - 1]))
            for j in range(1, problem.stages + 1)]


def exhaustive_best(program, points_per_axis=(48, 48, 24)):
    """Best speed over a fine grid of three angles, the fourth solved from the constraint.

    The solved angle is the one whose box the constraint sweeps most
    (largest |w_k|·range_k), so that most grid points stay in its box; the
    grid is over the other three in order. Every point it keeps meets the
    constraint exactly and lies in the box, so the proved global optimum can
    be no worse than any of them.
    """
    w, prev = program.momentum_coefficients, program.previous_posture_rad
    lower, upper = program.lower_rad, program.upper_rad
    k = int(np.argmax(np.abs(w) * (upper - lower)))
    free = [i for i in range(4) if i != k]
    axes = [np.linspace(lower[i], upper[i], n) for i, n in zip(free, points_per_axis, strict=True)]
    theta = np.empty((int(np.prod(points_per_axis)), 4))
    for i, grid in zip(free, np.meshgrid(*axes, indexing="ij"), strict=True):
        theta[:, i] = grid.ravel()
    theta[:, k] = prev[k] - (theta[:, free] - prev[free]) @ w[free] / w[k]
    theta = theta[(theta[:, k] >= lower[k]) & (theta[:, k] <= upper[k])]
    return float(np.sqrt(program.speed_squared(theta)).max()) if theta.size else -np.inf


def assert_not_beaten(solution, stage, best_mps):
    """No feasible point's speed ``best_mps`` beats stage ``stage`` beyond what is proved.

    The proof: v + gap bounds every feasible speed (rounding aside); the bar: v is
    within the tolerance 1e-6 m/s of it.
    """
    v, gap = solution.speed_mps[stage], solution.optimality_gap_mps[stage]
    assert v + gap >= best_mps - 1e-12, f"stage {stage}: a feasible point beats the bound"
    assert v >= best_mps - 1e-6, f"stage {stage}: a feasible point beats it by > 1e-6 m/s"
