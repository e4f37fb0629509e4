"""Segment parameters B1..B7 of a simulated athlete, from published tables.

Masses and moments of inertia come from the Zatsiorsky–Seluyanov multiple
regression Y = B0 + B1·mass[kg] + B2·stature[cm] (Zatsiorsky 2002, *Kinetics of
Human Motion*, Tables A2.6/A2.7, as transcribed in
``shared/data/anthropometry/zatsiorsky_seluyanov_regression_{male,female}.csv``).
Joint-centre segment lengths and centre-of-mass positions come from de Leva
(1996, J Biomech 29:1223, Table 4; ``shared/data/anthropometry/deleva_1996_table4.csv``),
because Zatsiorsky's own centroid rows are measured from bony landmarks, not joint
centres. Lengths are scaled by stature / (de Leva's mean stature).

These numbers only make the sample data; the package's fit stage implements its
own regression. The tables below are copies of the rows used, with the CSV as the
source of truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skijump.core.body import SegmentParameters

#: Zatsiorsky–Seluyanov regression (B0, B1 per kg, B2 per cm): segment mass [kg]
#: and moment of inertia about the mediolateral ("frontal") axis [kg·cm²], one side.
ZS_MASS_KG: dict[str, dict[str, tuple[float, float, float]]] = {
    "male": {
        "foot": (-0.829, 0.0077, 0.0073),
        "shank": (-1.592, 0.0362, 0.0121),
        "thigh": (-2.649, 0.1463, 0.0137),
        "hand": (-0.1165, 0.0036, 0.00175),
        "forearm": (0.3185, 0.01445, -0.00114),
        "arm": (0.250, 0.03012, -0.0027),
        "head": (1.296, 0.0171, 0.0143),
        "thorax": (8.2144, 0.1862, -0.0584),
        "abdo": (7.181, 0.2234, -0.0663),
        "pelvis": (-7.498, 0.0976, 0.04896),
    },
    "female": {
        "foot": (-1.207, -0.0175, 0.0057),
        "shank": (-0.436, -0.011, 0.0238),
        "thigh": (5.185, 0.183, -0.042),
        "hand": (-0.116, 0.0017, 0.002),
        "forearm": (0.295, 0.009, 0.0003),
        "arm": (0.206, 0.0053, 0.0066),
        "head": (2.388, -0.001, 0.015),
        "thorax": (-16.593, 0.14, 0.0995),
        "abdo": (-2.741, 0.031, 0.056),
        "pelvis": (-4.908, 0.124, 0.0272),
    },
}
ZS_INERTIA_ML_KGCM2: dict[str, dict[str, tuple[float, float, float]]] = {
    "male": {
        "foot": (-97.09, 0.414, 0.614),
        "shank": (-1152.0, 4.594, 6.815),
        "thigh": (-3690.0, 32.02, 19.24),
        "hand": (-13.68, 0.088, 0.092),
        "forearm": (-67.9, 0.855, 0.376),
        "arm": (-232.0, 1.525, 1.343),
        "head": (-112.0, 1.43, 1.73),
        "thorax": (367.0, 18.3, -5.73),
        "abdo": (263.0, 26.7, -8.0),
        "pelvis": (-934.0, 11.8, 3.44),
    },
    "female": {
        "foot": (-61.4, 0.348, 0.406),
        "shank": (-943.3, -2.51, 8.47),
        "thigh": (-2659.4, 50.35, 6.96),
        "hand": (-5.79, 0.087, 0.034),
        "forearm": (-138.5, 0.533, 0.887),
        "arm": (-330.4, -0.461, 2.67),
        "head": (66.4, -0.447, 1.29),
        "thorax": (-2075.0, 15.6, 9.4),
        "abdo": (-546.0, 2.87, 5.1),
        "pelvis": (-633.3, 10.8, 2.26),
    },
}


@dataclass(frozen=True)
class DeLevaRow:
    """One row of de Leva's Table 4: length [mm] and CoM from the ``origin`` end [% length]."""

    length_mm: float
    com_pct_from_origin: float


#: de Leva (1996) Table 4 rows used here, by sex; ``origin`` ends as in the table
#: (shank KJC→AJC, thigh HJC→KJC, trunk MIDS→MIDH, head VERT→CERV, upper arm
#: SJC→EJC, forearm EJC→WJC, hand WJC→MET3, trunk parts SUPR/CERV→XYPH→OMPH→MIDH).
DE_LEVA: dict[str, dict[str, DeLevaRow]] = {
    "male": {
        "shank": DeLevaRow(440.3, 43.95),
        "thigh": DeLevaRow(422.2, 40.95),
        "trunk_mids_midh": DeLevaRow(515.5, 43.10),
        "trunk_cerv_midh": DeLevaRow(603.3, 51.38),
        "head_vert_cerv": DeLevaRow(242.9, 50.02),
        "upper_arm": DeLevaRow(281.7, 57.72),
        "forearm": DeLevaRow(268.9, 45.74),
        "hand": DeLevaRow(86.2, 79.00),
        "upper_trunk_cerv_xyph": DeLevaRow(242.1, 50.66),
        "middle_trunk": DeLevaRow(215.5, 45.02),
        "lower_trunk": DeLevaRow(145.7, 61.15),
    },
    "female": {
        "shank": DeLevaRow(438.6, 43.52),
        "thigh": DeLevaRow(368.5, 36.12),
        "trunk_mids_midh": DeLevaRow(497.9, 37.82),
        "trunk_cerv_midh": DeLevaRow(614.8, 49.64),
        "head_vert_cerv": DeLevaRow(243.7, 48.41),
        "upper_arm": DeLevaRow(275.1, 57.54),
        "forearm": DeLevaRow(264.3, 45.59),
        "hand": DeLevaRow(78.0, 74.74),
        "upper_trunk_cerv_xyph": DeLevaRow(228.0, 50.50),
        "middle_trunk": DeLevaRow(205.3, 45.12),
        "lower_trunk": DeLevaRow(181.5, 49.20),
    },
}
#: de Leva's mean statures [m] (the table's sample), for scaling lengths.
DE_LEVA_STATURE_M: dict[str, float] = {"male": 1.741, "female": 1.735}


@dataclass(frozen=True)
class SkiGeometry:
    """Skis + boots as the sample jumper wears them (B1), in the ski frame from the ankle [m]."""

    length_m: float = 2.45
    tip_ahead_of_ankle_m: float = 1.40
    ankle_height_m: float = 0.11  # table surface (ski sole) to the ankle joint
    top_below_ankle_m: float = 0.08  # where ski_tip / ski_tail are digitised
    ski_com_m: tuple[float, float] = (0.05, -0.095)
    foot_com_m: tuple[float, float] = (0.05, -0.04)


def _regress(coefficients: tuple[float, float, float], mass_kg: float, stature_m: float) -> float:
    b0, b1, b2 = coefficients
    return b0 + b1 * mass_kg + b2 * stature_m * 100.0


def _combine(parts: list[tuple[float, float, float]]) -> tuple[float, float, float]:
    """Mass, centre and inertia about it of collinear parts (mass, position, own inertia)."""
    mass = sum(m for m, _, _ in parts)
    centre = sum(m * z for m, z, _ in parts) / mass
    inertia = sum(i + m * (z - centre) ** 2 for m, z, i in parts)
    return mass, centre, inertia


def segment_parameters(
    *, stature_m: float, body_mass_kg: float, ski_mass_kg: float, sex: str,
    ski: SkiGeometry, arm_offset_deg: tuple[float, float],
) -> SegmentParameters:
    """Both-sides segment parameters of B1..B7 for one athlete.

    Parameters
    ----------
    stature_m, body_mass_kg, ski_mass_kg
        The athlete [m, kg, kg].
    sex
        ``"male"`` or ``"female"``: which regression and de Leva rows.
    ski
        Ski geometry (B1's length and centre of mass).
    arm_offset_deg
        Fixed arm directions relative to the trunk, φ6 − φ4 and φ7 − φ4 [deg].

    Notes
    -----
    The regression masses are rescaled by a common factor so that they sum to the
    body mass (they miss it by about 1 %); inertias are scaled by the same factor.
    The trunk (thorax + abdomen + pelvis) and forearm + hand are combined with the
    parallel-axis theorem, parts placed along the segment by de Leva's lengths.
    The head runs from the shoulder joint centre (MIDS) to the vertex.
    """
    mass = {k: _regress(c, body_mass_kg, stature_m) for k, c in ZS_MASS_KG[sex].items()}
    inertia = {k: _regress(c, body_mass_kg, stature_m) * 1e-4
               for k, c in ZS_INERTIA_ML_KGCM2[sex].items()}
    bilateral = ("foot", "shank", "thigh", "hand", "forearm", "arm")
    total = sum(mass[k] * (2 if k in bilateral else 1) for k in mass)
    factor = body_mass_kg / total
    for k in mass:
        side = 2.0 if k in bilateral else 1.0
        mass[k] *= factor * side
        inertia[k] *= factor * side

    table, scale = DE_LEVA[sex], stature_m / DE_LEVA_STATURE_M[sex]

    def length(row: str) -> float:
        return table[row].length_mm * 1e-3 * scale

    def from_origin(row: str) -> float:
        return table[row].com_pct_from_origin / 100.0

    # Trunk from the hip (MIDH) upwards: lower, middle, upper trunk centres.
    lower = length("lower_trunk")
    middle = length("middle_trunk")
    upper = length("upper_trunk_cerv_xyph")
    trunk_mass, trunk_centre, trunk_inertia = _combine([
        (mass["pelvis"], lower * (1.0 - from_origin("lower_trunk")), inertia["pelvis"]),
        (mass["abdo"], lower + middle * (1.0 - from_origin("middle_trunk")), inertia["abdo"]),
        (mass["thorax"], lower + middle + upper * (1.0 - from_origin("upper_trunk_cerv_xyph")),
         inertia["thorax"]),
    ])
    trunk_length = length("trunk_mids_midh")
    # Head from the shoulder centre (MIDS, below C7 on the trunk line) to the vertex.
    mids_to_cerv = length("trunk_cerv_midh") - trunk_length
    head_vc = length("head_vert_cerv")
    head_length = mids_to_cerv + head_vc
    head_centre = mids_to_cerv + head_vc * (1.0 - from_origin("head_vert_cerv"))
    forearm_length = length("forearm")
    arm_mass, arm_centre, arm_inertia = _combine([
        (mass["forearm"], forearm_length * from_origin("forearm"), inertia["forearm"]),
        (mass["hand"], forearm_length + length("hand") * from_origin("hand"), inertia["hand"]),
    ])
    ski_mass, ski_centre_x, _ = _combine([
        (ski_mass_kg, ski.ski_com_m[0], 0.0), (mass["foot"], ski.foot_com_m[0], 0.0)])
    ski_centre_y = (ski_mass_kg * ski.ski_com_m[1] + mass["foot"] * ski.foot_com_m[1]) / ski_mass
    ski_inertia = ski_mass_kg * ski.length_m**2 / 12.0 + inertia["foot"]

    return SegmentParameters(
        mass_kg=np.array([ski_mass, mass["shank"], mass["thigh"], trunk_mass, mass["head"],
                          mass["arm"], arm_mass]),
        length_m=np.array([ski.length_m, length("shank"), length("thigh"), trunk_length,
                           head_length, length("upper_arm"), forearm_length]),
        com_fraction=np.array([
            0.5,
            1.0 - from_origin("shank"),  # de Leva measures from the knee; B2 starts at the ankle
            1.0 - from_origin("thigh"),  # from the hip; B3 starts at the knee
            trunk_centre / trunk_length,
            head_centre / head_length,
            from_origin("upper_arm"),
            arm_centre / forearm_length,
        ]),
        inertia_kgm2=np.array([ski_inertia, inertia["shank"], inertia["thigh"], trunk_inertia,
                               inertia["head"], inertia["arm"], arm_inertia]),
        arm_offset_rad=np.radians(np.array(arm_offset_deg)),
        ski_com_m=np.array([ski_centre_x, ski_centre_y]),
    )
