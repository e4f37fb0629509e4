"""The paper's published result (Table 1 of section 4), as data, and its replay.

Source: Guan, Li & Yu (1991), Table 1 ("表 1"), transcribed from
``shared/seeds/000_5f07ec1090fdf113.txt``: per stage K_j, θ2..θ5 (x[2]..x[5],
degrees, three decimals), v1 (printed "H_2"), v2 and v (m/s, three decimals);
final take-off angle 20.65°. ``tests/data/table1.csv`` is an independent
transcription that the tests compare with this one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skijump.core.records import ForceCoefficients, TakeoffProblem
from skijump.optimize.model import frontal_area, normal_force, stage_velocity

__all__ = ["TABLE1_LIFT_DRAG", "TABLE1_POSTURE_DEG", "TABLE1_VELOCITY_MPS", "TABLE1_SPEED_MPS",
           "TABLE1_TAKEOFF_ANGLE_DEG", "replay_velocity", "perturbed_problem"]

#: K_1..K_9 as printed in Table 1's first column.
TABLE1_LIFT_DRAG = np.array([0.078, 0.138, 0.209, 0.482, 0.517, 0.461, 0.185, 0.120, 0.120])

#: θ2..θ5 of stages 1..9 [deg], shape (9, 4).
TABLE1_POSTURE_DEG = np.array([
    [80.656, 82.032, 38.637, 99.459],
    [80.964, 88.441, 46.036, 99.986],
    [81.116, 98.624, 58.165, 99.986],
    [81.116, 115.898, 79.508, 127.765],
    [86.389, 128.833, 88.573, 138.167],
    [87.852, 151.236, 114.084, 153.814],
    [89.443, 166.890, 131.088, 160.091],
    [89.978, 179.176, 145.405, 167.784],
    [90.062, 179.263, 145.405, 169.010],
])

#: (v1, v2) of stages 1..9 [m/s], shape (9, 2).
TABLE1_VELOCITY_MPS = np.array([
    [18.740, 0.171], [18.718, 0.439], [18.694, 0.869], [18.666, 1.483], [18.636, 2.247],
    [18.603, 3.256], [18.568, 4.483], [18.532, 5.716], [18.496, 6.967],
])

#: v of stages 1..9 [m/s].
TABLE1_SPEED_MPS = np.array([18.741, 18.723, 18.714, 18.725, 18.771, 18.886, 19.101, 19.393,
                             19.765])

#: "Ang = 20.65" [deg].
TABLE1_TAKEOFF_ANGLE_DEG = 20.65

for _table in (TABLE1_LIFT_DRAG, TABLE1_POSTURE_DEG, TABLE1_VELOCITY_MPS, TABLE1_SPEED_MPS):
    _table.setflags(write=False)


def replay_velocity(problem: TakeoffProblem, posture_rad: ArrayLike) -> NDArray[np.float64]:
    """Velocities that the forward model (3.3)–(3.6) gives for given stage postures.

    No optimisation: stage j's posture θ^j is taken as given, and
    v^j = (3.3)/(3.4) from v^(j−1), A_r(θ^j), F(θ^j) and K_j.

    Parameters
    ----------
    problem
        Supplies v⁰, K, m, Δt, ρ, μ, g, the inclination, S and F.
    posture_rad
        θ^1..θ^n [rad], shape ``(n, 4)``.

    Returns
    -------
    numpy.ndarray
        (v1, v2) of row 0 (the start) to n [m/s], shape ``(n+1, 2)``.
    """
    theta = np.asarray(posture_rad, dtype=np.float64)
    velocity = np.empty((theta.shape[0] + 1, 2))
    velocity[0] = problem.initial_velocity_mps
    for j, posture in enumerate(theta, start=1):
        velocity[j] = stage_velocity(
            velocity[j - 1],
            frontal_area(posture, problem.frontal_area_m2),
            normal_force(posture[1], posture[2], problem.force),
            float(problem.lift_drag_ratio[j - 1]),
            stage_duration_s=problem.stage_duration_s,
            total_mass_kg=problem.total_mass_kg,
            air_density_kgpm3=problem.air_density_kgpm3,
            friction_coefficient=problem.friction_coefficient,
            gravity_mps2=problem.gravity_mps2,
            table_inclination_rad=problem.table_inclination_rad,
        )
    return velocity


def perturbed_problem(problem: TakeoffProblem, rng: np.random.Generator) -> TakeoffProblem:
    """``problem`` (the worked example) with every input scattered: for tests and benchmarks.

    Inertias, frontal areas and K by up to ±30 %, ±30 % and ±50 %, the force
    coefficients by ±2 %, the mass by ±10 %; v1⁰ by ±1 m/s, v2⁰ up to
    +0.5 m/s; θ⁰ and θ^T by ±3°; μ up to 0.05. Uniform draws from ``rng``.
    """

    def scale(x: ArrayLike, spread: float) -> NDArray[np.float64]:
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
