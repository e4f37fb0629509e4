"""The input uncertainties: one named source each, its default spread and how a draw applies it.

Each source is one factor of the sensitivity analysis. A factor's value is a
uniform number u in [0, 1) (a coordinate of SALib's Sobol' design); the source
turns it into its perturbation through a generator seeded by (seed, source, u),
so a source may perturb many numbers at once (every digitised point, every
segment) and still be one factor. Each source's distribution and why it is
what it is: docs/uncertainty.md. A spread of 0 leaves its input exactly at the
nominal value, but for the digitising: a refitted draw's film is the fit's model of
the film (:func:`model_film`) plus the digitising noise, so at 0 it is the model.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from skijump.core.records import FitResult, Session
from skijump.core.settings import UNCERTAINTY_SOURCES

__all__ = ["Source", "SourceInfo", "SOURCES", "FIT_SOURCES", "resolve_spreads",
           "source_generator", "metres_per_px",
           "calibration_scale_sd", "control_noise_px", "control_residual_dof",
           "event_timing_sd", "model_film", "perturb_points", "perturb_calibration"]


class Source(StrEnum):
    """The input uncertainties (``[uncertainty.spread]`` keys)."""

    DIGITISING = "digitising_px"
    CALIBRATION = "calibration_scale"
    SYNC = "sync_s"
    SEGMENTS = "segments_rel"
    FRONTAL_AREA = "frontal_area_rel"
    LIFT_DRAG = "lift_drag_rel"
    FORCE_FIT = "force_fit_bootstrap"
    AIR_DENSITY = "air_density_rel"
    CALIBRATION_POINTS = "calibration_px"
    EVENTS = "takeoff_timing_s"


@dataclass(frozen=True)
class SourceInfo:
    """What a source perturbs, in what unit, with what default spread.

    Attributes
    ----------
    unit
        The unit of the spread (the standard deviation, or the bootstrap's
        residual scale).
    default
        The documented default spread, or ``None`` where it is read from the
        session (:func:`resolve_spreads`).
    what
        One line for docs and summaries.
    """

    unit: str
    default: float | None
    what: str


#: The registry of sources (docs/uncertainty.md gives each one's justification).
SOURCES: Mapping[Source, SourceInfo] = {
    Source.DIGITISING: SourceInfo(
        "px", 1.0, "independent Gaussian noise on every digitised point, each axis, about "
        "the fit's model of the film (model_film)"),
    Source.CALIBRATION: SourceInfo(
        "-", None, "one Gaussian scale error of the table frame, about the edge (a film "
        "without control points; with them calibration_px draws the calibration)"),
    Source.SYNC: SourceInfo(
        "s", None, "a Gaussian error of the film/force offset"),
    Source.SEGMENTS: SourceInfo(
        "-", 0.10, "independent Gaussian relative errors of the six inertias I2..I7 and the "
        "seven segment masses (renormalised to the athlete's mass)"),
    Source.FRONTAL_AREA: SourceInfo(
        "-", 0.10, "independent Gaussian relative errors of S2..S5"),
    Source.LIFT_DRAG: SourceInfo(
        "-", 0.15, "one Gaussian relative error of every stage's K together"),
    Source.FORCE_FIT: SourceInfo(
        "-", 1.0, "F(theta3, theta4) refitted to its fit plus resampled residuals (bootstrap), "
        "the residuals scaled by the spread"),
    Source.AIR_DENSITY: SourceInfo(
        "-", 0.03, "one Gaussian relative error of the air density"),
    Source.CALIBRATION_POINTS: SourceInfo(
        "px", None, "Gaussian noise on the control points' image coordinates, the homography "
        "refitted (its SD drawn about the spread from the reprojection residual's chi-square)"),
    Source.EVENTS: SourceInfo(
        "s", None, "independent uniform errors of the take-off start and end, SD the spread"),
}

#: Sources that change the film or the sync: a draw with any of them is refitted.
FIT_SOURCES: frozenset[Source] = frozenset({Source.DIGITISING, Source.CALIBRATION, Source.SYNC,
                                            Source.CALIBRATION_POINTS})

#: Relative scale error when the film has no calibration report (points given in metres).
UNCALIBRATED_SCALE = 0.005
#: Metres per pixel when the film has no image coordinates (points given in metres).
UNCALIBRATED_METRES_PER_PX = 0.005


def metres_per_px(session: Session, /) -> float:
    """The film's scale [m/px]: the calibration's reprojection RMS in m over that in px.

    :data:`UNCALIBRATED_METRES_PER_PX` when the film was given in metres.
    """
    report = session.film.calibration
    if math.isfinite(report.reprojection_rms_px) and report.reprojection_rms_px > 0 and \
            math.isfinite(report.reprojection_rms_m):
        return float(report.reprojection_rms_m / report.reprojection_rms_px)
    return UNCALIBRATED_METRES_PER_PX


#: Parameters of a plane homography (the degrees of freedom its residuals lose).
HOMOGRAPHY_PARAMETERS = 8


def control_residual_dof(session: Session, /) -> int:
    """Degrees of freedom of the homography's reprojection residual: 2k − 8 (0 without one)."""
    k = len(session.film.calibration.control_image_px)
    return max(2 * k - HOMOGRAPHY_PARAMETERS, 0)


def control_noise_px(session: Session, /) -> float:
    """Default SD of the control points' clicking noise, per image axis [px].

    From the homography's reprojection residual: RMS r over k points of the
    2-D residual, so Σ|r_i|² = k r² estimates (2k − 8) σ² (eight parameters
    fitted, Hartley & Zisserman 2003, 5.1.3): σ = r √(k / (2k − 8)). 0 when the
    film has no homography or too few points to leave a residual (then
    ``calibration_scale`` stands in).
    """
    report = session.film.calibration
    dof = control_residual_dof(session)
    if dof == 0 or not math.isfinite(report.reprojection_rms_px):
        return 0.0
    k = len(report.control_image_px)
    return float(report.reprojection_rms_px * math.sqrt(k / dof))


def event_timing_sd(session: Session, /) -> float:
    """Default SD of the take-off events' timing error [s].

    An event marked on the film (or found from its motion) is known to a frame,
    one found on the force plate to a sample: a uniform error over that step
    has SD step / √12. The coarser of the two events' steps.
    """
    marked = session.film.takeoff_start_frame is not None or \
        session.film.takeoff_end_frame is not None
    step = 1.0 / session.film.fps if marked or not math.isfinite(session.force.rate_hz) \
        else 1.0 / session.force.rate_hz
    return step / math.sqrt(12.0)


def calibration_scale_sd(session: Session, /) -> float:
    """Default relative scale error of the table frame [-].

    0 when the film has a homography with a residual: ``calibration_px`` then
    draws the calibration itself. Otherwise the calibration's reprojection RMS
    [m] over the diagonal of the filmed points' bounding box [m] (a homography
    fitted to exactly four points), :data:`UNCALIBRATED_SCALE` without a
    calibration report.
    """
    if control_noise_px(session) > 0:
        return 0.0
    rms_m = session.film.calibration.reprojection_rms_m
    points = session.film.position_m.reshape(-1, 2)
    points = points[np.all(np.isfinite(points), axis=1)]
    if not math.isfinite(rms_m) or points.shape[0] < 2:
        return UNCALIBRATED_SCALE
    diagonal = float(np.hypot(*(points.max(axis=0) - points.min(axis=0))))
    return float(rms_m / diagonal) if diagonal > 0 else UNCALIBRATED_SCALE


def resolve_spreads(session: Session, overrides: Mapping[str, float] | None = None
                    ) -> dict[Source, float]:
    """Every source's spread: the session's ``[uncertainty.spread]``, else the default.

    Defaults read from the session: calibration (:func:`calibration_scale_sd`,
    :func:`control_noise_px`), sync (a uniform error over one film frame:
    1 / (fps sqrt 12) [s]), event timing (:func:`event_timing_sd`).
    """
    given = dict(session.uncertainty.spread_dict() if overrides is None else overrides)
    spreads: dict[Source, float] = {}
    for source, info in SOURCES.items():
        if source.value in given:
            spreads[source] = float(given[source.value])
        elif source is Source.CALIBRATION:
            spreads[source] = calibration_scale_sd(session)
        elif source is Source.SYNC:
            spreads[source] = 1.0 / (session.film.fps * math.sqrt(12.0))
        elif source is Source.CALIBRATION_POINTS:
            spreads[source] = control_noise_px(session)
        elif source is Source.EVENTS:
            spreads[source] = event_timing_sd(session)
        else:
            assert info.default is not None
            spreads[source] = info.default
    return spreads


def source_generator(seed: int, source: Source, u: float) -> np.random.Generator:
    """The generator a source draws its perturbation from, for factor value ``u`` in [0, 1)."""
    return np.random.default_rng([seed, UNCERTAINTY_SOURCES.index(source.value),
                                  int(u * 2.0**53)])


def model_film(fitted: FitResult, /, *, fps: float) -> NDArray[np.float64]:
    """The fit's model of the filmed landmarks [m] (n, 9, 2): what a film's draw is made from.

    The low-passed landmarks (``Kinematics.position_m``: the rigid chain fitted
    frame by frame, then low-passed), each frame moved as a whole so that their
    centre of mass follows the fit's own path: the integral (trapezoidal, over the
    film's instants) of the fit's velocity ``Kinematics.com_velocity_mps`` where
    it differs from the low-passed centre of mass differentiated (over the take-off
    and the first flight, where the plate's impulse gives it), the constant of
    integration making the move's mean over those frames zero (``fps``: the film's
    rate [1/s], the step the fit differentiated with). A translation moves
    neither a posture nor a length, and moves the centre of mass by itself.

    Why: the parametric bootstrap draws new data from the fitted model plus noise of
    the estimated size (Efron & Tibshirani 1993, §6.5), so that a draw has the
    noise the film has, not the film's noise and the draw's on top (docs/
    uncertainty.md, "What a draw of the film is made from"). The low-pass alone is
    not that model for the centre of mass: it rounds the step of the acceleration at
    the edge, and a film drawn about it reads a filmed speed 0.02 m/s off the
    nominal on li-baoquan-k45; the fit takes the centre of mass's path there from
    the plate, so the model does too.
    """
    from scipy.integrate import cumulative_trapezoid

    from skijump.fit.kinematics import com_velocity

    kinematics = fitted.kinematics
    change = kinematics.com_velocity_mps - com_velocity(kinematics.com_m, fps)
    changed = np.any(change != 0.0, axis=1) & np.all(np.isfinite(change), axis=1)
    if not changed.any():
        return np.array(kinematics.position_m)
    shift = cumulative_trapezoid(np.where(changed[:, None], change, 0.0), kinematics.time_s,
                                 axis=0, initial=0.0)
    shift -= shift[changed].mean(axis=0)
    return np.asarray(kinematics.position_m + shift[:, None, :], dtype=np.float64)


def perturb_points(points_m: NDArray[np.float64], *, noise_m: float, scale: float,
                   rng: np.random.Generator) -> NDArray[np.float64]:
    """Digitised points [m] (n, 9, 2) with Gaussian noise of ``noise_m`` and scaled by 1 + scale.

    The scale is about the table frame's origin (the edge); NaN stays NaN.
    """
    noise = rng.standard_normal(points_m.shape) * noise_m if noise_m > 0 else 0.0
    return (1.0 + scale) * (points_m + noise)



def perturb_calibration(session: Session, points_m: NDArray[np.float64], *, noise_px: float,
                        rng: np.random.Generator) -> NDArray[np.float64]:
    """Points [m] (..., 2) moved by a homography refitted to noisy control points.

    The control points' image coordinates get Gaussian noise of SD σ per axis,
    σ = ``noise_px`` × √(ν / χ²_ν) with ν = 2k − 8: the noise SD itself is only
    known through the k points' residual, and σ² ν / s² ~ χ²_ν (the scaled
    inverse χ² of a variance estimated with ν degrees of freedom). The
    homography image → table is refitted (:func:`skijump.ingest.calibration.
    homography_calibration`, the one ingest used) to them and to the unperturbed
    points, and the points move by the refit composed with the inverse of the
    unperturbed fit, so that σ = 0 leaves them exactly. NaN stays NaN.
    """
    from skijump.core.geometry import apply_homography
    from skijump.ingest.calibration import ControlPoints, homography_calibration

    report = session.film.calibration
    dof = control_residual_dof(session)
    if noise_px <= 0 or dof == 0:
        return points_m
    image = np.array(report.control_image_px, dtype=np.float64)
    table = np.array(report.control_table_m, dtype=np.float64)
    sd = noise_px * math.sqrt(dof / float(rng.chisquare(dof)))
    lines = tuple(range(len(image)))
    source = str(session.film.source)
    nominal = homography_calibration(ControlPoints(source, image, table, lines)).image_to_world
    drawn = homography_calibration(ControlPoints(
        source, image + sd * rng.standard_normal(image.shape), table, lines)).image_to_world
    shift = drawn @ np.linalg.inv(nominal)
    return apply_homography(shift / shift[2, 2], points_m)
