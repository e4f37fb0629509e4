"""The records that flow ingest → fit → optimize → viz.

Frozen dataclasses in SI units (radians, metres, seconds, newtons), arrays
float64 with time on axis 0, made read-only on construction. Each stage is a
function from records to records; nothing is filled in place.

- :class:`Session` — what ingest read: film points in the table frame, the
  force log, settings, a lazy handle on the video.
- :class:`FitResult` — what fit found, including the :class:`TakeoffProblem`.
- :class:`TakeoffProblem` — everything NP(1..n) needs; also read directly from
  ``problem.toml``.
- :class:`StagedSolution` — the staged optimum, one row per stage (row 0 = start).
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field, fields
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from skijump.core.body import ARM_LANDMARKS, LANDMARKS, SegmentParameters
from skijump.core.settings import (
    Aerodynamics,
    Athlete,
    CalibrationMethod,
    ForceFitMethod,
    Hill,
    MomentumModel,
    Objective,
    OptimizeSettings,
    SolverMethod,
    StageBox,
    SyncMethod,
    UncertaintySettings,
)

if TYPE_CHECKING:  # core.season builds on these records
    from skijump.core.season import PooledCapacity

__all__ = [
    "ForceCoefficients",
    "TakeoffProblem",
    "StagedSolution",
    "ConsistentMotion",
    "ConsistentStart",
    "ConsistentWarmStart",
    "ConsistentSolution",
    "CalibrationReport",
    "FilmPoints",
    "ForceLog",
    "VideoSource",
    "SyncSettings",
    "FilterSettings",
    "LiftDragTable",
    "Session",
    "Kinematics",
    "ForceFitReport",
    "EventSource",
    "EventEvidence",
    "FitResult",
]


def _freeze(record: Any) -> None:
    """Make every ndarray field a read-only float64 (or int/bool) copy."""
    for f in fields(record):
        value = getattr(record, f.name)
        if isinstance(value, np.ndarray):
            array = np.array(value, dtype=value.dtype if value.dtype.kind in "biu" else np.float64)
            array.setflags(write=False)
            object.__setattr__(record, f.name, array)


def _check_shape(record: Any, name: str, shape: tuple[int | None, ...]) -> None:
    value = getattr(record, name)
    if value is None:
        return
    ok = value.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, value.shape,
                                                                              strict=True))
    if not ok:
        raise ValueError(f"{type(record).__name__}.{name}: expected shape {shape}, "
                         f"got {value.shape}")


@dataclass(frozen=True)
class ForceCoefficients:
    """Coefficients of Eq. (3.6), F = aθ3² + bθ3 + cθ4² + eθ4 + fθ3θ4 + h.

    In newtons with θ in radians (the paper printed gram-force; MODEL.md, "Units").
    """

    a: float
    b: float
    c: float
    e: float
    f: float
    h: float

    def as_array(self) -> NDArray[np.float64]:
        """``[a, b, c, e, f, h]`` [N, with θ in rad]."""
        return np.array([self.a, self.b, self.c, self.e, self.f, self.h])

    @classmethod
    def from_array(cls, values: Any) -> ForceCoefficients:
        a, b, c, e, f, h = (float(v) for v in values)
        return cls(a, b, c, e, f, h)

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in "abcefh"}


@dataclass(frozen=True)
class TakeoffProblem:
    """Everything the staged programs NP(1..n) need, resolved and in SI.

    Attributes
    ----------
    total_mass_kg
        m: body + skis [kg].
    inertia_kgm2
        I2..I7 about each segment's centre of mass [kg·m²], shape ``(6,)``.
    frontal_area_m2
        S2..S5 of Eq. (3.5) [m²], shape ``(4,)``.
    force
        F(θ3, θ4) of Eq. (3.6), in N with θ in rad.
    takeoff_duration_s
        T [s].
    lift_drag_ratio
        K_1..K_n, one per stage [-], shape ``(n,)``.
    initial_velocity_mps
        (v1⁰, v2⁰) [m/s], shape ``(2,)``.
    initial_posture_rad, final_posture_rad
        θ⁰ and θ^T of the motion law (3.8) [rad], shape ``(4,)``.
    friction_coefficient
        μ [-].
    gravity_mps2, air_density_kgpm3
        g [m/s²] and ρ [kg/m³].
    table_inclination_rad
        Slope of the table below horizontal [rad]; gravity is resolved into the
        table frame (0 in the paper; see SESSION_FORMAT.md).
    segments
        Segment masses, lengths, centres of mass; needed for
        ``angular_momentum = "exact"``, optional otherwise.
    method, grid_step_rad, stage_box, angular_momentum
        The solver choices (SESSION_FORMAT.md, ``[optimize]``).
    posture_limits_rad
        Lower and upper limit of each angle θ2..θ5 that every stage box is cut
        to [rad], shape ``(2, 4)``, ±inf where there is none: fit sets the knee
        and hip to the range filmed during take-off, where F(θ3, θ4) was
        measured (``optimize.force_domain = "filmed"``). ``None``: no limits,
        as in the paper.
    """

    total_mass_kg: float
    inertia_kgm2: NDArray[np.float64]
    frontal_area_m2: NDArray[np.float64]
    force: ForceCoefficients
    takeoff_duration_s: float
    lift_drag_ratio: NDArray[np.float64]
    initial_velocity_mps: NDArray[np.float64]
    initial_posture_rad: NDArray[np.float64]
    final_posture_rad: NDArray[np.float64]
    friction_coefficient: float = 0.0
    gravity_mps2: float = 9.8
    air_density_kgpm3: float = 1.225
    table_inclination_rad: float = 0.0
    segments: SegmentParameters | None = None
    method: SolverMethod = SolverMethod.CERTIFIED
    grid_step_rad: float = float(np.radians(0.5))
    stage_box: StageBox = StageBox.ENVELOPE
    angular_momentum: MomentumModel = MomentumModel.PAPER
    posture_limits_rad: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        if self.posture_limits_rad is not None:
            limits = np.asarray(self.posture_limits_rad, dtype=np.float64)
            if limits.shape != (2, 4) or np.any(np.isnan(limits)) or np.any(limits[0] > limits[1]):
                raise ValueError(f"TakeoffProblem.posture_limits_rad: expected (2, 4) lower <= "
                                 f"upper, got {limits!r}")
            object.__setattr__(self, "posture_limits_rad", limits)
        for name in ("inertia_kgm2", "frontal_area_m2", "lift_drag_ratio",
                     "initial_velocity_mps", "initial_posture_rad", "final_posture_rad"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=np.float64))
        _freeze(self)
        for name, shape in (("inertia_kgm2", (6,)), ("frontal_area_m2", (4,)),
                            ("lift_drag_ratio", (None,)), ("initial_velocity_mps", (2,)),
                            ("initial_posture_rad", (4,)), ("final_posture_rad", (4,))):
            _check_shape(self, name, shape)
        if self.angular_momentum is MomentumModel.EXACT and self.segments is None:
            raise ValueError("TakeoffProblem: angular_momentum 'exact' needs segments")

    @property
    def stages(self) -> int:
        """n, the number of stages."""
        return int(self.lift_drag_ratio.shape[0])

    @property
    def stage_duration_s(self) -> float:
        """Δt = T / n [s]."""
        return self.takeoff_duration_s / self.stages


@dataclass(frozen=True)
class StagedSolution:
    """The staged optimum: row 0 is the start, row j the optimum of NP(j).

    Attributes
    ----------
    time_s
        t_j = jΔt [s], shape ``(n+1,)``, 0 at take-off start.
    lift_drag_ratio
        K_j [-], shape ``(n+1,)``, NaN in row 0.
    posture_rad
        θ2..θ5 [rad], shape ``(n+1, 4)``.
    velocity_mps
        (v1, v2) of the centre of mass [m/s], shape ``(n+1, 2)``.
    force_n
        F(θ3^j, θ4^j) [N], shape ``(n+1,)``.
    momentum_residual
        Residual of the stage's momentum constraint [kg·m²·rad], shape ``(n+1,)``;
        0 in row 0.
    optimality_gap_mps
        Proved upper bound minus achieved speed per stage [m/s], shape
        ``(n+1,)``; NaN where the method proves nothing (grid), 0 in row 0.
    method
        The solver that produced it.
    """

    time_s: NDArray[np.float64]
    lift_drag_ratio: NDArray[np.float64]
    posture_rad: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    force_n: NDArray[np.float64]
    momentum_residual: NDArray[np.float64]
    optimality_gap_mps: NDArray[np.float64]
    method: SolverMethod

    def __post_init__(self) -> None:
        _freeze(self)
        n1 = self.time_s.shape[0]
        for name, shape in (("lift_drag_ratio", (n1,)), ("posture_rad", (n1, 4)),
                            ("velocity_mps", (n1, 2)), ("force_n", (n1,)),
                            ("momentum_residual", (n1,)), ("optimality_gap_mps", (n1,))):
            _check_shape(self, name, shape)

    @property
    def speed_mps(self) -> NDArray[np.float64]:
        """v = √(v1² + v2²) per row [m/s]."""
        return np.hypot(self.velocity_mps[:, 0], self.velocity_mps[:, 1])

    @property
    def takeoff_angle_rad(self) -> float:
        """atan2(v2, v1) at the last stage [rad]."""
        v1, v2 = self.velocity_mps[-1]
        return float(np.arctan2(v2, v1))


@dataclass(frozen=True)
class ConsistentMotion:
    """A take-off through the consistent model, one row per node of its time grid.

    docs/model.md, "Consistent model: beyond the paper". Positions in the
    table frame (x along the table, y up from its surface) [m]; ``time_s``
    from take-off start; ``posture_rad`` (k, 4) θ2..θ5 and ``posture_rate_radps``
    their rates; ``com_m``/``com_velocity_mps`` (k, 2); ``ankle_m`` (k, 2) the
    ankle sliding along the table at the filmed height; ``normal_force_n`` F
    by Newton's second law, ``force_capacity_n`` F_cap(θ3, θ4); ``cop_x_m`` the
    centre of pressure along the table (NaN where F < 1 N); ``joint_torque_nm``
    (k, 4) ankle, knee, hip and neck torques on the distal bodies (inverse
    dynamics, counter-clockwise positive); ``cop_bounds_x_m`` (k, 2) the heel
    and toe bounds of the centre of pressure along the table at each node
    (None where not known).
    """

    time_s: NDArray[np.float64]
    posture_rad: NDArray[np.float64]
    posture_rate_radps: NDArray[np.float64]
    com_m: NDArray[np.float64]
    com_velocity_mps: NDArray[np.float64]
    ankle_m: NDArray[np.float64]
    normal_force_n: NDArray[np.float64]
    force_capacity_n: NDArray[np.float64]
    cop_x_m: NDArray[np.float64]
    joint_torque_nm: NDArray[np.float64]
    cop_bounds_x_m: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        _freeze(self)
        k = self.time_s.shape[0]
        for name, shape in (("posture_rad", (k, 4)), ("posture_rate_radps", (k, 4)),
                            ("com_m", (k, 2)), ("com_velocity_mps", (k, 2)), ("ankle_m", (k, 2)),
                            ("normal_force_n", (k,)), ("force_capacity_n", (k,)),
                            ("cop_x_m", (k,)), ("joint_torque_nm", (k, 4)),
                            ("cop_bounds_x_m", (k, 2))):
            _check_shape(self, name, shape)

    @property
    def final_speed_mps(self) -> float:
        """|v| at the edge [m/s]."""
        return float(np.hypot(*self.com_velocity_mps[-1]))

    @property
    def takeoff_angle_rad(self) -> float:
        """atan2(v2, v1) at the edge [rad]."""
        v1, v2 = self.com_velocity_mps[-1]
        return float(np.arctan2(v2, v1))


@dataclass(frozen=True)
class ConsistentStart:
    """One start of the consistent model's multi-start: IPOPT's status and where it ended."""

    name: str
    status: str
    objective: float
    max_violation: float


@dataclass(frozen=True)
class ConsistentWarmStart:
    """Where the consistent model's two programs ended, to start a nearby solve from there.

    The decision vector of the transcription (θ, θ̇, θ̈, v1 per node, then the jerk
    per interval; units as those) and IPOPT's multipliers of its bounds and
    constraints, of reconciling film and plate (``reconciled_*``) and of the
    optimum (``optimum_*``; None where no start beat the filmed motion). The
    uncertainty's draws start from the nominal's (``solve_consistent(..., warm=)``).
    """

    reconciled_x: NDArray[np.float64]
    reconciled_lam_x: NDArray[np.float64]
    reconciled_lam_g: NDArray[np.float64]
    optimum_x: NDArray[np.float64] | None = None
    optimum_lam_x: NDArray[np.float64] | None = None
    optimum_lam_g: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        _freeze(self)


@dataclass(frozen=True)
class ConsistentSolution:
    """The consistent optimum (a local one), the filmed motion through the same model, the starts.

    ``improved`` is False when no start beat the filmed motion, which is then
    the answer; ``reconcile_status`` is IPOPT's status of reconciling film and
    plate into ``filmed``; ``capacity_margin_n`` is δ of F_cap = F_fit + δ;
    ``cop_bounds_m`` (heel, toe) relative to the ankle, the widest over the
    nodes (each node's are the motions' ``cop_bounds_x_m``), ``posture_bounds_rad``
    (2, 4) and ``rate_bounds_radps`` (4,) the bounds used (each widened to
    the filmed motion); ``filmed_within_foot`` whether film and plate were
    reconciled with the centre of pressure under the foot (else the foot was
    widened to the film's, docs/model.md); ``torque_bounds_nm`` the bound on
    |τ| at the ankle, knee and hip [N·m] (the filmed motion's peaks; None
    where the solve had none); ``warm_start`` where its programs ended (None
    where not kept).
    """

    optimum: ConsistentMotion
    filmed: ConsistentMotion
    objective: Objective
    objective_value: float
    filmed_objective_value: float
    starts: tuple[ConsistentStart, ...]
    improved: bool
    reconcile_status: str
    capacity_margin_n: float
    cop_bounds_m: tuple[float, float]
    posture_bounds_rad: NDArray[np.float64]
    rate_bounds_radps: NDArray[np.float64]
    filmed_within_foot: bool = True
    torque_bounds_nm: NDArray[np.float64] | None = None
    warm_start: ConsistentWarmStart | None = None

    def __post_init__(self) -> None:
        _freeze(self)


@dataclass(frozen=True)
class CalibrationReport:
    """How image points were taken to metres."""

    method: CalibrationMethod
    control_points: int = 0
    reprojection_rms_px: float = float("nan")
    reprojection_rms_m: float = float("nan")
    #: The homography's control points: image, in the points file's coordinates [px],
    #: and world, in the table frame [m], ((x, y), ...) each; empty without a homography.
    #: The uncertainty (docs/uncertainty.md) refits the homography to them.
    control_image_px: tuple[tuple[float, float], ...] = ()
    control_table_m: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class FilmPoints:
    """Digitised landmarks, in metres in the table frame.

    Attributes
    ----------
    source
        The points file.
    frame
        Frame numbers as in the file, consecutive integers, shape ``(n,)``.
    time_s
        ``frame / fps`` [s], shape ``(n,)`` (OUTPUTS.md: the film's clock).
    fps
        Frame rate [1/s].
    position_m
        Landmarks in the table frame [m], shape ``(n, 9, 2)`` in the order of
        :data:`~skijump.core.body.LANDMARKS`; x along the table in the direction
        of travel, y perpendicular, up. NaN where a point was not digitised;
        the arm landmarks (:data:`~skijump.core.body.ARM_LANDMARKS`) NaN in
        every frame when the arms were not filmed (:attr:`arms_filmed`).
    image_px
        The same points in the film's image coordinates (x right, y down) [px],
        shape ``(n, 9, 2)``, or ``None`` when the points were not in pixels.
    table_to_image
        3×3 homography taking table-frame metres to image pixels (y down), or
        ``None`` without an image.
    calibration
        How pixels became metres, with the reprojection error.
    takeoff_start_frame, takeoff_end_frame
        Events marked while digitising (frame numbers), if any.
    """

    source: Path
    frame: NDArray[np.int64]
    time_s: NDArray[np.float64]
    fps: float
    position_m: NDArray[np.float64]
    image_px: NDArray[np.float64] | None = None
    table_to_image: NDArray[np.float64] | None = None
    calibration: CalibrationReport = field(
        default_factory=lambda: CalibrationReport(CalibrationMethod.NONE))
    takeoff_start_frame: int | None = None
    takeoff_end_frame: int | None = None

    def __post_init__(self) -> None:
        _freeze(self)
        n = self.frame.shape[0]
        _check_shape(self, "time_s", (n,))
        _check_shape(self, "position_m", (n, len(LANDMARKS), 2))
        _check_shape(self, "image_px", (n, len(LANDMARKS), 2))
        _check_shape(self, "table_to_image", (3, 3))

    @property
    def landmarks(self) -> tuple[str, ...]:
        return LANDMARKS

    def landmark(self, name: str) -> NDArray[np.float64]:
        """One landmark's trajectory [m], shape ``(n, 2)``."""
        return self.position_m[:, LANDMARKS.index(name), :]

    @property
    def arms_filmed(self) -> bool:
        """False when every arm landmark is missing in every frame (arms not filmed)."""
        arms = [LANDMARKS.index(name) for name in ARM_LANDMARKS]
        return bool(np.isfinite(self.position_m[:, arms, 0]).any())


@dataclass(frozen=True)
class ForceLog:
    """The take-off table's force plate, in the table frame.

    Attributes
    ----------
    source
        The log file.
    time_s
        Force-plate clock [s], shape ``(m,)``, increasing.
    normal_n
        Force perpendicular to the table, on the jumper, up positive [N], shape ``(m,)``.
    tangential_n
        Force along the table [N], shape ``(m,)``; NaN when the log has none.
    valid
        False for samples flagged NaN or saturated, shape ``(m,)``.
    rate_hz
        Sample rate [Hz].
    threshold_n
        Loaded/unloaded threshold for event detection [N].
    channel
        Where in the log the normal force is, as messages name it (a column, or
        C3D platforms, e.g. ``"platforms 0+1 Fz (summed)"``).
    centre_of_pressure_m
        Centre of pressure in the log's own (laboratory) axes [m], shape
        ``(m, 3)``, NaN while unloaded; ``None`` when the log has none (C3D
        platforms only; several platforms' combined).
    """

    source: Path
    time_s: NDArray[np.float64]
    normal_n: NDArray[np.float64]
    tangential_n: NDArray[np.float64]
    valid: NDArray[np.bool_]
    rate_hz: float
    threshold_n: float = 50.0
    channel: str = ""
    centre_of_pressure_m: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        _freeze(self)
        m = self.time_s.shape[0]
        for name in ("normal_n", "tangential_n", "valid"):
            _check_shape(self, name, (m,))
        _check_shape(self, "centre_of_pressure_m", (m, 3))


@dataclass(frozen=True)
class VideoSource:
    """A lazy handle on the film: checked on ingest, decoded only by viz."""

    path: Path
    frame_count: int
    fps: float
    width_px: int
    height_px: int


@dataclass(frozen=True)
class SyncSettings:
    """``[sync]``: the force-plate time of film frame 0, or how to find it."""

    film_offset_s: float | None = 0.0
    method: SyncMethod = SyncMethod.OFFSET


@dataclass(frozen=True)
class FilterSettings:
    """``[filter]`` (optional): low-pass cut-off and the longest gap a spline may bridge."""

    cutoff_hz: float | None = None  # None: residual analysis (Winter)
    order: int = 2
    max_gap_frames: int = 5


@dataclass(frozen=True)
class LiftDragTable:
    """``wind_tunnel.csv``: K measured at postures, for interpolation by posture."""

    source: Path
    posture_rad: NDArray[np.float64]  # (k, 4)
    lift_drag_ratio: NDArray[np.float64]  # (k,)

    def __post_init__(self) -> None:
        _freeze(self)


@dataclass(frozen=True)
class Session:
    """One jump, read and validated: what ingest hands to fit."""

    session_id: str
    root: Path
    athlete: Athlete
    hill: Hill
    film: FilmPoints
    force: ForceLog
    aerodynamics: Aerodynamics
    optimize: OptimizeSettings
    sync: SyncSettings = field(default_factory=SyncSettings)
    filter: FilterSettings = field(default_factory=FilterSettings)
    video: VideoSource | None = None
    lift_drag_table: LiftDragTable | None = None
    uncertainty: UncertaintySettings = field(default_factory=UncertaintySettings)
    date: dt.date | None = None  # ``[session] date`` (a datetime is a date too); None: not given
    #: ``optimize.force_fit = "athlete"``: the pooled fit read from ``optimize.pooled_fit``.
    pooled_fit: PooledCapacity | None = None


def columns_at(time_s: float, sample_time_s: NDArray[np.float64],
               values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each column of ``values`` at ``time_s``, linearly interpolated between samples.

    The one NaN policy for reading the film at an instant (take-off start, the
    edge): a sample with NaN in a column is skipped for that column; a column
    with no finite sample gives NaN. Outside the samples the nearest end holds.

    Parameters
    ----------
    time_s
        The instant [s], on the samples' clock.
    sample_time_s
        Sample times [s], shape ``(n,)``, increasing.
    values
        Samples, shape ``(n, k)``, in any unit.

    Returns
    -------
    numpy.ndarray
        Shape ``(k,)``, in the unit of ``values``.
    """
    out = np.full(values.shape[1], np.nan)
    for i, column in enumerate(values.T):
        ok = np.isfinite(column)
        if ok.any():
            out[i] = np.interp(time_s, sample_time_s[ok], column[ok])
    return out


@dataclass(frozen=True)
class Kinematics:
    """The filmed motion after filtering, one row per film frame.

    ``posture_rad`` (n, 4) θ2..θ5; ``com_m`` (n, 2) and ``com_velocity_mps`` (n, 2)
    in the table frame; ``force_n`` (n,) the normal force resampled to the film
    (NaN outside the log); ``position_m`` (n, 9, 2) the landmarks, fitted frame
    by frame as a rigid chain on the film's segment lengths, then low-passed.

    ``com_velocity_mps`` is, over the take-off and the first 0.1 s of flight,
    the plate's impulse (with friction, drag, lift and gravity) integrated and
    fitted to the filmed centre of mass; outside that window, or when the
    forces disagree with the film, the low-passed film differentiated
    (:mod:`skijump.fit.impulse`; ``FitResult.sources["com_velocity_mps"]``
    says which).
    """

    frame: NDArray[np.int64]
    time_s: NDArray[np.float64]
    posture_rad: NDArray[np.float64]
    com_m: NDArray[np.float64]
    com_velocity_mps: NDArray[np.float64]
    force_n: NDArray[np.float64]
    position_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        _freeze(self)
        n = self.frame.shape[0]
        for name, shape in (("time_s", (n,)), ("posture_rad", (n, 4)), ("com_m", (n, 2)),
                            ("com_velocity_mps", (n, 2)), ("force_n", (n,)),
                            ("position_m", (n, len(LANDMARKS), 2))):
            _check_shape(self, name, shape)

    def state_at(self, time_s: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Filmed posture θ2..θ5 [rad] (4,) and centre-of-mass velocity [m/s] (2,) at ``time_s``.

        ``time_s`` on the film's clock; NaN frames skipped per column
        (:func:`columns_at`). Fit (take-off start), the headline and the replay
        (the edge) all read the film at an instant through this.
        """
        return (columns_at(time_s, self.time_s, self.posture_rad),
                columns_at(time_s, self.time_s, self.com_velocity_mps))


@dataclass(frozen=True)
class ForceFitReport:
    """F(θ3, θ4) as fitted, with the diagnostics a biomechanist checks."""

    coefficients: ForceCoefficients
    method: ForceFitMethod
    rms_n: float
    loo_rms_n: float
    condition_number: float
    warnings: tuple[str, ...] = ()


class EventSource(StrEnum):
    """The evidence that decided a take-off event (``fit.json`` ``events.*.decided_by``)."""

    FILM_MARKS = "film marks"  # film.takeoff_start_frame / takeoff_end_frame
    FORCE_PLATE = "force plate"  # the rise from the in-run level / the drop at the edge
    FILM = "film"  # the film's motion: the extension's onset / the ankle leaving the table


@dataclass(frozen=True)
class EventEvidence:
    """One take-off event: its candidates on the film's clock [s] and which decided it.

    ``name`` is ``"takeoff_start"`` or ``"takeoff_end"``; ``marked_s`` the
    film mark, ``plate_s`` the force plate's (the force's rise from its in-run
    level, or its drop at the edge), ``film_s`` the film's motion's (the
    knee/hip extension leaving its in-run level, or the ankle leaving the
    table), ``plate_loading_s`` the plate's loading, for the start; ``None``
    where that evidence is missing. ``decided_by`` names the one chosen and
    ``reason`` says why.
    """

    name: str
    chosen_s: float
    decided_by: EventSource
    reason: str
    marked_s: float | None = None
    plate_s: float | None = None
    film_s: float | None = None
    plate_loading_s: float | None = None


@dataclass(frozen=True)
class FitResult:
    """What fit found: the filmed kinematics, events, parameters and the problem.

    Times are on the film's clock (OUTPUTS.md). ``sources`` says where each
    value came from (``{"takeoff_duration_s": "force plate", ...}``).

    The diagnostics the plausibility checks read (:mod:`skijump.judge`):
    ``stature_length_m``, the segment table's lengths of B1..B7 for the
    athlete's stature [m] (7,), beside the film's in ``segments``;
    ``com_residual_rms_m`` and ``com_lowpass_rms_m``, the RMS [m] (2,) of the
    plate's integrated trajectory against the filmed centre of mass and of
    what the low-pass removed over the same frames (``None`` where the plate
    does not cover the take-off). ``events``: the evidence for take-off start
    and end (:class:`EventEvidence`).
    """

    kinematics: Kinematics
    takeoff_start_s: float
    takeoff_end_s: float
    film_offset_s: float
    filter_cutoff_hz: float
    segments: SegmentParameters
    inertia_table: str
    force_fit: ForceFitReport
    problem: TakeoffProblem
    sources: dict[str, str] = field(default_factory=dict)
    stature_length_m: NDArray[np.float64] | None = None
    com_residual_rms_m: NDArray[np.float64] | None = None
    com_lowpass_rms_m: NDArray[np.float64] | None = None
    events: tuple[EventEvidence, ...] = ()

    @property
    def takeoff_duration_s(self) -> float:
        return self.takeoff_end_s - self.takeoff_start_s
