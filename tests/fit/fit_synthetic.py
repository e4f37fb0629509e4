"""Synthetic sessions with known analytic motion, built from the core body model."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from scipy.integrate import cumulative_trapezoid

from skijump.core.body import (
    LANDMARKS,
    SegmentParameters,
    joint_positions,
    segment_com_positions,
    system_com,
)
from skijump.core.model import motion_fraction
from skijump.core.records import FilmPoints, ForceLog, Session
from skijump.core.settings import Aerodynamics, Athlete, Hill, OptimizeSettings
from skijump.fit.force import design_matrix

#: A known quadratic F(θ3, θ4) [N, θ in rad], positive over the synthetic path.
TRUE_FORCE = np.array([300.0, -400.0, 250.0, 100.0, -150.0, 1500.0])

THETA0_DEG = np.array([80.0, 82.0, 38.0, 99.0])
THETAT_DEG = np.array([90.0, 170.0, 140.0, 160.0])

SEGMENTS = SegmentParameters(
    mass_kg=np.array([11.8, 5.4, 17.5, 26.4, 4.8, 3.3, 2.8]),
    length_m=np.array([2.1, 0.43, 0.41, 0.50, 0.32, 0.28, 0.26]),
    com_fraction=np.array([0.5, 0.56, 0.59, 0.56, 0.63, 0.58, 0.68]),
    inertia_kgm2=np.array([4.0, 0.058, 0.31, 0.85, 0.027, 0.018, 0.037]),
    arm_offset_rad=np.array([np.pi - 0.3, np.pi - 0.1]),
)


#: Each angle follows the cycloidal law in time τ^p: the hip lags the knee, so that
#: (θ3, θ4) moves along a curve, not a line (a line makes (3.6) singular).
TIME_EXPONENT = np.array([1.0, 1.0, 1.6, 1.0])


def posture_at(time_s, *, start_s: float, duration_s: float, theta0_deg=THETA0_DEG,
               thetat_deg=THETAT_DEG, time_exponent=TIME_EXPONENT) -> np.ndarray:
    """Cycloidal posture change over the take-off, constant before and after [rad]."""
    tau = np.clip((np.asarray(time_s) - start_s) / duration_s, 0.0, 1.0)
    s = motion_fraction(tau[:, np.newaxis] ** np.asarray(time_exponent), 1.0)
    return np.radians(theta0_deg + s * (thetat_deg - theta0_deg))


def landmarks(posture_rad: np.ndarray, ankle_m: np.ndarray) -> np.ndarray:
    """Landmarks (n, 9, 2) of the chain at these postures and ankle positions."""
    joints = joint_positions(posture_rad, SEGMENTS, ankle_m=ankle_m)
    points = np.empty((posture_rad.shape[0], len(LANDMARKS), 2))
    ski_offset = np.array([0.0, -0.08])
    joints["ski_tip"] = ankle_m + ski_offset + np.array([1.2, 0.0])
    joints["ski_tail"] = ankle_m + ski_offset + np.array([-0.9, 0.0])
    for i, name in enumerate(LANDMARKS):
        points[:, i, :] = joints[name]
    return points


GRAVITY_MPS2 = 9.8  # OptimizeSettings' default
#: Steps of the integration of the vertical motion [s].
_FINE_S = 1e-5


def _law(start_s, duration_s, thetat_deg, time_exponent):
    return dict(start_s=start_s, duration_s=duration_s, thetat_deg=thetat_deg,
                time_exponent=time_exponent)


def _vertical_motion(time_s, *, start_s, duration_s, thetat_deg, time_exponent,
                     force_coefficients):
    """Rise [m] and v2 [m/s] of the centre of mass from take-off start (0 before).

    No air, a level table: ÿ = F(θ)/m − g on the plate, −g after the edge.
    """
    law = _law(start_s, duration_s, thetat_deg, time_exponent)
    t_end = max(float(np.max(time_s)), start_s)
    fine = np.linspace(start_s, t_end, int(np.ceil((t_end - start_s) / _FINE_S)) + 1)
    p = posture_at(fine, **law)
    loaded = fine <= start_s + duration_s
    force = np.where(loaded, design_matrix(p[:, 1], p[:, 2]) @ np.asarray(force_coefficients),
                     0.0)
    v2 = cumulative_trapezoid(force / SEGMENTS.total_mass_kg - GRAVITY_MPS2, fine, initial=0.0)
    rise = cumulative_trapezoid(v2, fine, initial=0.0)
    t = np.asarray(time_s)
    after = t >= start_s
    return np.where(after, np.interp(t, fine, rise), 0.0), np.where(after, np.interp(t, fine, v2),
                                                                     0.0)


def true_com_velocity(time_s, *, start_s: float = 0.1, duration_s: float = 0.2,
                      speed_mps: float = 18.0, force_coefficients=TRUE_FORCE,
                      thetat_deg=THETAT_DEG, time_exponent=TIME_EXPONENT) -> np.ndarray:
    """The centre of mass's velocity in :func:`make_session`'s jump [m/s], shape ``(n, 2)``."""
    _, v2 = _vertical_motion(time_s, start_s=start_s, duration_s=duration_s,
                             thetat_deg=thetat_deg, time_exponent=time_exponent,
                             force_coefficients=force_coefficients)
    return np.stack([np.full_like(v2, speed_mps), v2], axis=-1)


def make_session(
    *,
    fps: float = 200.0,
    frames: int = 100,
    first_frame: int = 0,
    start_s: float = 0.1,
    duration_s: float = 0.2,
    speed_mps: float = 18.0,
    film_offset_s: float = 0.05,
    noise_m: float = 0.0,
    rate_hz: float = 1000.0,
    force_coefficients=TRUE_FORCE,
    thetat_deg=THETAT_DEG,
    time_exponent=TIME_EXPONENT,
    seed: int = 0,
    root: Path = Path("/synthetic/session"),
    **optimize,
) -> Session:
    """A session whose truth is known: cycloidal posture, the forces' motion, no air.

    The force plate reads F(θ3, θ4) (``force_coefficients``) while loaded,
    from ``start_s`` to ``start_s + duration_s`` on the film clock, 0 outside.
    The centre of mass moves as those forces and gravity say (no air, no
    friction, a level table; ``true_com_velocity``): at ``speed_mps`` along
    the table and still across it before take-off start, then rising by
    ÿ = F/m − g. The ankle follows from the posture (it leaves the table
    surface: the synthetic plate's F is not the force the posture change needs).
    """
    frame = np.arange(first_frame, first_frame + frames)
    time = frame / fps
    law = _law(start_s, duration_s, thetat_deg, time_exponent)
    posture = posture_at(time, **law)
    relative = system_com(segment_com_positions(posture, SEGMENTS), SEGMENTS.mass_kg)
    still = system_com(segment_com_positions(posture_at(np.array([start_s]), **law), SEGMENTS),
                       SEGMENTS.mass_kg)[0]
    rise, _ = _vertical_motion(time, force_coefficients=force_coefficients, **law)
    com = np.stack([speed_mps * time, 0.1 + rise], axis=-1) + still
    points = landmarks(posture, com - relative)
    if noise_m:
        points = points + np.random.default_rng(seed).normal(0.0, noise_m, points.shape)
    plate_time = np.arange(time[0] + film_offset_s - 0.05, time[-1] + film_offset_s + 0.05,
                           1.0 / rate_hz)
    film_clock = plate_time - film_offset_s
    loaded = (film_clock >= start_s) & (film_clock <= start_s + duration_s)
    p = posture_at(film_clock, **law)
    normal = np.where(loaded, design_matrix(p[:, 1], p[:, 2]) @ np.asarray(force_coefficients),
                      0.0)
    film = FilmPoints(source=root / "film_points.csv", frame=frame, time_s=time, fps=fps,
                      position_m=points)
    force = ForceLog(source=root / "force_plate.csv", time_s=plate_time, normal_n=normal,
                     tangential_n=np.full_like(normal, np.nan),
                     valid=np.ones(normal.shape, dtype=bool), rate_hz=rate_hz)
    settings = OptimizeSettings(**optimize)
    session = Session(
        session_id="synthetic", root=root,
        athlete=Athlete("Synthetic", stature_m=1.70, body_mass_kg=62.0, ski_mass_kg=10.0),
        hill=Hill(), film=film, force=force,
        aerodynamics=Aerodynamics(frontal_area_m2=np.zeros(4),  # no air
                                  lift_drag_ratio=(0.1,) * settings.stages),
        optimize=settings,
    )
    return dataclasses.replace(session, sync=dataclasses.replace(session.sync,
                                                                 film_offset_s=film_offset_s))


def with_film(session: Session, **changes) -> Session:
    return dataclasses.replace(session, film=dataclasses.replace(session.film, **changes))


def with_force(session: Session, **changes) -> Session:
    return dataclasses.replace(session, force=dataclasses.replace(session.force, **changes))
