"""Segment masses, lengths, centres of mass and inertias from stature, mass and sex.

The model's bodies B2..B7 (both sides together) are built from the published
tables' segments laid end to end along each body's axis, combined by the
parallel-axis theorem:

===========  ==========================================  ====================
body         table segments (from the proximal joint)    model length
===========  ==========================================  ====================
B1 skis      skis (session) + 2 feet                     ski, from the film
B2 shank     2 shanks                                    ankle → knee
B3 thigh     2 thighs                                    knee → hip
B4 trunk     lower, middle, upper trunk                  hip → shoulder
B5 head      head + neck, above cervicale                shoulder → vertex
B6 upper arm 2 upper arms                                shoulder → elbow
B7 forearm   2 forearms, then 2 hands                    elbow → wrist
===========  ==========================================  ====================

Masses and inertias come from the selected table (``optimize.inertia``):
Zatsiorsky–Seluyanov's multiple regression on body mass and stature (the
default "regression"), or de Leva's (1996) proportions. Positions along each
body use de Leva's joint-centre lengths and centres of mass, scaled by
stature (Zatsiorsky's own centre-of-mass rows use bony landmarks that a film
of joint centres does not show). Body-part masses are scaled to add up to
the body mass exactly; inertias are the table's. The tables are the
package's data files, each citing its source (``skijump/data/*.csv``).
"""

from __future__ import annotations

import csv
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skijump.core.body import SegmentParameters
from skijump.core.settings import Athlete, InertiaSource, Sex

__all__ = [
    "TableSegments",
    "combine_parts",
    "table_segments",
    "segment_parameters",
    "zatsiorsky_regression",
    "DELEVA_MEAN_STATURE_M",
]

logger = logging.getLogger(__name__)

#: de Leva's (1996) mean statures, which scale his mean segment lengths [m].
DELEVA_MEAN_STATURE_M: Mapping[Sex, float] = {Sex.MALE: 1.741, Sex.FEMALE: 1.735}

#: Table segments present on both sides of the body (counted twice).
_BILATERAL = frozenset({"foot", "shank", "thigh", "upper_arm", "forearm", "hand"})

#: Table rows of de Leva's Table 4 by (segment, origin, other).
_DELEVA_ROWS = {
    "head": ("head", "VERT", "CERV"),
    "trunk_cerv": ("trunk", "CERV", "MIDH"),
    "trunk": ("trunk", "MIDS", "MIDH"),
    "upper_trunk": ("upper_trunk", "CERV", "XYPH"),
    "middle_trunk": ("middle_trunk", "XYPH", "OMPH"),
    "lower_trunk": ("lower_trunk", "OMPH", "MIDH"),
    "upper_arm": ("upper_arm", "SJC", "EJC"),
    "forearm": ("forearm", "EJC", "WJC"),
    "hand": ("hand", "WJC", "MET3"),
    "thigh": ("thigh", "HJC", "KJC"),
    "shank": ("shank", "KJC", "AJC"),
    "foot": ("foot", "HEEL", "TTIP"),
}


def _read_csv(name: str) -> list[dict[str, str]]:
    text = resources.files("skijump.data").joinpath(name).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    return list(csv.DictReader(lines))


@cache
def _zatsiorsky_rows() -> dict[tuple[str, str], tuple[float, float, float]]:
    return {(r["quantity"], r["segment"]): (float(r["b0"]), float(r["b1"]), float(r["b2"]))
            for r in _read_csv("zatsiorsky_seluyanov_regression_male.csv")}


@cache
def _deleva_rows() -> dict[tuple[str, str, str, str], dict[str, float]]:
    return {(r["segment"], r["origin"], r["other"], r["sex"]):
            {k: float(r[k]) for k in ("length_mm", "mass_pct", "com_pct", "r_trans_pct")}
            for r in _read_csv("deleva_1996.csv")}


def _deleva(key: str, sex: Sex) -> dict[str, float]:
    return _deleva_rows()[(*_DELEVA_ROWS[key], sex.value)]


def zatsiorsky_regression(segment: str, *, body_mass_kg: float,
                          stature_m: float) -> tuple[float, float]:
    """Zatsiorsky–Seluyanov regression for one segment of one side (men).

    Y = b0 + b1·mass + b2·stature, with mass in kg and stature in cm
    (Zatsiorsky 2002, Table A2.6).

    Parameters
    ----------
    segment
        A table segment: foot, shank, thigh, hand, forearm, upper_arm, head,
        upper_trunk, middle_trunk, lower_trunk.
    body_mass_kg
        Body mass [kg].
    stature_m
        Stature [m].

    Returns
    -------
    mass_kg, inertia_kgm2
        Segment mass [kg] and moment of inertia about its centre of mass and
        the mediolateral axis [kg·m²].
    """
    rows = _zatsiorsky_rows()

    def evaluate(quantity: str) -> float:
        b0, b1, b2 = rows[(quantity, segment)]
        return b0 + b1 * body_mass_kg + b2 * stature_m * 100.0

    return evaluate("mass_kg"), evaluate("inertia_ml_kgcm2") * 1e-4


def combine_parts(mass_kg: ArrayLike, com_m: ArrayLike,
                  inertia_kgm2: ArrayLike) -> tuple[float, float, float]:
    """Combine collinear rigid parts into one body (parallel-axis theorem).

    Parameters
    ----------
    mass_kg
        Part masses [kg], shape ``(k,)``.
    com_m
        Part centres of mass along the body's axis [m], shape ``(k,)``.
    inertia_kgm2
        Part inertias about their own centres of mass [kg·m²], shape ``(k,)``.

    Returns
    -------
    mass_kg, com_m, inertia_kgm2
        Total mass [kg], its centre of mass on the axis [m], and the inertia
        about it, I = Σ (Iᵢ + mᵢ dᵢ²) [kg·m²].
    """
    m = np.asarray(mass_kg, dtype=np.float64)
    x = np.asarray(com_m, dtype=np.float64)
    inertia = np.asarray(inertia_kgm2, dtype=np.float64)
    total = float(m.sum())
    com = float((m * x).sum() / total)
    return total, com, float((inertia + m * (x - com) ** 2).sum())


@dataclass(frozen=True)
class TableSegments:
    """B1..B7 from a table alone (no film, no skis), in the order of SEGMENTS.

    ``mass_kg[0]`` is the feet (B1 without skis); ``length_m``, ``com_fraction``
    and ``inertia_kgm2`` of B1 are 0. ``name`` says which table.
    """

    name: str
    mass_kg: NDArray[np.float64]
    length_m: NDArray[np.float64]
    com_fraction: NDArray[np.float64]
    inertia_kgm2: NDArray[np.float64]


_PartTable = Callable[[str, Athlete, float], tuple[float, float]]


def _zatsiorsky_part(segment: str, athlete: Athlete, length_m: float) -> tuple[float, float]:
    return zatsiorsky_regression(segment, body_mass_kg=athlete.body_mass_kg,
                                 stature_m=athlete.stature_m)


def _deleva_part(segment: str, athlete: Athlete, length_m: float) -> tuple[float, float]:
    row = _deleva(segment, athlete.sex)
    mass = row["mass_pct"] / 100.0 * athlete.body_mass_kg
    return mass, mass * (row["r_trans_pct"] / 100.0 * length_m) ** 2


_PART_TABLES: Mapping[InertiaSource, tuple[str, _PartTable]] = {
    InertiaSource.REGRESSION: ("Zatsiorsky-Seluyanov regression (Zatsiorsky 2002)",
                               _zatsiorsky_part),
    InertiaSource.DE_LEVA: ("de Leva (1996)", _deleva_part),
}


def _layout(athlete: Athlete) -> tuple[dict[str, float], dict[int, list[tuple[str, float]]],
                                       NDArray[np.float64]]:
    """Part lengths, part positions and body lengths from de Leva's geometry, scaled by stature.

    Returns each table segment's length [m]; for each body index 0..6 the
    table segments it holds with their centre of mass from the body's
    proximal joint [m]; and the lengths of B1..B7 [m] (B1: 0).
    """
    scale = athlete.stature_m / DELEVA_MEAN_STATURE_M[athlete.sex]
    length = {k: _deleva(k, athlete.sex)["length_mm"] * 1e-3 * scale for k in _DELEVA_ROWS}
    com = {k: _deleva(k, athlete.sex)["com_pct"] / 100.0 for k in _DELEVA_ROWS}

    def from_distal_origin(key: str, start: float = 0.0) -> float:
        # The table measures from the end nearer the model's distal joint.
        return start + length[key] * (1.0 - com[key])

    lower, middle = length["lower_trunk"], length["middle_trunk"]
    neck = length["trunk_cerv"] - length["trunk"]  # shoulder joints to cervicale
    parts = {
        0: [("foot", 0.0)],
        1: [("shank", from_distal_origin("shank"))],
        2: [("thigh", from_distal_origin("thigh"))],
        3: [("lower_trunk", from_distal_origin("lower_trunk")),
            ("middle_trunk", from_distal_origin("middle_trunk", lower)),
            ("upper_trunk", from_distal_origin("upper_trunk", lower + middle))],
        4: [("head", from_distal_origin("head", neck))],
        5: [("upper_arm", com["upper_arm"] * length["upper_arm"])],
        6: [("forearm", com["forearm"] * length["forearm"]),
            ("hand", length["forearm"] + com["hand"] * length["hand"])],
    }
    body_length = np.array([0.0, length["shank"], length["thigh"], length["trunk"],
                            neck + length["head"], length["upper_arm"], length["forearm"]])
    return length, parts, body_length


def table_segments(athlete: Athlete, *, source: InertiaSource = InertiaSource.REGRESSION
                   ) -> TableSegments:
    """B1..B7 of a mean-proportioned athlete of this stature, mass and sex.

    Parameters
    ----------
    athlete
        Stature [m], body mass [kg] and sex.
    source
        ``REGRESSION`` (Zatsiorsky–Seluyanov) or ``DE_LEVA``. The
        Zatsiorsky–Seluyanov regression is used for men only: the published
        female equations, as transcribed, give a negative foot mass at their
        own sample mean, so women get de Leva's proportions (logged).

    Returns
    -------
    TableSegments
        Masses scaled so that B1's feet plus B2..B7 equal the body mass.
    """
    if source is InertiaSource.REGRESSION and athlete.sex is Sex.FEMALE:
        logger.warning("Zatsiorsky-Seluyanov regression is for men here; using de Leva (1996) "
                       "female proportions")
        source = InertiaSource.DE_LEVA
    name, part_table = _PART_TABLES[source]
    length, parts, model_length = _layout(athlete)
    mass, com, inertia = np.zeros(7), np.zeros(7), np.zeros(7)
    for body, members in parts.items():
        values = []
        for segment, position in members:
            m, i = part_table(segment, athlete, length[segment])
            sides = 2.0 if segment in _BILATERAL else 1.0
            values.append((sides * m, position, sides * i))
        mass[body], com[body], inertia[body] = combine_parts(*zip(*values, strict=True))
    # Parts are rigidly combined first, so scaling masses to the body mass
    # keeps every centre of mass; the inertias stay the table's.
    mass *= athlete.body_mass_kg / mass.sum()
    fraction = np.divide(com, model_length, out=np.zeros(7), where=model_length > 0)
    inertia[0] = 0.0
    return TableSegments(f"{name}, {athlete.sex.value}", mass, model_length, fraction, inertia)


def segment_parameters(
    athlete: Athlete,
    table: TableSegments,
    *,
    film_length_m: ArrayLike | None = None,
    inertia_kgm2: ArrayLike | None = None,
    arm_offset_rad: ArrayLike = (np.pi, np.pi),
    ski_com_m: ArrayLike = (0.0, 0.0),
) -> SegmentParameters:
    """The :class:`SegmentParameters` of a session's athlete.

    Parameters
    ----------
    athlete
        Body and ski masses.
    table
        The table's bodies, from :func:`table_segments`.
    film_length_m
        Lengths of B1..B7 measured on the film [m], shape ``(7,)``; NaN where
        the film has none (the table's stature proportion is used).
    inertia_kgm2
        Explicit I2..I7 [kg·m²], shape ``(6,)``, overriding the table's.
    arm_offset_rad
        φ6 − φ4 and φ7 − φ4 [rad], shape ``(2,)``.
    ski_com_m
        B1's centre of mass from the ankle, in the ski's frame [m], shape ``(2,)``.

    Returns
    -------
    SegmentParameters
        B1 holds the skis and the feet; the masses add up to body + skis.
    """
    length = np.array(table.length_m)
    if film_length_m is not None:
        film = np.asarray(film_length_m, dtype=np.float64)
        length = np.where(np.isfinite(film), film, length)
    mass = np.array(table.mass_kg)
    mass[0] += athlete.ski_mass_kg
    inertia = np.array(table.inertia_kgm2)
    inertia[0] = athlete.ski_mass_kg * length[0] ** 2 / 12.0  # a thin rod; unused (ω1 = 0)
    if inertia_kgm2 is not None:
        inertia[1:] = np.asarray(inertia_kgm2, dtype=np.float64)
    fraction = np.array(table.com_fraction)
    fraction[0] = 0.5  # unused: B1's centre is ski_com_m
    return SegmentParameters(mass_kg=mass, length_m=length, com_fraction=fraction,
                             inertia_kgm2=inertia,
                             arm_offset_rad=np.asarray(arm_offset_rad, dtype=np.float64),
                             ski_com_m=np.asarray(ski_com_m, dtype=np.float64))
