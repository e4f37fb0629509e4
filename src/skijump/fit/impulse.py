"""Centre-of-mass velocity over the take-off and the first flight, from the forces.

Differentiating the low-passed film is the weak way to the centre of mass's
velocity: the digitising noise that passes the filter is differentiated
(±0.15 m/s on the sample sessions at 0.8 px), and at the table's edge the
filter smears the kink where the plate's force vanishes. The forces are
known instead. From take-off start to the end of the fitted window the
centre of mass obeys

    m c̈ = (−μ F_n − D, F_n + L) + m g (sin α, −cos α),

the right-hand sides of (3.3) and (3.4) with the plate's measured normal
force F_n in place of F(θ) (zero once the skis have left the edge): friction
μ F_n, drag D = ρ A_r(θ) v1²/2 with A_r of (3.5) at the filmed posture, lift
L = K D with the stage's K (the last stage's in flight), gravity resolved in
the table frame. Integrated twice this gives the trajectory up to a position
and a velocity per axis, c(t) = c₀ + v₀ (t − t_s) + P(t), and those two
constants are fitted to the unfiltered film centre of mass over the window
by least squares. The noise then enters through two parameters fitted to
some sixty frames, the kink at the edge is where the force puts it, and the
velocity is continuous across the edge, as it is physically (no impulse at
the edge).

This is the force-plate integration of jump biomechanics (the velocity as
the impulse over the mass), with the film supplying the integration
constants that a jump from a run-up does not give.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import cumulative_trapezoid

__all__ = [
    "FLIGHT_WINDOW_S",
    "ForceIntegratedVelocity",
    "air_drag_n",
    "external_acceleration",
    "fit_integration_constants",
]

#: Flight after the edge used in the fit [s]: the first 0.1 s, over which the
#: air forces of the model change little (the paper's "first 0.1 s of flight").
FLIGHT_WINDOW_S = 0.1


def air_drag_n(area_m2: ArrayLike, v1_mps: ArrayLike, *, air_density_kgpm3: float
               ) -> NDArray[np.float64]:
    """Drag D = ρ A_r v1² / 2 of Eqs. (3.3), (3.4) [N]."""
    v1 = np.asarray(v1_mps, dtype=np.float64)
    return 0.5 * air_density_kgpm3 * np.asarray(area_m2, dtype=np.float64) * v1 * v1


def external_acceleration(normal_n: ArrayLike, drag_n: ArrayLike, lift_drag_ratio: ArrayLike,
                          *, mass_kg: float, friction_coefficient: float, gravity_mps2: float,
                          table_inclination_rad: float) -> NDArray[np.float64]:
    """Centre-of-mass acceleration (a1, a2) in the table frame [m/s²], shape ``(..., 2)``.

    The right-hand sides of (3.3) and (3.4) with the measured normal force:
    a1 = g sin α − (D + μ F_n)/m, a2 = (F_n + K D)/m − g cos α.

    Parameters
    ----------
    normal_n
        Normal force of the table on the jumper [N] (0 in flight).
    drag_n
        Drag [N].
    lift_drag_ratio
        K [-].
    """
    f = np.asarray(normal_n, dtype=np.float64)
    d = np.asarray(drag_n, dtype=np.float64)
    k = np.asarray(lift_drag_ratio, dtype=np.float64)
    a1 = gravity_mps2 * np.sin(table_inclination_rad) - (d + friction_coefficient * f) / mass_kg
    a2 = (f + k * d) / mass_kg - gravity_mps2 * np.cos(table_inclination_rad)
    return np.stack(np.broadcast_arrays(a1, a2), axis=-1)


@dataclass(frozen=True)
class ForceIntegratedVelocity:
    """The fitted trajectory's velocity at the film frames of the window.

    Attributes
    ----------
    frames
        Indices of the film frames in the window.
    velocity_mps
        (v1, v2) at those frames [m/s], shape ``(k, 2)``.
    start_velocity_mps
        v₀, at the window's first instant [m/s], shape ``(2,)``.
    residual_rms_m
        RMS of the film centre of mass about the fitted trajectory, per axis
        [m]: about the digitising noise when the forces explain the motion.
    """

    frames: NDArray[np.intp]
    velocity_mps: NDArray[np.float64]
    start_velocity_mps: NDArray[np.float64]
    residual_rms_m: NDArray[np.float64]


def fit_integration_constants(film_time_s: ArrayLike, com_m: ArrayLike, grid_time_s: ArrayLike,
                              acceleration_mps2: ArrayLike) -> ForceIntegratedVelocity:
    """Fit c₀ and v₀ of c(t) = c₀ + v₀ (t − t₀) + P(t) to the film, per axis.

    P is the double integral of the acceleration from the grid's first
    instant t₀ (trapezoidal, on the grid); the film frames inside the grid's
    span are fitted.

    Parameters
    ----------
    film_time_s
        Film instants [s], shape ``(n,)``.
    com_m
        Filmed centre of mass [m], shape ``(n, 2)``, unfiltered.
    grid_time_s
        Fine, increasing instants spanning the window [s], shape ``(g,)``.
    acceleration_mps2
        Acceleration on the grid [m/s²], shape ``(g, 2)``.

    Returns
    -------
    ForceIntegratedVelocity
        v(t) = v₀ + ∫a at the fitted frames.

    Raises
    ------
    ValueError
        Fewer than three film frames in the window.
    """
    t = np.asarray(film_time_s, dtype=np.float64)
    c = np.asarray(com_m, dtype=np.float64)
    grid = np.asarray(grid_time_s, dtype=np.float64)
    speed_change = cumulative_trapezoid(acceleration_mps2, grid, axis=0, initial=0.0)
    displacement = cumulative_trapezoid(speed_change, grid, axis=0, initial=0.0)
    frames = np.flatnonzero((t >= grid[0] - 1e-12) & (t <= grid[-1] + 1e-12))
    if frames.size < 3:
        raise ValueError(f"expected at least 3 film frames in the window, found {frames.size}")
    tau = t[frames] - grid[0]
    rows = np.stack([np.ones_like(tau), tau], axis=-1)
    velocity = np.empty((frames.size, 2))
    start, residual = np.empty(2), np.empty(2)
    for axis in range(2):
        p = np.interp(t[frames], grid, displacement[:, axis])
        dv = np.interp(t[frames], grid, speed_change[:, axis])
        (c0, v0), *_ = np.linalg.lstsq(rows, c[frames, axis] - p, rcond=None)
        velocity[:, axis] = v0 + dv
        start[axis] = v0
        residual[axis] = np.sqrt(np.mean((c0 + v0 * tau + p - c[frames, axis]) ** 2))
    return ForceIntegratedVelocity(frames, velocity, start, residual)
