"""The plausibility thresholds, as named data with their source (docs/plausibility.md).

Each is a limit beyond which a result is not a ski-jump take-off a coach
should act on; none is a normal range. Where a number is a judgement rather
than a measurement, the docs say so and why.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "JointRange",
    "JOINT_RANGES_DEG",
    "JOINT_RANGE_ROUND_OFF_DEG",
    "TAKEOFF_DURATION_S",
    "SEGMENT_LENGTH_TOLERANCE",
    "MAX_BODY_WEIGHTS",
    "OPTIMUM_FORCE_RATIO",
    "FORCE_RANGE_MARGIN",
    "BOX_GRID_POINTS",
    "TorqueLimit",
    "JOINT_TORQUE_LIMITS",
    "LEGS",
    "TORQUE_LIMIT_FACTOR",
    "COP_TOLERANCE_M",
    "COP_LOADED_SHARE",
]


@dataclass(frozen=True)
class JointRange:
    """The interior joint angle a human joint can take, as the model defines it [deg]."""

    low_deg: float
    high_deg: float
    source: str


#: Per joint (``POSTURE_KEYS``), the interior angle of docs/model.md ("Bodies and angles").
#: Normal active ranges of motion (AAOS: Greene & Heckman 1994, The Clinical Measurement
#: of Joint Motion; Soucie et al. 2011, Haemophilia 17:500-507) turned into the model's
#: interior angles and widened where the planar model lumps several joints into one
#: (docs/plausibility.md has the arithmetic).
JOINT_RANGES_DEG: dict[str, JointRange] = {
    "ankle": JointRange(50.0, 160.0, "ski to shank: 90 deg upright; dorsiflexion 20, "
                                     "plantarflexion 50 (AAOS), +20 each side for the boot's "
                                     "forward lean and digitising"),
    "knee": JointRange(30.0, 190.0, "flexion to 150 (Soucie 2011, passive), hyperextension "
                                    "10 (beyond is pathological genu recurvatum)"),
    "hip": JointRange(20.0, 210.0, "thigh to the hip-shoulder line: flexion 120 (AAOS) plus "
                                   "the lumbar flexion the planar trunk lumps in (the paper's "
                                   "crouch is 38 deg); extension 30 (AAOS)"),
    "neck": JointRange(80.0, 250.0, "hip-shoulder line to shoulder-vertex line, 180 upright: "
                                    "extension 60 (AAOS cervical) + 20 of upper thoracic, "
                                    "flexion 50 (AAOS), +20 for digitising"),
}

#: A joint angle within this of a range's end [deg] is on it, not outside: a solver that
#: stops on a bound meets it to its own tolerance (IPOPT relaxes bounds by 1e-8 of their
#: size; the consistent optimum of kang-jian-k90 for distance ends 5e-7 deg below the neck's
#: 80 deg, which its program shares with this range).
JOINT_RANGE_ROUND_OFF_DEG = 1e-4

#: Take-off (skis on the table, start of the extension to the edge) [s]: outside this band
#: the events are not a take-off. Measured take-offs last a few tenths of a second
#: (force plates in the table: Virmavirta & Komi 1993, Scand J Med Sci Sports 3:229-243;
#: the paper's K45 jump 0.2 s); the band is half the shortest to well beyond the longest.
TAKEOFF_DURATION_S = (0.10, 0.50)

#: Film segment lengths may differ from de Leva's (1996) proportions scaled by stature by
#: this fraction: inter-individual proportions vary by a few per cent (Drillis & Contini
#: 1966), 2-D projection and digitising add some; ±35% catches a wrong landmark, plane
#: or unit (a 7.5 cm upper arm for 1.70 m is −73%) without flagging real athletes.
SEGMENT_LENGTH_TOLERANCE = 0.35

#: The largest peak normal force of a take-off, in body weights (body mass × g): measured
#: take-offs stay at a few body weights (Virmavirta & Komi 1993); six is far above, where
#: only a wrong unit, gain or plate channel gets.
MAX_BODY_WEIGHTS = 6.0

#: The optimum may ask at most this multiple of the largest force measured: beyond, it
#: rests on F(θ3, θ4) where the plate never measured it.
OPTIMUM_FORCE_RATIO = 1.5

#: F over the optimizer's stage boxes may leave the measured range [min, max] by this
#: fraction of its width at either end; beyond, the fit invents forces the take-off never
#: showed (the quadratic is not determined off the filmed path).
FORCE_RANGE_MARGIN = 0.5

#: Points per side of the (θ3, θ4) grid on which F is evaluated over each stage box
#: (corners and edges included; the quadratic's interior extremum is added exactly).
BOX_GRID_POINTS = 9


@dataclass(frozen=True)
class TorqueLimit:
    """The largest joint torque a measured athlete's leg gave, with its source [N·m]."""

    per_leg_nm: float
    source: str


#: The strongest measured extension torques per leg (isometric, at the joint's strongest angle).
#: Knee: the strongest of 35 trained men, 311.5 N·m (mean 199.8 ± 47.3 N·m) at 80° of knee
#: flexion (Absolute and normalized normative torque values of knee extensors and flexors in
#: healthy trained subjects, Arthrosc Sports Med Rehabil 2023, doi:10.1016/j.asmr.2023.100861);
#: ankle: plantar flexion, about 330 N·m (Lewis, King, Yeadon & Conceição 2012, J Appl Biomech
#: 28:520-529: a 10 N·m fit error is 3% of the participant's maximum). The hip is not judged:
#: the project's library holds no published hip-extension figure (docs/plausibility.md).
JOINT_TORQUE_LIMITS: dict[str, TorqueLimit] = {
    "ankle": TorqueLimit(330.0, "plantar flexion, Lewis et al. 2012 (J Appl Biomech 28:520)"),
    "knee": TorqueLimit(311.5, "knee extension, strongest of 35 trained men (Arthrosc Sports "
                               "Med Rehabil 2023, doi:10.1016/j.asmr.2023.100861)"),
}
#: The planar model lumps both legs into one chain: its joint torque is both legs' together.
LEGS = 2
#: The consistent optimum may ask at most this multiple of both legs' measured maximum: a
#: margin for elite jumpers, stronger than the measured groups, and for the planar model's
#: lumped joints (our judgement). Beyond it the torque is no human's.
TORQUE_LIMIT_FACTOR = 1.5

#: The consistent optimum's centre of pressure may leave the foot (core.body.FOOT_ON_SKI_M) by
#: this much [m] (the model's moment slack where F is small, docs/model.md) ...
COP_TOLERANCE_M = 0.02
#: ... and is judged only where the table carries at least this share of its peak force
#: (where F is small the centre of pressure means little).
COP_LOADED_SHARE = 0.1
