"""The solvers of NP(j): certified against exhaustive search, grid against brute force."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from optimize_cases import assert_proved_global, perturbed, stage_programs

from skijump.core.settings import MomentumModel, SolverMethod, StageBox
from skijump.errors import OptimizeError
from skijump.optimize import SOLVERS, solve
from skijump.optimize.certified import solve_certified
from skijump.optimize.grid import grid_axes, grid_tolerance, solve_grid
from skijump.optimize.model import paper_momentum_coefficients
from skijump.optimize.solve import MOMENTUM_MODELS


@pytest.mark.parametrize("seed", [None, 1, 2, 3, 4, 5, 6])
def test_certified_is_the_global_optimum_of_every_stage(paper_problem, seed):
    problem = paper_problem if seed is None else perturbed(paper_problem, seed)
    assert_proved_global(problem, solve(problem), above_grid_mps=2e-3)


def test_certified_is_global_with_the_exact_momentum(paper_problem):
    problem = dataclasses.replace(perturbed(paper_problem, 11),
                                  angular_momentum=MomentumModel.EXACT,
                                  segments=paper_problem.segments)
    assert_proved_global(problem, solve(problem), (32, 32, 16))


def test_certified_of_a_box_that_is_one_point(paper_problem):
    program = stage_programs(paper_problem, solve(paper_problem))[0]
    pinned = dataclasses.replace(program, lower_rad=program.previous_posture_rad,
                                 upper_rad=program.previous_posture_rad)
    optimum = solve_certified(pinned)
    np.testing.assert_allclose(optimum.posture_rad, program.previous_posture_rad)
    assert optimum.gap_mps == 0.0


def test_paper_example_final_state(paper_problem):
    # MODEL.md: solved exactly, about 20.6 m/s at about 26 deg, θ5 never leaving θ5⁰
    solution = solve(paper_problem)
    assert solution.speed_mps[-1] == pytest.approx(20.5968, abs=1e-4)
    assert np.degrees(solution.takeoff_angle_rad) == pytest.approx(26.03, abs=0.01)
    np.testing.assert_allclose(solution.posture_rad[:, 3], paper_problem.initial_posture_rad[3])
    assert solution.posture_rad.shape == (10, 4) and np.isnan(solution.lift_drag_ratio[0])


def test_literal_box_without_a_feasible_point_names_the_stage_and_angles(paper_problem):
    problem = dataclasses.replace(perturbed(paper_problem, 1), stage_box=StageBox.LITERAL)
    with pytest.raises(OptimizeError, match=r"stage 8: no posture in the stage box meets the "
                                            r"momentum constraint: over ankle .* deg, knee"):
        solve(problem)


def test_literal_box_when_feasible_keeps_inside_the_motion_law(paper_problem):
    problem = dataclasses.replace(paper_problem, stage_box=StageBox.LITERAL)
    solution = solve(problem)
    assert np.all(solution.optimality_gap_mps <= 1e-6)
    for j, program in enumerate(stage_programs(problem, solution), start=1):
        assert np.all(solution.posture_rad[j] >= program.lower_rad)
        assert np.all(solution.posture_rad[j] <= program.upper_rad)


def _brute_force_grid(program, step_rad):
    axes = grid_axes(program, step_rad)
    theta = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=-1)
    admitted = np.abs(program.residual(theta)) <= grid_tolerance(program, axes)
    return float(program.speed_squared(theta[admitted]).max())


@pytest.mark.parametrize("stage", [2, 5, 9])
def test_grid_search_equals_brute_force_over_the_same_grid(paper_problem, stage):
    program = stage_programs(paper_problem, solve(paper_problem))[stage - 1]
    step = np.radians(1.0)
    optimum = solve_grid(program, step_rad=step)
    assert program.speed_squared(optimum.posture_rad) == pytest.approx(
        _brute_force_grid(program, step), rel=1e-14)
    assert np.isnan(optimum.gap_mps)


def test_grid_meets_the_constraint_only_to_its_tolerance(paper_problem):
    problem = dataclasses.replace(paper_problem, method=SolverMethod.GRID,
                                  grid_step_rad=np.radians(1.0))
    solution = solve(problem)
    w = paper_momentum_coefficients(problem.inertia_kgm2)
    assert np.all(np.abs(solution.momentum_residual) <= 0.5 * np.abs(w).sum() * np.radians(1))
    assert np.max(np.abs(solution.momentum_residual)) > 1e-3  # it does not meet it exactly
    assert np.all(np.isnan(solution.optimality_gap_mps[1:]))
    assert solution.method is SolverMethod.GRID


def test_grid_axes_include_both_ends_with_steps_no_longer_than_asked(paper_problem):
    program = stage_programs(paper_problem, solve(paper_problem))[4]
    for axis, lo, hi in zip(grid_axes(program, np.radians(0.5)), program.lower_rad,
                            program.upper_rad, strict=True):
        assert axis[0] == lo and axis[-1] == pytest.approx(hi)
        assert np.all(np.diff(axis) <= np.radians(0.5) + 1e-15)


def test_every_method_has_a_solver():
    assert set(SOLVERS) == set(SolverMethod)
    assert set(MOMENTUM_MODELS) == set(MomentumModel)


def test_stage_boxes_by_hand(paper_problem):
    from skijump.optimize.model import posture_at
    from skijump.optimize.stage import stage_box

    law = posture_at(np.arange(10) * 0.2 / 9, paper_problem.initial_posture_rad,
                     paper_problem.final_posture_rad, 0.2)
    previous = law[1] + np.radians([0.01, 0.0, 0.0, -0.01])
    lower, upper = stage_box(paper_problem, 2, previous)  # envelope: θ^(j−1) to θ(t_j)
    np.testing.assert_allclose(lower, np.minimum(previous, law[2]))
    np.testing.assert_allclose(upper, np.maximum(previous, law[2]))
    literal = dataclasses.replace(paper_problem, stage_box=StageBox.LITERAL)
    lower, upper = stage_box(literal, 2, previous)  # literal: θ(t_(j−1)) to θ(t_j)
    np.testing.assert_allclose(lower, law[1])
    np.testing.assert_allclose(upper, law[2])
    falling = dataclasses.replace(paper_problem, final_posture_rad=paper_problem.final_posture_rad
                                  - np.radians([0, 0, 0, 100]))  # the neck angle decreases
    lower, upper = stage_box(falling, 1, falling.initial_posture_rad)
    assert upper[3] == falling.initial_posture_rad[3] and lower[3] < upper[3]


def test_posture_limits_cut_every_stage_box_and_the_optimum_keeps_to_them(paper_problem):
    from skijump.optimize.stage import stage_box

    knee_hip_deg = np.array([[81.0, 37.0], [120.0, 100.0]])  # as a film's take-off range
    limits = np.array([[-np.inf, *np.radians(knee_hip_deg[0]), -np.inf],
                       [np.inf, *np.radians(knee_hip_deg[1]), np.inf]])
    limited = dataclasses.replace(paper_problem, posture_limits_rad=limits)
    free_lower, free_upper = stage_box(paper_problem, 6, paper_problem.initial_posture_rad)
    lower, upper = stage_box(limited, 6, paper_problem.initial_posture_rad)
    np.testing.assert_allclose(lower, np.clip(free_lower, *limits))
    np.testing.assert_allclose(upper, np.clip(free_upper, *limits))
    assert np.degrees(upper[1]) == pytest.approx(120.0)  # the law's knee is past 120° there
    solution = solve(limited)
    assert np.all(solution.optimality_gap_mps <= 1e-6)
    assert np.all(np.abs(solution.momentum_residual) <= 1e-9)
    knee_hip = np.degrees(solution.posture_rad[:, 1:3])
    assert np.all(knee_hip <= knee_hip_deg[1] + 1e-9)
    assert solution.speed_mps[-1] < solve(paper_problem).speed_mps[-1]


@pytest.mark.parametrize("limits", [np.zeros((2, 3)), [[0.0] * 4, [-1.0] * 4],
                                    [[np.nan] * 4, [1.0] * 4]])
def test_posture_limits_must_be_ordered_pairs(paper_problem, limits):
    with pytest.raises(ValueError, match=r"posture_limits_rad: expected \(2, 4\) lower <= upper"):
        dataclasses.replace(paper_problem, posture_limits_rad=np.asarray(limits))


def test_a_decreasing_angle_is_solved_within_its_box(paper_problem):
    falling = dataclasses.replace(paper_problem, final_posture_rad=paper_problem.final_posture_rad
                                  - np.radians([0, 0, 0, 100]))
    solution = solve(falling)
    assert np.all(solution.optimality_gap_mps <= 1e-6)
    assert np.all(np.diff(solution.posture_rad[:, 3]) <= 1e-12)


@pytest.mark.parametrize(("change", "message"), [
    ({"total_mass_kg": 0.0}, r"total_mass_kg: expected a value > 0, found 0\.0"),
    ({"takeoff_duration_s": -0.2}, r"takeoff_duration_s: expected a value > 0, found -0\.2"),
    ({"lift_drag_ratio": np.full(9, -0.1)}, r"lift_drag_ratio: expected at least one stage, "
                                            r"every K >= 0"),
    ({"lift_drag_ratio": np.zeros(0)}, r"lift_drag_ratio: expected at least one stage"),
    ({"frontal_area_m2": [0.1, -0.1, 0.3, 0.04]}, r"frontal_area_m2: expected values >= 0"),
    ({"grid_step_rad": 0.0}, r"grid_step_rad: expected a value > 0"),
    ({"initial_velocity_mps": [np.nan, 0.0]}, r"initial_velocity_mps: expected finite values"),
    ({"final_posture_rad": [np.inf, 1, 1, 1]}, r"final_posture_rad: expected finite values"),
])
def test_solve_refuses_a_problem_no_stage_can_use(paper_problem, change, message):
    with pytest.raises(OptimizeError, match=message):
        solve(dataclasses.replace(paper_problem, **change))


def test_grid_on_a_program_with_no_admitted_point_says_so(paper_problem):
    # solve() refuses such a program first (check_feasible); the grid alone names the stage
    program = stage_programs(paper_problem, solve(paper_problem))[2]
    shifted = program.previous_posture_rad + np.radians([0.5, 0.0, 0.0, 0.0])
    stuck = dataclasses.replace(program, lower_rad=shifted, upper_rad=shifted)
    with pytest.raises(RuntimeError, match=r"^stage 3: the grid admitted no point$"):
        solve_grid(stuck, step_rad=np.radians(1.0))
