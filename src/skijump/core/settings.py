"""The settings every stage reads: the choices (one enum each) and the records of
``[athlete]``, ``[hill]``, ``[aerodynamics]``, ``[optimize]`` and ``[uncertainty]``.

They mean the same in ``session.toml`` and ``problem.toml`` (shared/spec/SESSION_FORMAT.md).
Reading them from TOML (the strict :class:`~skijump.ingest.settings.TableReader` and the
``parse_*`` functions) is ingest's job (:mod:`skijump.ingest.settings`);
:func:`check_stage_count` stays here because the fit checks it too.

Degrees appear only in the files; the records hold radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from skijump.core.body import POSTURE_KEYS
from skijump.core.hill import HillParameters
from skijump.errors import ConfigError

__all__ = [
    "Sex",
    "SolverMethod",
    "Objective",
    "StageBox",
    "MomentumModel",
    "ForceFitMethod",
    "ForceDomain",
    "InertiaSource",
    "SyncMethod",
    "CalibrationMethod",
    "Athlete",
    "Hill",
    "Aerodynamics",
    "OptimizeSettings",
    "UncertaintySettings",
    "UNCERTAINTY_SOURCES",
    "FRONTAL_AREA_KEYS",
    "INERTIA_KEYS",
    "check_stage_count",
]

#: Keys of ``aerodynamics.frontal_area_m2``: S2..S5 of Eq. (3.5).
FRONTAL_AREA_KEYS: tuple[str, ...] = ("shank", "thigh", "trunk", "head")
#: Keys of an explicit ``optimize.inertia``: I2..I7 in kg·m², both sides together.
INERTIA_KEYS: tuple[str, ...] = ("shank", "thigh", "trunk", "head", "upper_arm", "forearm")


class Sex(StrEnum):
    """Selects the regression table for segment parameters."""

    MALE = "male"
    FEMALE = "female"


class Objective(StrEnum):
    """What each NP(j), and the consistent model at the edge, maximises (``optimize.objective``)."""

    SPEED = "speed"  # the paper's: the centre-of-mass speed at the end of the stage
    DISTANCE = "distance"  # beyond the paper: the distance flown on the session's hill


class SolverMethod(StrEnum):
    """How each NP(j) is solved (``optimize.method``)."""

    CERTIFIED = "certified"  # proved global optimum to a stated tolerance
    GRID = "grid"  # the paper's direct grid search


class TakeoffModel(StrEnum):
    """Which optimum the headline leads with (``optimize.model``); both are computed."""

    PAPER = "paper"  # the paper's staged programs NP(1..n)
    CONSISTENT = "consistent"  # beyond the paper: one physically consistent optimal control


class StageBox(StrEnum):
    """Reading of the stage box R(j) (MODEL.md, "The motion law and the stage boxes")."""

    ENVELOPE = "envelope"  # θ^(j−1) ≤ θ ≤ θ(t_j), ends ordered by min/max
    LITERAL = "literal"  # θ(t_(j−1)) ≤ θ ≤ θ(t_j), as printed


class MomentumModel(StrEnum):
    """Angular momentum constraint of each stage (MODEL.md, "Angular momentum")."""

    PAPER = "paper"  # Eq. (3.11) with I5
    EXACT = "exact"  # h(θ*)·Δθ = 0, the full angular momentum about the centre of mass


class ForceFitMethod(StrEnum):
    """How F(θ3, θ4) of Eq. (3.6) is fitted to the force plate."""

    SIX_POINT = "six-point"  # the paper's interpolation through six instants
    LEAST_SQUARES = "least-squares"  # over all synced samples
    ALONG_PATH = "along-path"  # quadratic in the position along the samples' path only
    ATHLETE = "athlete"  # the athlete's pooled fit (``skijump athlete``), ``optimize.pooled_fit``


class ForceDomain(StrEnum):
    """Where the optimum may draw on F(θ3, θ4) (``optimize.force_domain``)."""

    FILMED = "filmed"  # knee and hip within the range filmed during take-off
    ANYWHERE = "anywhere"  # the paper: wherever the motion law leads, F extrapolated


class SyncMethod(StrEnum):
    """``sync.method``: how the force-plate time of film frame 0 is found."""

    OFFSET = "offset"  # sync.film_offset_s, given
    TAKEOFF_END = "takeoff-end"  # film.takeoff_end_frame aligned with the force drop (fit)


class CalibrationMethod(StrEnum):
    """How image points were taken to metres (``fit.json`` ``calibration.method``)."""

    HOMOGRAPHY = "homography"  # a plane-to-plane homography from control points
    SCALE = "scale"  # film.calibration metres_per_px and origin_px
    NONE = "none"  # points already in m or mm


class InertiaSource(StrEnum):
    """Where the segment inertias come from (``optimize.inertia``)."""

    REGRESSION = "regression"  # Zatsiorsky–Seluyanov multiple regression
    DE_LEVA = "de-leva"  # de Leva (1996) proportions
    EXPLICIT = "explicit"  # given in the file, kg·m²


@dataclass(frozen=True)
class Athlete:
    """The jumper (``[athlete]``)."""

    name: str
    stature_m: float
    body_mass_kg: float
    ski_mass_kg: float
    sex: Sex = Sex.MALE
    id: str = ""  # ``[athlete] id``: who jumped; ingest makes "" the session's own id

    @property
    def total_mass_kg(self) -> float:
        """Body + skis: the paper's m [kg]."""
        return self.body_mass_kg + self.ski_mass_kg


@dataclass(frozen=True)
class Hill:
    """The hill (``[hill]``): its name, the table's slope, and (optionally) its FIS profile."""

    name: str = ""
    table_inclination_rad: float = 0.0  # slope of the table below horizontal
    profile: HillParameters | None = None  # the certificate's parameters, for the flight


@dataclass(frozen=True)
class Aerodynamics:
    """Frontal areas S2..S5 and the lift/drag ratio K (``[aerodynamics]``).

    Exactly one of ``lift_drag_ratio`` (per stage) and ``lift_drag_table`` (a
    file name in the session folder) is set.
    """

    frontal_area_m2: NDArray[np.float64]  # (4,) S2..S5 [m^2]
    lift_drag_ratio: tuple[float, ...] | None = None
    lift_drag_table: str | None = None


#: ``optimize.final_posture_deg`` when the file leaves it out (SESSION_FORMAT.md).
DEFAULT_FINAL_POSTURE_DEG = np.array([90.0, 179.0, 146.0, 169.0])


@dataclass(frozen=True)
class OptimizeSettings:
    """Everything ``[optimize]`` sets; ``None`` where the file says ``"auto"``."""

    method: SolverMethod = SolverMethod.CERTIFIED
    objective: Objective = Objective.SPEED
    grid_step_deg: float = 0.5
    stages: int = 9
    takeoff_duration_s: float | None = None
    initial_velocity_mps: tuple[float, float] | None = None
    initial_posture_rad: NDArray[np.float64] | None = None
    final_posture_rad: NDArray[np.float64] = None  # type: ignore[assignment]  # set by default below
    friction_coefficient: float = 0.0
    angular_momentum: MomentumModel = MomentumModel.PAPER
    stage_box: StageBox = StageBox.ENVELOPE
    force_fit: ForceFitMethod = ForceFitMethod.ALONG_PATH
    #: ``force_fit = "athlete"``: where the pooled fit is, as ``session.toml`` names it
    #: (a ``pooled_fit.json``, the athlete's result folder, or ``skijump athlete``'s --out).
    pooled_fit: str | None = None
    force_domain: ForceDomain = ForceDomain.FILMED
    gravity_mps2: float = 9.8
    air_density_kgpm3: float = 1.225
    inertia: InertiaSource = InertiaSource.REGRESSION
    inertia_kgm2: NDArray[np.float64] | None = None  # (6,) I2..I7 when inertia is explicit
    model: TakeoffModel = TakeoffModel.PAPER
    consistent: bool = True  # False: the consistent model is skipped (faster batches)

    def __post_init__(self) -> None:
        if self.final_posture_rad is None:
            object.__setattr__(self, "final_posture_rad", np.radians(DEFAULT_FINAL_POSTURE_DEG))

    def to_dict(self) -> dict[str, Any]:
        """The resolved settings as TOML-ready values (degrees, strings), for results."""

        def posture(p: NDArray[np.float64] | None) -> Any:
            if p is None:
                return "auto"
            return {k: float(v) for k, v in zip(POSTURE_KEYS, np.degrees(p), strict=True)}

        return {
            "method": self.method.value,
            "objective": self.objective.value,
            "grid_step_deg": self.grid_step_deg,
            "stages": self.stages,
            "takeoff_duration_s": "auto" if self.takeoff_duration_s is None
            else self.takeoff_duration_s,
            "initial_velocity_mps": "auto" if self.initial_velocity_mps is None
            else list(self.initial_velocity_mps),
            "initial_posture_deg": posture(self.initial_posture_rad),
            "final_posture_deg": posture(self.final_posture_rad),
            "friction_coefficient": self.friction_coefficient,
            "angular_momentum": self.angular_momentum.value,
            "stage_box": self.stage_box.value,
            "force_fit": self.force_fit.value,
            **({} if self.pooled_fit is None else {"pooled_fit": self.pooled_fit}),
            "force_domain": self.force_domain.value,
            "gravity_mps2": self.gravity_mps2,
            "air_density_kgpm3": self.air_density_kgpm3,
            "inertia": self.inertia.value if self.inertia_kgm2 is None
            else {k: float(v) for k, v in zip(INERTIA_KEYS, self.inertia_kgm2, strict=True)},
            "model": self.model.value,
            "consistent": self.consistent,
        }


#: The input uncertainties' names, the keys of ``[uncertainty.spread]`` (docs/uncertainty.md).
UNCERTAINTY_SOURCES: tuple[str, ...] = (
    "digitising_px", "calibration_scale", "sync_s", "segments_rel", "frontal_area_rel",
    "lift_drag_rel", "force_fit_bootstrap", "air_density_rel", "calibration_px",
    "takeoff_timing_s")

#: ``[uncertainty] draws`` when the file leaves it out (bench/uncertainty_bench.py).
DEFAULT_UNCERTAINTY_DRAWS = 8
#: How many of the draws ``[uncertainty] consistent_draws`` solves through the consistent
#: model by default (at most 2 ``draws``, the design's A and B rows): the most that the
#: bench's 10 s added to a run leaves room for beside the staged draws; on the sample its
#: verdict still flips between seeds (docs/uncertainty.md, "Each model").
DEFAULT_CONSISTENT_DRAWS = 16
#: The most base draws ``[uncertainty] draws`` allows (each costs ``sources + 2`` solves).
MAX_UNCERTAINTY_DRAWS = 4096


@dataclass(frozen=True)
class UncertaintySettings:
    """``[uncertainty]``: the Monte Carlo over the input uncertainties (docs/uncertainty.md).

    Attributes
    ----------
    draws
        Base sample size N of the Saltelli design (a power of two); the run evaluates
        N (sources + 2) draws. 0 turns the uncertainty off.
    seed
        Seed of the draws (the same seed, the same intervals).
    spread
        Spreads set in ``[uncertainty.spread]``, by source name; the other sources take
        their documented defaults.
    consistent_draws
        How many of the draws (at most 2 ``draws``: the design's A and B rows) are solved
        through the consistent model too, for its own intervals, each warm-started from
        the nominal consistent optimum; by default :data:`DEFAULT_CONSISTENT_DRAWS` (at
        most 2 ``draws``); 0: none (docs/uncertainty.md, "Each model").
    """

    draws: int = field(default_factory=lambda: DEFAULT_UNCERTAINTY_DRAWS)
    seed: int = 0
    spread: tuple[tuple[str, float], ...] = ()
    consistent_draws: int = field(default_factory=lambda: min(DEFAULT_CONSISTENT_DRAWS,
                                                              2 * DEFAULT_UNCERTAINTY_DRAWS))

    def spread_dict(self) -> dict[str, float]:
        """The spreads set in the file, by source."""
        return dict(self.spread)

    def to_dict(self) -> dict[str, Any]:
        """The settings as TOML-ready values, for results."""
        return {"draws": self.draws, "seed": self.seed, "spread": self.spread_dict(),
                "consistent_draws": self.consistent_draws}


def check_stage_count(aero: Aerodynamics, settings: OptimizeSettings, *,
                      file: str | Path) -> None:
    """A K list must have one value per stage."""
    if aero.lift_drag_ratio is not None and len(aero.lift_drag_ratio) != settings.stages:
        raise ConfigError(
            f"expected {settings.stages} values (optimize.stages), found "
            f"{len(aero.lift_drag_ratio)}",
            file=file, location="aerodynamics.lift_drag_ratio",
        )
