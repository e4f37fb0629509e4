"""Formulas of the take-off model that more than one stage uses.

The motion law (3.8)/(3.12), the frontal area (3.5), the normal force (3.6)
and the stage boxes of Guan, Li & Yu (1991), as read in ``docs/model.md``
(MODEL.md): fit needs them for the lift/drag ratio per stage, the air forces
on the filmed jumper and the force fit, optimize for both models, viz for the
replay, judge for where the optimum may draw on F. Each is written here once.
:mod:`skijump.optimize.model` holds the rest of the paper's model. Postures
are arrays ``(θ2, θ3, θ4, θ5)`` of shape ``(..., 4)`` [rad].
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skijump.core.records import ForceCoefficients, TakeoffProblem
from skijump.core.settings import StageBox


def _symbolic(value: object) -> bool:
    """True for a casadi expression (the consistent model's NLP), which passes through as is."""
    return type(value).__module__.startswith("casadi")


__all__ = [
    "SEGMENT_DIRECTION_MATRIX",
    "SEGMENT_DIRECTION_OFFSET",
    "motion_fraction",
    "posture_at",
    "frontal_area",
    "normal_force",
    "stage_box",
    "UNEXPLAINED_FACTOR",
    "UNEXPLAINED_FLOOR_M",
    "com_unexplained",
    "static_load_n",
]


def motion_fraction(time_s: ArrayLike, takeoff_duration_s: float) -> NDArray[np.float64]:
    """Fraction of the posture change reached at ``t`` under the cycloidal law.

    Eq. (3.8) as corrected in MODEL.md ("The motion law and the stage boxes"):
    ``s(t) = t/T − sin(2πt/T)/(2π)``, so that s(0) = 0 and s(T) = 1.

    Parameters
    ----------
    time_s
        t [s] since take-off start, any shape.
    takeoff_duration_s
        T [s], > 0.

    Returns
    -------
    numpy.ndarray
        s(t) [-], same shape as ``time_s``.
    """
    tau = np.asarray(time_s, dtype=np.float64) / takeoff_duration_s
    return tau - np.sin(2.0 * np.pi * tau) / (2.0 * np.pi)


def normal_force(knee_rad: ArrayLike, hip_rad: ArrayLike,
                 force: ForceCoefficients) -> NDArray[np.float64]:
    """Normal force of the table on the jumper, Eq. (3.6).

    ``F(θ3, θ4) = aθ3² + bθ3 + cθ4² + eθ4 + fθ3θ4 + h``.

    Parameters
    ----------
    knee_rad, hip_rad
        θ3 and θ4 [rad], broadcastable; casadi expressions too (the
        consistent model's capacity), which give a casadi expression.
    force
        The coefficients in N with θ in radians (the paper printed gram-force:
        MODEL.md, "Units"; :func:`skijump.ingest.read_problem` converts).

    Returns
    -------
    numpy.ndarray
        F [N].
    """
    t3: Any = knee_rad if _symbolic(knee_rad) else np.asarray(knee_rad, dtype=np.float64)
    t4: Any = hip_rad if _symbolic(hip_rad) else np.asarray(hip_rad, dtype=np.float64)
    return (force.a * t3 + force.b) * t3 + (force.c * t4 + force.e) * t4 + force.f * t3 * t4 \
        + force.h


def posture_at(
    time_s: ArrayLike,
    initial_posture_rad: ArrayLike,
    final_posture_rad: ArrayLike,
    takeoff_duration_s: float,
) -> NDArray[np.float64]:
    """Posture θ(t) of the Kane–Smith (cycloidal) motion law, Eq. (3.8)/(3.12).

    ``θ(t) = θ⁰ + (θ^T − θ⁰) s(t)``; the print's leading θ^T is a misprint
    (MODEL.md), since the law must start at θ⁰.

    Parameters
    ----------
    time_s
        t [s], shape ``(k,)`` or scalar.
    initial_posture_rad, final_posture_rad
        θ⁰ and θ^T [rad], shape ``(4,)``.
    takeoff_duration_s
        T [s].

    Returns
    -------
    numpy.ndarray
        θ(t) [rad], shape ``(..., 4)``.
    """
    start = np.asarray(initial_posture_rad, dtype=np.float64)
    end = np.asarray(final_posture_rad, dtype=np.float64)
    s = motion_fraction(time_s, takeoff_duration_s)
    return start + (end - start) * s[..., np.newaxis]


#: φ2..φ5 = SEGMENT_DIRECTION_MATRIX @ θ + const (the first four rows of
#: :func:`~skijump.core.body.segment_directions`): A_r of Eq. (3.5) is
#: Σ S_m sin(D_m·θ + const), which its derivatives and bounds use.
SEGMENT_DIRECTION_MATRIX: NDArray[np.float64] = np.array([
    [1.0, 0.0, 0.0, 0.0],
    [1.0, -1.0, 0.0, 0.0],
    [1.0, -1.0, 1.0, 0.0],
    [1.0, -1.0, 1.0, -1.0],
])
SEGMENT_DIRECTION_MATRIX.setflags(write=False)
SEGMENT_DIRECTION_OFFSET: NDArray[np.float64] = np.array([0.0, np.pi, 0.0, np.pi])


def _symbolic_frontal_area(posture: Any, areas: Any) -> Any:
    """(3.5) for a casadi posture column (4, 1): Σ S_m sin φ_m, φ as :func:`frontal_area`'s."""
    import casadi

    phi = casadi.mtimes(casadi.DM(SEGMENT_DIRECTION_MATRIX), posture) \
        + casadi.DM(SEGMENT_DIRECTION_OFFSET)
    return casadi.dot(casadi.sin(phi), areas)


def frontal_area(posture_rad: ArrayLike, frontal_area_m2: ArrayLike) -> NDArray[np.float64]:
    """Frontal (drag) area A_r of the posture, Eq. (3.5).

    ``A_r = S2 sin φ2 + S3 sin φ3 + S4 sin φ4 + S5 sin φ5``: each segment's
    frontal area when upright times the sine of its inclination to the table,
    which is the printed form S2 sin θ2 + S3 sin(θ3 − θ2) + S4 sin(θ4 − θ3 + θ2)
    + S5 sin(θ5 − θ4 + θ3 − θ2).

    Parameters
    ----------
    posture_rad
        θ2..θ5 [rad], shape ``(..., 4)``; or a casadi column ``(4, 1)`` (the
        consistent model), which gives a casadi scalar.
    frontal_area_m2
        S2..S5 [m²], shape ``(4,)``; S4 covers trunk and arms.

    Returns
    -------
    numpy.ndarray
        A_r [m²], shape ``(...)``.
    """
    if _symbolic(posture_rad):
        return _symbolic_frontal_area(posture_rad, frontal_area_m2)
    phi = np.asarray(posture_rad, dtype=np.float64) @ SEGMENT_DIRECTION_MATRIX.T \
        + SEGMENT_DIRECTION_OFFSET  # φ2..φ5 of segment_directions
    return np.sin(phi) @ np.asarray(frontal_area_m2, dtype=np.float64)


_BOX_START = {
    StageBox.ENVELOPE: lambda motion_start, previous: previous,
    StageBox.LITERAL: lambda motion_start, previous: motion_start,
}


def stage_box(problem: TakeoffProblem, stage: int,
              previous_posture_rad: ArrayLike) -> tuple[NDArray[np.float64],
                                                        NDArray[np.float64]]:
    """The box R(j) of NP(j) [rad]: ``(lower, upper)``, each shape ``(4,)``.

    MODEL.md, "The motion law and the stage boxes": the envelope reading is
    θ^(j−1) ≤ θ ≤ θ(t_j), the literal (printed) one θ(t_(j−1)) ≤ θ ≤ θ(t_j),
    θ(t) from the motion law (3.12); each pair of ends ordered by min/max so
    that an angle that decreases works too. With ``problem.posture_limits_rad``
    the box is then cut to the limits (a deviation from the paper, MODEL.md
    and docs/model.md, "Where F is known"); the envelope box keeps θ^(j−1),
    so a stage stays feasible when θ⁰ lies within the limits.

    Parameters
    ----------
    problem
        The staged problem (θ⁰, θ^T, T, n, the box reading and limits).
    stage
        j, 1..n.
    previous_posture_rad
        θ^(j−1), the optimum of the stage before (θ⁰ for j = 1) [rad], shape ``(4,)``.
    """
    times = np.array([stage - 1, stage]) * problem.stage_duration_s
    motion = posture_at(times, problem.initial_posture_rad, problem.final_posture_rad,
                        problem.takeoff_duration_s)
    start = _BOX_START[problem.stage_box](motion[0], np.asarray(previous_posture_rad,
                                                                dtype=np.float64))
    lower, upper = np.minimum(start, motion[1]), np.maximum(start, motion[1])
    if problem.posture_limits_rad is not None:
        low_limit, high_limit = problem.posture_limits_rad
        # np.minimum/np.maximum rather than np.clip: the same numbers, a fifth of the time on
        # four angles (the batch builds a box for every draw and stage).
        lower = np.minimum(np.maximum(lower, low_limit), high_limit)
        upper = np.minimum(np.maximum(upper, low_limit), high_limit)
    return lower, upper


#: The plate's forces, integrated, leave the filmed centre of mass unexplained when the
#: residual RMS exceeds this many times what the low-pass removes from the film over the
#: same frames (about the digitising noise), plus :data:`UNEXPLAINED_FLOOR_M` (noise-free
#: film removes ~0). fit then falls back to the differentiated film; judge warns.
UNEXPLAINED_FACTOR = 2.0
UNEXPLAINED_FLOOR_M = 0.002


def com_unexplained(residual_rms_m: ArrayLike, lowpass_rms_m: ArrayLike) -> bool:
    """Whether the plate's trajectory fails to explain the filmed centre of mass.

    Parameters
    ----------
    residual_rms_m
        RMS of the integrated trajectory minus the unfiltered film [m], per axis.
    lowpass_rms_m
        RMS of what the low-pass removes over the same frames [m], per axis.
    """
    residual = np.asarray(residual_rms_m, dtype=np.float64)
    noise = np.asarray(lowpass_rms_m, dtype=np.float64)
    return bool(np.any(residual > UNEXPLAINED_FACTOR * noise + UNEXPLAINED_FLOOR_M))


def static_load_n(total_mass_kg: float, gravity_mps2: float,
                  table_inclination_rad: float) -> float:
    """The table's normal reaction on a jumper holding still on it, m g cos α [N].

    Parameters
    ----------
    total_mass_kg
        m, body and skis [kg].
    gravity_mps2
        g [m/s²].
    table_inclination_rad
        α, the table's slope below horizontal [rad].
    """
    return float(total_mass_kg * gravity_mps2 * np.cos(table_inclination_rad))
