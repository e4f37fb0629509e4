"""A strict TOML table reader, and ``session.toml``'s and ``problem.toml``'s shared sections.

The sections ``[athlete]``, ``[hill]``, ``[aerodynamics]``, ``[optimize]`` and
``[uncertainty]`` mean the same in both files (shared/spec/SESSION_FORMAT.md), so they are
parsed here, once, into the records of :mod:`skijump.core.settings`. :class:`TableReader`
checks each key's type, sign and range, supplies documented defaults, and refuses unknown
keys (a misspelt key must not be silently ignored). Every error is a
:class:`~skijump.errors.ConfigError` naming the file and the dotted key.

Degrees appear only in the files; the records hold radians.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from enum import StrEnum
from pathlib import Path
from typing import Any, Literal, TypeVar, overload

import numpy as np
from numpy.typing import NDArray

from skijump.core import settings as core_settings
from skijump.core.body import POSTURE_KEYS
from skijump.core.settings import (
    FRONTAL_AREA_KEYS,
    INERTIA_KEYS,
    MAX_UNCERTAINTY_DRAWS,
    UNCERTAINTY_SOURCES,
    Aerodynamics,
    Athlete,
    ForceDomain,
    ForceFitMethod,
    Hill,
    InertiaSource,
    MomentumModel,
    Objective,
    OptimizeSettings,
    Sex,
    SolverMethod,
    StageBox,
    TakeoffModel,
    UncertaintySettings,
)
from skijump.errors import ConfigError

__all__ = ["MISSING", "TableReader", "parse_athlete", "parse_hill", "parse_aerodynamics",
           "parse_optimize", "parse_uncertainty"]


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


#: Marks a required key (no default).
MISSING: Any = _Missing()

E = TypeVar("E", bound=StrEnum)


def _type_name(value: object) -> str:
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"number {value!r}"
    if isinstance(value, str):
        return f"string {value!r}"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return type(value).__name__


class TableReader:
    """Read one TOML table strictly: typed getters, then :meth:`finish` refuses leftovers.

    Parameters
    ----------
    table
        The parsed table (a dict from :mod:`tomllib`).
    file
        The file it came from, for messages.
    prefix
        The dotted path of this table in the file (``"optimize"``), for messages.
    """

    def __init__(self, table: Mapping[str, Any], *, file: str | Path, prefix: str = "") -> None:
        if not isinstance(table, Mapping):
            raise ConfigError(f"expected a table, found {_type_name(table)}", file=file,
                              location=prefix or None)
        self._table = dict(table)
        self._seen: set[str] = set()
        self.file = str(file)
        self.prefix = prefix

    def key(self, name: str) -> str:
        """The dotted path of ``name`` in the file."""
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, message: str) -> ConfigError:
        """A :class:`ConfigError` for key ``name`` of this table."""
        return ConfigError(message, file=self.file, location=self.key(name))

    def has(self, name: str) -> bool:
        return name in self._table

    def raw(self, name: str, default: Any = MISSING) -> Any:
        """The value as parsed, or ``default``; a required key that is absent is an error."""
        self._seen.add(name)
        if name in self._table:
            return self._table[name]
        if default is MISSING:
            raise self.error(name, "required key is missing")
        return default

    def number(
        self,
        name: str,
        default: Any = MISSING,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        positive: bool = False,
    ) -> float:
        """A finite number (int or float, not bool), optionally > 0 or within bounds."""
        value = self.raw(name, default)
        return self.check_number(name, value, minimum=minimum, maximum=maximum, positive=positive)

    def check_number(
        self, name: str, value: Any, *, minimum: float | None = None,
        maximum: float | None = None, positive: bool = False,
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(name, f"expected a number, found {_type_name(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise self.error(name, f"expected a finite number, found {value!r}")
        if positive and value <= 0:
            raise self.error(name, f"expected a number > 0, found {value:g}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"expected a number >= {minimum:g}, found {value:g}")
        if maximum is not None and value > maximum:
            raise self.error(name, f"expected a number <= {maximum:g}, found {value:g}")
        return value

    def integer(self, name: str, default: Any = MISSING, *, minimum: int | None = None,
                maximum: int | None = None) -> int:
        """An integer (not bool), optionally within ``[minimum, maximum]``."""
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer, found {_type_name(value)}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"expected an integer >= {minimum}, found {value}")
        if maximum is not None and value > maximum:
            raise self.error(name, f"expected an integer <= {maximum}, found {value}")
        return int(value)

    def string(self, name: str, default: Any = MISSING) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, found {_type_name(value)}")
        return value

    def boolean(self, name: str, default: Any = MISSING) -> bool:
        """``true`` or ``false``."""
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.error(name, f"expected true or false, found {_type_name(value)}")
        return value

    def choice(self, name: str, enum: type[E], default: Any = MISSING) -> E:
        """One of an enum's values, given as its string."""
        value = self.raw(name, default)
        if isinstance(value, enum):
            return value
        allowed = ", ".join(repr(m.value) for m in enum)
        if not isinstance(value, str) or value not in {m.value for m in enum}:
            raise self.error(name, f"expected one of {allowed}, found {_type_name(value)}")
        return enum(value)

    def numbers(self, name: str, default: Any = MISSING, *, length: int | None = None,
                positive: bool = False, minimum: float | None = None,
                maximum: float | None = None) -> tuple[float, ...]:
        """A list of numbers, optionally of a fixed length and within bounds."""
        value = self.raw(name, default)
        if not isinstance(value, list):
            raise self.error(name, f"expected a list of numbers, found {_type_name(value)}")
        if length is not None and len(value) != length:
            raise self.error(name, f"expected a list of {length} numbers, found {len(value)}")
        if not value:
            raise self.error(name, "expected a non-empty list of numbers, found an empty list")
        return tuple(
            self.check_number(f"{name}[{i}]", v, positive=positive, minimum=minimum,
                              maximum=maximum)
            for i, v in enumerate(value)
        )

    @overload
    def table(self, name: str, *, required: Literal[True] = True) -> TableReader: ...

    @overload
    def table(self, name: str, *, required: bool) -> TableReader | None: ...

    def table(self, name: str, *, required: bool = True) -> TableReader | None:
        """A sub-table as its own reader (``None`` when optional and absent)."""
        value = self.raw(name, MISSING if required else None)
        if value is None:
            return None
        if not isinstance(value, Mapping):
            raise self.error(name, f"expected a table, found {_type_name(value)}")
        return TableReader(value, file=self.file, prefix=self.key(name))

    def keyed_numbers(self, name: str, keys: Iterable[str], *, positive: bool = False,
                      minimum: float | None = None, maximum: float | None = None,
                      default: Any = MISSING) -> NDArray[np.float64] | Any:
        """An inline table with exactly ``keys``, each a number, as an array in ``keys`` order."""
        if not self.has(name) and default is not MISSING:
            self.raw(name, default)
            return default
        sub = self.table(name)
        assert sub is not None  # required=True never returns None
        values = np.array([sub.number(k, positive=positive, minimum=minimum, maximum=maximum)
                           for k in keys])
        sub.finish()
        return values

    def finish(self) -> None:
        """Refuse any key that no getter asked for."""
        unknown = sorted(set(self._table) - self._seen)
        if unknown:
            raise self.error(unknown[0], f"unknown key (expected one of: "
                                         f"{', '.join(sorted(self._seen)) or 'none'})")


def parse_uncertainty(reader: TableReader | None) -> UncertaintySettings:
    """``[uncertainty]``: ``draws`` (:data:`skijump.core.settings.DEFAULT_UNCERTAINTY_DRAWS`,
    read when called), ``seed``, ``spread``, ``consistent_draws``
    (:data:`skijump.core.settings.DEFAULT_CONSISTENT_DRAWS` or 2 ``draws``, the fewer)."""
    if reader is None:
        return UncertaintySettings()
    draws = reader.integer("draws", core_settings.DEFAULT_UNCERTAINTY_DRAWS, minimum=0,
                           maximum=MAX_UNCERTAINTY_DRAWS)
    if draws & (draws - 1):
        raise reader.error("draws", f"expected 0 or a power of two (Sobol' sequence), "
                                    f"found {draws}")
    seed = reader.integer("seed", 0, minimum=0, maximum=2**63 - 1)
    consistent_draws = reader.integer(
        "consistent_draws", min(core_settings.DEFAULT_CONSISTENT_DRAWS, 2 * draws), minimum=0,
        maximum=2 * MAX_UNCERTAINTY_DRAWS)
    if consistent_draws > 2 * draws:
        raise reader.error("consistent_draws", f"expected at most 2 draws = {2 * draws} (the "
                                               f"design's plain draws), found {consistent_draws}")
    spread: list[tuple[str, float]] = []
    table = reader.table("spread", required=False)
    if table is not None:
        for name in UNCERTAINTY_SOURCES:  # each asked for, so that finish names them all
            value = table.raw(name, None)
            if value is not None:
                spread.append((name, table.check_number(name, value, minimum=0.0,
                                                        maximum=1.0e3)))
        table.finish()
    reader.finish()
    return UncertaintySettings(draws=draws, seed=seed, spread=tuple(spread),
                               consistent_draws=consistent_draws)


#: Finite ranges of the numeric settings (docs/session-format.md, "Ranges"): wide enough
#: for any real jump, narrow enough that a typo cannot overflow a computation or ask
#: for an absurd allocation. Speeds: the fastest in-runs are about 28 m/s (100 km/h).
MAX_SPEED_MPS = 60.0
#: The grid solver's step: 1e-6 degrees asked for 455 PiB of grid.
MIN_GRID_STEP_DEG = 0.05
MAX_STAGES = 50
#: A jumper's whole frontal area is under 1 m^2; one segment's, well under 2.
MAX_FRONTAL_AREA_M2 = 2.0
#: Lift/drag ratios of ski jumpers in flight are below 2 (Müller 1996); 10 is generous.
MAX_LIFT_DRAG_RATIO = 10.0
#: Moment of inertia of any body segment about its centre of mass [kg m^2]; the trunk's
#: is about 1.
MAX_INERTIA_KGM2 = 100.0



def parse_athlete(reader: TableReader) -> Athlete:
    """``[athlete]``: stature and masses in SI, sex selecting the regression table."""
    athlete = Athlete(
        name=reader.string("name", ""),
        stature_m=reader.number("stature_m", minimum=0.5, maximum=2.5),
        body_mass_kg=reader.number("body_mass_kg", minimum=20.0, maximum=200.0),
        ski_mass_kg=reader.number("ski_mass_kg", minimum=0.0, maximum=50.0),
        sex=reader.choice("sex", Sex, Sex.MALE),
        id=reader.string("id", ""),
    )
    reader.finish()
    return athlete


def parse_hill(reader: TableReader | None) -> Hill:
    """``[hill]``: the table's inclination below horizontal, in degrees in the file."""
    if reader is None:
        return Hill()
    hill = Hill(
        name=reader.string("name", ""),
        table_inclination_rad=math.radians(
            reader.number("table_inclination_deg", 0.0, minimum=-30.0, maximum=45.0)
        ),
    )
    reader.finish()
    return hill


def parse_aerodynamics(reader: TableReader, *, allow_table: bool = True) -> Aerodynamics:
    """``[aerodynamics]``: S2..S5 in m², K per stage or a wind-tunnel table file."""
    areas = reader.keyed_numbers("frontal_area_m2", FRONTAL_AREA_KEYS, minimum=0.0,
                                 maximum=MAX_FRONTAL_AREA_M2)
    has_list, has_table = reader.has("lift_drag_ratio"), reader.has("lift_drag_table")
    if has_list and has_table:
        raise reader.error("lift_drag_table", "give either lift_drag_ratio or "
                                              "lift_drag_table, not both")
    if has_table and not allow_table:
        raise reader.error("lift_drag_table", "not allowed here: expected lift_drag_ratio, "
                                              "a list with one K per stage")
    if not (has_list or has_table):
        raise reader.error("lift_drag_ratio", "required key is missing (a list with one K "
                                              "per stage" + (", or lift_drag_table" if
                                                             allow_table else "") + ")")
    aero = Aerodynamics(
        frontal_area_m2=areas,
        lift_drag_ratio=reader.numbers("lift_drag_ratio", minimum=0.0,
                                       maximum=MAX_LIFT_DRAG_RATIO) if has_list else None,
        lift_drag_table=reader.string("lift_drag_table") if has_table else None,
    )
    reader.finish()
    return aero


def _auto(reader: TableReader, name: str, resolved: bool) -> bool:
    """True when the key is absent or ``"auto"`` (allowed only where ``resolved`` is False)."""
    value = reader.raw(name, "auto")
    if value == "auto":
        if resolved:
            raise reader.error(name, "expected an explicit value here, found 'auto' "
                                     "(or the key is missing)")
        return True
    return False


def _posture(reader: TableReader, name: str) -> NDArray[np.float64]:
    deg = reader.keyed_numbers(name, POSTURE_KEYS, minimum=0.0, maximum=360.0)
    return np.radians(deg)


def parse_optimize(reader: TableReader | None, *, resolved: bool = False,
                   file: str | Path = "") -> OptimizeSettings:
    """``[optimize]``: every key optional with the documented default.

    Parameters
    ----------
    reader
        The ``[optimize]`` table, or ``None`` when the file has none.
    resolved
        True for ``problem.toml``: no ``"auto"`` and explicit inertias required.
    file
        The file, for messages when the table itself is absent.
    """
    if reader is None:
        if resolved:
            raise ConfigError("required table is missing", file=file, location="optimize")
        return OptimizeSettings()
    duration = None if _auto(reader, "takeoff_duration_s", resolved) else \
        reader.number("takeoff_duration_s", positive=True, maximum=2.0)
    velocity = None if _auto(reader, "initial_velocity_mps", resolved) else \
        reader.numbers("initial_velocity_mps", length=2, minimum=-MAX_SPEED_MPS,
                       maximum=MAX_SPEED_MPS)
    initial = None if _auto(reader, "initial_posture_deg", resolved) else \
        _posture(reader, "initial_posture_deg")
    final = _posture(reader, "final_posture_deg") if reader.has("final_posture_deg") else None

    inertia_value = reader.raw("inertia", InertiaSource.REGRESSION.value)
    inertia_kgm2 = None
    if isinstance(inertia_value, Mapping):
        inertia, inertia_kgm2 = InertiaSource.EXPLICIT, reader.keyed_numbers(
            "inertia", INERTIA_KEYS, positive=True, maximum=MAX_INERTIA_KGM2)
    else:
        inertia = reader.choice("inertia", InertiaSource, InertiaSource.REGRESSION)
        if inertia is InertiaSource.EXPLICIT:
            raise reader.error("inertia", "expected a table {shank = ..., thigh = ..., "
                                          "trunk = ..., head = ..., upper_arm = ..., "
                                          "forearm = ...} in kg*m^2 for explicit inertias")
        if resolved:
            raise reader.error("inertia", f"expected explicit inertias "
                                          f"{{{', '.join(INERTIA_KEYS)}}} in kg*m^2, "
                                          f"found {inertia.value!r}")
    if resolved:  # problem.toml: F is given, so nothing is fitted and nothing was filmed
        for key in ("force_fit", "force_domain", "pooled_fit"):
            if reader.has(key):
                raise reader.error(key, "has no meaning in a problem.toml (F is the [force] "
                                        "coefficients given, and there is no film); remove it")
    force_fit = reader.choice("force_fit", ForceFitMethod, ForceFitMethod.ALONG_PATH)
    pooled_fit = reader.string("pooled_fit") if reader.has("pooled_fit") else None
    if force_fit is ForceFitMethod.ATHLETE and pooled_fit is None:
        raise reader.error("force_fit", '"athlete" needs optimize.pooled_fit: the '
                                        "pooled_fit.json that 'skijump athlete' wrote, or its "
                                        "--out folder")
    if pooled_fit is not None and force_fit is not ForceFitMethod.ATHLETE:
        raise reader.error("pooled_fit", f'is read only with force_fit = "athlete", found '
                                         f'force_fit = "{force_fit.value}"; remove it')
    if pooled_fit is not None and (not pooled_fit.strip() or "\x00" in pooled_fit):
        raise reader.error("pooled_fit", "expected a file or folder name, found an empty "
                                         "string or a NUL character")
    method = reader.choice("method", SolverMethod, SolverMethod.CERTIFIED)
    objective = reader.choice("objective", Objective, Objective.SPEED)
    if objective is Objective.DISTANCE:
        if resolved:
            raise reader.error("objective", '"distance" needs a session with a hill profile; '
                                            'a problem.toml has no hill (use "speed")')
        if method is not SolverMethod.GRID:
            raise reader.error("objective", '"distance" is searched on the grid: set '
                                            'method = "grid" (the certified proof bounds '
                                            'the speed only)')
    settings = OptimizeSettings(
        method=method,
        objective=objective,
        grid_step_deg=reader.number("grid_step_deg", 0.5, minimum=MIN_GRID_STEP_DEG,
                                    maximum=10.0),
        stages=reader.integer("stages", 9, minimum=1, maximum=MAX_STAGES),
        takeoff_duration_s=duration,
        initial_velocity_mps=None if velocity is None else (velocity[0], velocity[1]),
        initial_posture_rad=initial,
        final_posture_rad=final,  # type: ignore[arg-type]  # None → default
        friction_coefficient=reader.number("friction_coefficient", 0.0, minimum=0.0,
                                           maximum=1.0),
        angular_momentum=reader.choice("angular_momentum", MomentumModel, MomentumModel.PAPER),
        stage_box=reader.choice("stage_box", StageBox, StageBox.ENVELOPE),
        force_fit=force_fit,
        pooled_fit=pooled_fit,
        force_domain=reader.choice("force_domain", ForceDomain, ForceDomain.FILMED),
        gravity_mps2=reader.number("gravity_mps2", 9.8, positive=True, maximum=20.0),
        air_density_kgpm3=reader.number("air_density_kgpm3", 1.225, positive=True,
                                        maximum=3.0),
        inertia=inertia,
        inertia_kgm2=inertia_kgm2,
        model=reader.choice("model", TakeoffModel, TakeoffModel.PAPER),
        consistent=reader.boolean("consistent", True),
    )
    if resolved and settings.model is TakeoffModel.CONSISTENT:
        raise reader.error("model", "expected 'paper' in a problem.toml: the consistent model "
                                    "needs a session's film and force plate")
    if settings.model is TakeoffModel.CONSISTENT and not settings.consistent:
        raise reader.error("consistent", "expected true with model = 'consistent' (the leading "
                                         "model cannot be skipped)")
    reader.finish()
    return settings
