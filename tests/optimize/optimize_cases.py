"""The optimize tests' cases: the paper's worked example, perturbed versions, exhaustive search."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from skijump.core.records import TakeoffProblem
from skijump.optimize.paper import perturbed_problem
from skijump.optimize.solve import MOMENTUM_MODELS
from skijump.optimize.stage import StageProgram

REPO = Path(__file__).resolve().parents[2]
PAPER_PROBLEM = REPO / "sample_data" / "paper-example" / "problem.toml"
TABLE1_CSV = REPO / "tests" / "data" / "table1.csv"


def perturbed(problem: TakeoffProblem, seed: int) -> TakeoffProblem:
    """The worked example with inputs scattered (:func:`perturbed_problem`), by seed."""
    return perturbed_problem(problem, np.random.default_rng(seed))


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


def assert_proved_global(problem, solution, points_per_axis=(48, 48, 24), *,
                         above_grid_mps=math.inf):
    """Every stage proved (gap ≤ 1e-6 m/s), meeting (3.11), in its box, and not beaten.

    Each stage's speed is checked against :func:`exhaustive_best` of its program
    with ``points_per_axis`` (:func:`assert_not_beaten`); ``above_grid_mps`` bounds
    how far above the grid's best it may lie (a finer grid should come close).
    """
    assert np.all(solution.optimality_gap_mps <= 1e-6)
    assert np.all(np.abs(solution.momentum_residual) <= 1e-9)
    for j, program in enumerate(stage_programs(problem, solution), start=1):
        theta = solution.posture_rad[j]
        assert np.all(theta >= program.lower_rad) and np.all(theta <= program.upper_rad), \
            f"stage {j}: outside its box"
        best = exhaustive_best(program, points_per_axis)
        assert_not_beaten(solution, j, best)
        assert solution.speed_mps[j] - best < above_grid_mps, \
            f"stage {j}: far above every grid point"
