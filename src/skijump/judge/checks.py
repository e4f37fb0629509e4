"""Plausibility checks: from the core records of a result to a :class:`Verdict`.

Each check is a small function of the records that returns the findings it
makes (an empty tuple when it has none); :func:`judge_filmed` runs those on
the filmed motion (what ``skijump check`` can say before the optimizer),
:func:`judge_result` those and the ones on the optimum. The thresholds and
their sources are :mod:`skijump.judge.thresholds` (docs/plausibility.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from skijump.core import model
from skijump.core.body import FOOT_ON_SKI_M, POSTURE_KEYS, SEGMENTS
from skijump.core.model import com_unexplained, normal_force, stage_box
from skijump.core.records import ConsistentSolution, FitResult, Session, StagedSolution
from skijump.core.settings import ForceFitMethod
from skijump.judge import thresholds as th

__all__ = [
    "WarningCode",
    "Finding",
    "Verdict",
    "judge_filmed",
    "judge_result",
    "static_load_n",
    "takeoff_window",
    "force_range_over_boxes",
]


class WarningCode(StrEnum):
    """What a plausibility warning is about (``summary.json`` ``warnings[].code``)."""

    FILMED_TAKEOFF_ANGLE = "filmed-takeoff-angle"
    OPTIMAL_TAKEOFF_ANGLE = "optimal-takeoff-angle"
    TAKEOFF_DURATION = "takeoff-duration"
    FILMED_JOINT_RANGE = "filmed-joint-range"
    OPTIMAL_JOINT_RANGE = "optimal-joint-range"
    SEGMENT_LENGTH = "segment-length"
    PEAK_FORCE_LOW = "peak-force-below-static-load"
    PEAK_FORCE_HIGH = "peak-force-above-limit"
    OPTIMUM_FORCE = "optimum-force-extrapolated"
    CONSISTENT_TAKEOFF_ANGLE = "consistent-takeoff-angle"
    CONSISTENT_JOINT_RANGE = "consistent-joint-range"
    CONSISTENT_FORCE = "consistent-force-extrapolated"
    CONSISTENT_COP = "consistent-cop-off-foot"
    CONSISTENT_TORQUE = "consistent-joint-torque"
    COM_UNEXPLAINED = "com-velocity-residual"
    FORCE_FIT_UNDETERMINED = "force-fit-poorly-determined"


@dataclass(frozen=True)
class Finding:
    """One plausibility warning: its code and a sentence a coach can read."""

    code: WarningCode
    message: str

    def as_dict(self) -> dict[str, str]:
        return {"code": self.code.value, "message": self.message}


@dataclass(frozen=True)
class Verdict:
    """Whether a result can be trusted: plausible when no check made a finding."""

    warnings: tuple[Finding, ...] = ()

    @property
    def plausible(self) -> bool:
        return not self.warnings

    @property
    def codes(self) -> tuple[str, ...]:
        return tuple(w.code.value for w in self.warnings)


Findings = tuple[Finding, ...]


def static_load_n(session: Session) -> float:
    """Normal force of the table on the resting jumper and skis, m g cos α [N]."""
    return model.static_load_n(session.athlete.total_mass_kg, session.optimize.gravity_mps2,
                               session.hill.table_inclination_rad)


def takeoff_window(fit: FitResult) -> NDArray[np.bool_]:
    """Film frames inside the take-off, start and end included."""
    t = fit.kinematics.time_s
    return (t >= fit.takeoff_start_s) & (t <= fit.takeoff_end_s)


def _angle(velocity: NDArray[np.float64]) -> float:
    return math.degrees(math.atan2(velocity[1], velocity[0]))


def leaves_upwards(velocity_mps: NDArray[np.float64]) -> bool:
    """Whether a take-off leaves the edge upwards and forwards: v1 > 0 and v2 > 0.

    ``velocity_mps`` the centre of mass's velocity at the edge in the table frame
    (v1 along the table, v2 perpendicular to it, up) [m/s].
    """
    v1, v2 = (float(v) for v in velocity_mps)
    return math.isfinite(v1) and math.isfinite(v2) and v2 > 0.0 and v1 > 0.0


def _below_table(code: WarningCode, who: str, velocity: NDArray[np.float64]) -> Findings:
    if leaves_upwards(velocity):
        return ()
    v1, v2 = (float(v) for v in velocity)
    return (Finding(code, f"the {who} centre of mass leaves the edge at {_angle(velocity):+.1f} "
                          f"deg (v1 {v1:+.2f}, v2 {v2:+.2f} m/s): expected upwards and forwards "
                          f"(v1 > 0, v2 > 0), not into or along the table"),)


def filmed_takeoff_angle(session: Session, fit: FitResult) -> Findings:
    """The filmed take-off: v2 > 0 (and v1 > 0) at the edge."""
    _, velocity = fit.kinematics.state_at(fit.takeoff_end_s)
    return _below_table(WarningCode.FILMED_TAKEOFF_ANGLE, "filmed", velocity)


def takeoff_duration(session: Session, fit: FitResult) -> Findings:
    """T within :data:`~skijump.judge.thresholds.TAKEOFF_DURATION_S`."""
    low, high = th.TAKEOFF_DURATION_S
    duration = fit.problem.takeoff_duration_s
    if low <= duration <= high:
        return ()
    return (Finding(WarningCode.TAKEOFF_DURATION,
                    f"the take-off lasts {duration:.3f} s: expected {low:g}..{high:g} s "
                    f"(check the events in fit.json and the sync)"),)


def _outside_ranges(code: WarningCode, who: str, posture_rad: NDArray[np.float64],
                    labels: NDArray[np.float64], unit: str) -> Findings:
    findings = []
    degrees = np.degrees(posture_rad)
    for i, key in enumerate(POSTURE_KEYS):
        limit = th.JOINT_RANGES_DEG[key]
        column = degrees[:, i]
        slack = th.JOINT_RANGE_ROUND_OFF_DEG
        bad = np.isfinite(column) & ((column < limit.low_deg - slack)
                                     | (column > limit.high_deg + slack))
        if not bad.any():
            continue
        worst = int(np.argmax(np.where(bad, np.abs(column - 0.5 * (limit.low_deg
                                                                    + limit.high_deg)), -1.0)))
        findings.append(Finding(code, f"{who} {key} angle {column[worst]:.1f} deg at {unit} "
                                      f"{labels[worst]:g} ({int(bad.sum())} outside): expected "
                                      f"{limit.low_deg:g}..{limit.high_deg:g} deg "
                                      f"(anatomical range)"))
    return tuple(findings)


def filmed_joint_ranges(session: Session, fit: FitResult) -> Findings:
    """Every film frame of the take-off within the anatomical ranges."""
    window = takeoff_window(fit)
    return _outside_ranges(WarningCode.FILMED_JOINT_RANGE, "filmed",
                           fit.kinematics.posture_rad[window],
                           fit.kinematics.frame[window].astype(np.float64), "frame")


def segment_lengths(session: Session, fit: FitResult) -> Findings:
    """Film segment lengths within ±tolerance of the stature's (B2..B7)."""
    expected = fit.stature_length_m
    if expected is None:
        return ()
    findings = []
    tolerance = th.SEGMENT_LENGTH_TOLERANCE
    for i in range(1, len(SEGMENTS)):
        found, wanted = float(fit.segments.length_m[i]), float(expected[i])
        if not (math.isfinite(found) and wanted > 0.0):
            continue
        if abs(found - wanted) > tolerance * wanted:
            findings.append(Finding(
                WarningCode.SEGMENT_LENGTH,
                f"the film's {SEGMENTS[i]} is {100 * found:.1f} cm, "
                f"{100 * (found / wanted - 1):+.0f}% of the {100 * wanted:.1f} cm expected for "
                f"a {session.athlete.stature_m:.2f} m athlete (allowed ±{100 * tolerance:.0f}%): "
                f"check the landmarks, the plane and the units"))
    return tuple(findings)


def _measured(fit: FitResult) -> NDArray[np.float64]:
    force = fit.kinematics.force_n[takeoff_window(fit)]
    return force[np.isfinite(force)]


def peak_force(session: Session, fit: FitResult) -> Findings:
    """The measured peak between the static load and ``MAX_BODY_WEIGHTS``."""
    measured = _measured(fit)
    if measured.size == 0:
        return ()
    peak = float(measured.max())
    static = static_load_n(session)
    limit = th.MAX_BODY_WEIGHTS * session.athlete.body_mass_kg * session.optimize.gravity_mps2
    if peak < static:
        return (Finding(WarningCode.PEAK_FORCE_LOW,
                        f"the largest normal force of the take-off, {peak:.0f} N, is below the "
                        f"static load of jumper and skis, {static:.0f} N: check the plate's "
                        f"channel, units and sync"),)
    if peak > limit:
        return (Finding(WarningCode.PEAK_FORCE_HIGH,
                        f"the largest normal force of the take-off, {peak:.0f} N, is above "
                        f"{th.MAX_BODY_WEIGHTS:g} body weights ({limit:.0f} N): check the "
                        f"plate's units and gain"),)
    return ()


def com_velocity_residual(session: Session, fit: FitResult) -> Findings:
    """The plate's forces explain the filmed centre of mass (fit's residual)."""
    residual, lowpass = fit.com_residual_rms_m, fit.com_lowpass_rms_m
    if residual is None or lowpass is None or not com_unexplained(residual, lowpass):
        return ()
    mm = ", ".join(f"{1000 * r:.1f}" for r in residual)
    noise = ", ".join(f"{1000 * r:.1f}" for r in lowpass)
    return (Finding(WarningCode.COM_UNEXPLAINED,
                    f"the plate's forces do not explain the filmed centre of mass: residual RMS "
                    f"{mm} mm against the low-pass's {noise} mm (check the sync, the masses and "
                    f"the plate's calibration)"),)


def optimal_takeoff_angle(session: Session, fit: FitResult,
                          solution: StagedSolution) -> Findings:
    """The optimal take-off: v2 > 0 (and v1 > 0) at the last stage."""
    return _below_table(WarningCode.OPTIMAL_TAKEOFF_ANGLE, "optimal", solution.velocity_mps[-1])


def optimal_joint_ranges(session: Session, fit: FitResult,
                         solution: StagedSolution) -> Findings:
    """Every stage's posture within the anatomical ranges."""
    stages = np.arange(solution.time_s.shape[0], dtype=np.float64)
    return _outside_ranges(WarningCode.OPTIMAL_JOINT_RANGE, "optimal", solution.posture_rad,
                           stages, "stage")


def _force_asked(code: WarningCode, who: str, fit: FitResult, asked: float,
                 where: str) -> Findings:
    measured = _measured(fit)
    if measured.size == 0 or measured.max() <= 0.0:
        return ()
    peak = float(measured.max())
    if asked <= th.OPTIMUM_FORCE_RATIO * peak:
        return ()
    return (Finding(code, f"the {who} asks {asked:.0f} N of the table, {asked / peak:.1f} times "
                          f"the largest force measured ({peak:.0f} N; allowed "
                          f"{th.OPTIMUM_FORCE_RATIO:g}): {where}"),)


def optimum_force(session: Session, fit: FitResult, solution: StagedSolution) -> Findings:
    """The optimum's largest F at most ``OPTIMUM_FORCE_RATIO`` × the largest measured."""
    return _force_asked(WarningCode.OPTIMUM_FORCE, "optimum", fit,
                        float(np.max(solution.force_n[1:])),
                        "F(theta3, theta4) is extrapolated there")


def consistent_takeoff_angle(session: Session, fit: FitResult,
                             consistent: ConsistentSolution) -> Findings:
    """The consistent optimum (beyond the paper) leaves the edge upwards: v1 > 0, v2 > 0."""
    return _below_table(WarningCode.CONSISTENT_TAKEOFF_ANGLE, "consistent optimum's",
                        consistent.optimum.com_velocity_mps[-1])


def consistent_joint_ranges(session: Session, fit: FitResult,
                            consistent: ConsistentSolution) -> Findings:
    """Every node of the consistent optimum within the anatomical ranges."""
    motion = consistent.optimum
    return _outside_ranges(WarningCode.CONSISTENT_JOINT_RANGE, "consistent optimum's",
                           motion.posture_rad, np.arange(motion.time_s.size, dtype=np.float64),
                           "node")


def consistent_force(session: Session, fit: FitResult,
                     consistent: ConsistentSolution) -> Findings:
    """The consistent optimum's largest F at most ``OPTIMUM_FORCE_RATIO`` × the measured peak."""
    return _force_asked(WarningCode.CONSISTENT_FORCE, "consistent optimum", fit,
                        float(np.max(consistent.optimum.normal_force_n)),
                        "its force capacity (the fitted F(theta3, theta4) lifted to the filmed "
                        "motion's) is extrapolated there")


def consistent_cop(session: Session, fit: FitResult,
                   consistent: ConsistentSolution) -> Findings:
    """The consistent optimum's centre of pressure under the foot (``FOOT_ON_SKI_M``).

    Within ``COP_TOLERANCE_M`` at every node where the table carries at least
    ``COP_LOADED_SHARE`` of the optimum's peak force. The model widens its foot to the
    film's where film and plate cannot be reconciled with a balanced body (docs/model.md);
    an optimum that uses that lever stands on a foot no athlete has.
    """
    motion = consistent.optimum
    force = motion.normal_force_n
    cop = motion.cop_x_m - motion.ankle_m[:, 0]  # from the ankle [m]
    loaded = force >= th.COP_LOADED_SHARE * float(np.max(force))
    heel, toe = FOOT_ON_SKI_M
    off = loaded & np.isfinite(cop) & ((cop < heel - th.COP_TOLERANCE_M)
                                       | (cop > toe + th.COP_TOLERANCE_M))
    if not off.any():
        return ()
    k = int(np.argmax(np.where(off, np.maximum(heel - cop, cop - toe), -np.inf)))
    film = "" if consistent.filmed_within_foot else (
        "; the filmed motion itself is not rotationally balanced (film and plate could not be "
        "reconciled with the centre of pressure under the foot), so the model widened the foot")
    return (Finding(WarningCode.CONSISTENT_COP,
                    f"the consistent optimum's centre of pressure is {cop[k]:+.2f} m from the "
                    f"ankle at t = {motion.time_s[k]:.3f} s ({force[k]:.0f} N): expected under "
                    f"the foot, {heel:+.2f}..{toe:+.2f} m (within {th.COP_TOLERANCE_M:g} m), "
                    f"at {int(off.sum())} node(s){film}"),)


def consistent_torque(session: Session, fit: FitResult,
                      consistent: ConsistentSolution) -> Findings:
    """The consistent optimum's joint torques within a human's (``JOINT_TORQUE_LIMITS``).

    |τ| at most ``TORQUE_LIMIT_FACTOR`` × ``LEGS`` × the strongest measured per leg, for
    each joint that has a published figure (ankle, knee).
    """
    torque = consistent.optimum.joint_torque_nm
    findings = []
    for i, joint in enumerate(POSTURE_KEYS):
        limit = th.JOINT_TORQUE_LIMITS.get(joint)
        if limit is None:
            continue
        most = th.TORQUE_LIMIT_FACTOR * th.LEGS * limit.per_leg_nm
        peak = float(np.max(np.abs(torque[:, i])))
        if peak > most:
            findings.append(Finding(
                WarningCode.CONSISTENT_TORQUE,
                f"the consistent optimum needs {peak:.0f} N*m at the {joint}: expected at most "
                f"{most:.0f} N*m ({th.TORQUE_LIMIT_FACTOR:g} x both legs' "
                f"{limit.per_leg_nm:.0f} N*m, {limit.source})"))
    return tuple(findings)


def force_range_over_boxes(fit: FitResult, solution: StagedSolution) -> tuple[float, float]:
    """The least and largest F(θ3, θ4) [N] over the (θ3, θ4) faces of every stage box.

    F is evaluated on a :data:`~skijump.judge.thresholds.BOX_GRID_POINTS`²
    grid of each box's knee-hip rectangle (corners included) and at the
    quadratic's stationary point where it lies inside: a quadratic's
    extremes over a rectangle lie at its corners, on its edges or there, so
    the grid's edge points bound the edge extrema to the grid's step.
    """
    problem, force = fit.problem, fit.problem.force
    low, high = math.inf, -math.inf
    a = np.array([[2 * force.a, force.f], [force.f, 2 * force.c]])
    stationary = (np.linalg.solve(a, [-force.b, -force.e])
                  if abs(np.linalg.det(a)) > 1e-12 * max(1.0, float(np.abs(a).max()) ** 2)
                  else None)
    grid = np.linspace(0.0, 1.0, th.BOX_GRID_POINTS)
    for stage in range(1, problem.stages + 1):
        lower, upper = stage_box(problem, stage, solution.posture_rad[stage - 1])
        knee = lower[1] + (upper[1] - lower[1]) * grid
        hip = lower[2] + (upper[2] - lower[2]) * grid
        values = normal_force(knee[:, None], hip[None, :], force).ravel()
        if stationary is not None and lower[1] <= stationary[0] <= upper[1] \
                and lower[2] <= stationary[1] <= upper[2]:
            values = np.append(values, normal_force(stationary[0], stationary[1], force))
        low, high = min(low, float(values.min())), max(high, float(values.max()))
    return low, high


def force_fit_determined(session: Session, fit: FitResult,
                         solution: StagedSolution) -> Findings:
    """F over the stage boxes within the measured range, widened by ``FORCE_RANGE_MARGIN``."""
    measured = _measured(fit)
    if measured.size < 2:
        return ()
    least, most = float(measured.min()), float(measured.max())
    margin = th.FORCE_RANGE_MARGIN * (most - least)
    low, high = force_range_over_boxes(fit, solution)
    if least - margin <= low and high <= most + margin:
        return ()
    # The along-path and the athlete's pooled fit are already the determined ones.
    determined = fit.force_fit.method in (ForceFitMethod.ALONG_PATH, ForceFitMethod.ATHLETE)
    remedy = ("use optimize.force_fit = \"along-path\"" if not determined
              else "keep the optimum where F was filmed: optimize.force_domain = \"filmed\"")
    return (Finding(WarningCode.FORCE_FIT_UNDETERMINED,
                    f"F(theta3, theta4) ({fit.force_fit.method} fit) ranges over "
                    f"{low:.0f}..{high:.0f} N in the optimizer's stage boxes against "
                    f"{least:.0f}..{most:.0f} N measured (allowed {100 * th.FORCE_RANGE_MARGIN:.0f}"
                    f"% of that range beyond either end): the fit invents forces the take-off "
                    f"never showed; {remedy}"),)


FilmedCheck = Callable[[Session, FitResult], Findings]
ResultCheck = Callable[[Session, FitResult, StagedSolution], Findings]
ConsistentCheck = Callable[[Session, FitResult, ConsistentSolution], Findings]

#: The checks of the filmed motion, in the order their warnings are listed.
FILMED_CHECKS: tuple[FilmedCheck, ...] = (
    filmed_takeoff_angle, takeoff_duration, filmed_joint_ranges, segment_lengths, peak_force,
    com_velocity_residual,
)
#: The checks of the optimum.
RESULT_CHECKS: tuple[ResultCheck, ...] = (
    optimal_takeoff_angle, optimal_joint_ranges, optimum_force, force_fit_determined,
)
#: The checks of the consistent model's optimum (beyond the paper), where it has one.
CONSISTENT_CHECKS: tuple[ConsistentCheck, ...] = (
    consistent_takeoff_angle, consistent_joint_ranges, consistent_force, consistent_cop,
    consistent_torque,
)


def judge_filmed(session: Session, fit: FitResult, /) -> Verdict:
    """The verdict on the filmed motion alone (before the optimizer)."""
    return Verdict(tuple(f for check in FILMED_CHECKS for f in check(session, fit)))


def judge_result(session: Session, fit: FitResult, solution: StagedSolution, /,
                 consistent: ConsistentSolution | None = None) -> Verdict:
    """The verdict on a result: the filmed motion's checks, the optimum's, the consistent one's.

    ``consistent``: the consistent model's answer (beyond the paper), judged too
    where given; a result with an implausible consistent optimum is implausible.
    """
    optimum = tuple(f for check in RESULT_CHECKS for f in check(session, fit, solution))
    beyond = () if consistent is None else tuple(
        f for check in CONSISTENT_CHECKS for f in check(session, fit, consistent))
    return Verdict(judge_filmed(session, fit).warnings + optimum + beyond)
