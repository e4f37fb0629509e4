"""The plausibility checks, one by one, on the bundled sample and records changed from it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from judge_cases import SAMPLES

from skijump import fit, ingest, optimize
from skijump.judge import judge_filmed, judge_result
from skijump.judge import thresholds as th
from skijump.judge.checks import force_range_over_boxes, static_load_n

pytestmark = pytest.mark.skipif(not (SAMPLES / "li-baoquan-k45").is_dir(),
                                reason="sample_data not generated")


@pytest.fixture(scope="module")
def k45():
    session = ingest.read_session(SAMPLES / "li-baoquan-k45")
    fitted = fit.fit_session(session)
    return session, fitted, optimize.solve(fitted.problem)


def _codes(verdict) -> list[str]:
    return [w.code.value for w in verdict.warnings]


def test_the_sample_is_plausible_with_no_warning(k45):
    verdict = judge_result(*k45)
    assert verdict.plausible and verdict.warnings == ()
    assert judge_filmed(*k45[:2]).plausible


@pytest.mark.parametrize("sample", ["li-baoquan-k45-c3d", "li-baoquan-k45-dltdv",
                                    "li-baoquan-k45-hip-first", "kang-jian-k90"])
def test_every_other_bundled_sample_is_plausible_with_no_warning(sample):
    session = ingest.read_session(SAMPLES / sample)
    fitted = fit.fit_session(session)
    assert judge_result(session, fitted, optimize.solve(fitted.problem)).warnings == ()


def test_a_long_takeoff(k45):
    session, fitted, solution = k45
    problem = dataclasses.replace(fitted.problem, takeoff_duration_s=0.6)
    verdict = judge_filmed(session, dataclasses.replace(fitted, problem=problem))
    assert _codes(verdict) == ["takeoff-duration"]
    assert verdict.warnings[0].message.startswith("the take-off lasts 0.600 s: expected "
                                                  "0.1..0.5 s")
    assert not verdict.plausible


def _kinematics(fitted, **changes):
    return dataclasses.replace(fitted, kinematics=dataclasses.replace(fitted.kinematics,
                                                                      **changes))


def test_a_filmed_jump_into_the_table(k45):
    session, fitted, _ = k45
    velocity = np.array(fitted.kinematics.com_velocity_mps) * [1.0, -1.0]
    verdict = judge_filmed(session, _kinematics(fitted, com_velocity_mps=velocity))
    assert _codes(verdict) == ["filmed-takeoff-angle"]
    assert "leaves the edge at -8.6 deg" in verdict.warnings[0].message


def test_a_knee_past_its_range_at_one_frame(k45):
    session, fitted, _ = k45
    posture = np.array(fitted.kinematics.posture_rad)
    frame = int(np.searchsorted(fitted.kinematics.time_s, fitted.takeoff_start_s)) + 3
    posture[frame, 1] = np.radians(197.6)
    verdict = judge_filmed(session, _kinematics(fitted, posture_rad=posture))
    assert _codes(verdict) == ["filmed-joint-range"]
    assert verdict.warnings[0].message == (
        f"filmed knee angle 197.6 deg at frame {fitted.kinematics.frame[frame]} (1 outside): "
        f"expected 30..190 deg (anatomical range)")


def test_an_optimum_outside_the_joint_ranges(k45):
    session, fitted, solution = k45
    posture = np.array(solution.posture_rad)
    posture[4, 3] = np.radians(331.4)
    verdict = judge_result(session, fitted, dataclasses.replace(solution, posture_rad=posture))
    assert _codes(verdict) == ["optimal-joint-range"]
    assert "optimal neck angle 331.4 deg at stage 4" in verdict.warnings[0].message


@pytest.mark.parametrize(("below_deg", "codes"), [(5e-7, []), (0.01, ["optimal-joint-range"])])
def test_an_optimum_on_a_range_s_end_to_round_off_is_on_it(k45, below_deg, codes):
    session, fitted, solution = k45
    posture = np.array(solution.posture_rad)
    posture[4, 3] = np.radians(th.JOINT_RANGES_DEG["neck"].low_deg - below_deg)
    verdict = judge_result(session, fitted, dataclasses.replace(solution, posture_rad=posture))
    assert _codes(verdict) == codes


def test_a_short_upper_arm(k45):
    session, fitted, _ = k45
    length = np.array(fitted.segments.length_m)
    length[5] = 0.075
    segments = dataclasses.replace(fitted.segments, length_m=length)
    verdict = judge_filmed(session, dataclasses.replace(fitted, segments=segments))
    assert _codes(verdict) == ["segment-length"]
    assert verdict.warnings[0].message.startswith(
        "the film's upper_arm is 7.5 cm, -73% of the 27.5 cm expected for a 1.70 m athlete")


@pytest.mark.parametrize(("scale", "code"), [(0.3, "peak-force-below-static-load"),
                                             (6.0, "peak-force-above-limit")])
def test_a_peak_force_that_no_take_off_gives(k45, scale, code):
    session, fitted, _ = k45
    force = np.array(fitted.kinematics.force_n) * scale
    peak = float(np.nanmax(force[(fitted.kinematics.time_s >= fitted.takeoff_start_s)
                                 & (fitted.kinematics.time_s <= fitted.takeoff_end_s)]))
    assert (peak < static_load_n(session)) == (scale < 1)
    assert (peak > th.MAX_BODY_WEIGHTS * 62.0 * 9.8) == (scale > 1)
    assert code in _codes(judge_filmed(session, _kinematics(fitted, force_n=force)))


def test_static_load_is_jumper_and_skis_on_the_inclined_table(k45):
    session = k45[0]  # the table of Garmisch-Partenkirchen HS47, 10°
    level = dataclasses.replace(session, hill=dataclasses.replace(
        session.hill, table_inclination_rad=0.0))
    assert static_load_n(session) == pytest.approx(72.0 * 9.8 * np.cos(np.radians(10.0)))
    assert static_load_n(level) == pytest.approx(72.0 * 9.8)


def test_an_unexplained_centre_of_mass(k45):
    session, fitted, _ = k45
    lowpass = np.array(fitted.com_lowpass_rms_m)
    # The limit is 2 x what the low-pass removes + 2 mm, on either axis.
    just_in = dataclasses.replace(fitted, com_residual_rms_m=2 * lowpass + 0.0019)
    assert judge_filmed(session, just_in).plausible
    out = dataclasses.replace(fitted, com_residual_rms_m=2 * lowpass + [0.0021, 0.0])
    verdict = judge_filmed(session, out)
    assert _codes(verdict) == ["com-velocity-residual"]
    assert "the plate's forces do not explain the filmed centre of mass" in \
        verdict.warnings[0].message


def test_an_optimum_asking_more_than_the_table_gave(k45):
    session, fitted, solution = k45
    peak = float(np.nanmax(fitted.kinematics.force_n))
    force = np.array(solution.force_n)
    force[-1] = 1.49 * peak
    assert judge_result(session, fitted, dataclasses.replace(solution, force_n=force)).plausible
    force[-1] = 1.51 * peak
    verdict = judge_result(session, fitted, dataclasses.replace(solution, force_n=force))
    assert _codes(verdict) == ["optimum-force-extrapolated"]


def test_force_range_over_boxes_is_the_quadratics_extremes(k45):
    """A bowl centred in stage 3's box: least value 0 there (inside, off the grid), largest
    at a corner of some box (a convex function's maximum over a box is at a corner)."""
    from skijump.core.model import normal_force, stage_box
    from skijump.core.records import ForceCoefficients

    session, fitted, solution = k45
    boxes = [stage_box(fitted.problem, j, solution.posture_rad[j - 1])
             for j in range(1, fitted.problem.stages + 1)]
    lower, upper = boxes[2]
    k0, h0 = 0.5 * (lower[1:3] + upper[1:3]) + 0.013 * (upper[1:3] - lower[1:3])
    bowl = ForceCoefficients(1.0, -2 * k0, 1.0, -2 * h0, 0.0, k0 * k0 + h0 * h0)
    problem = dataclasses.replace(fitted.problem, force=bowl)
    low, high = force_range_over_boxes(dataclasses.replace(fitted, problem=problem), solution)
    corners = [normal_force(knee, hip, bowl) for lo, up in boxes for knee in (lo[1], up[1])
               for hip in (lo[2], up[2])]
    assert low == pytest.approx(0.0, abs=1e-12)
    assert high == pytest.approx(max(corners), rel=1e-12)


def test_an_along_path_fit_followed_beyond_the_filmed_range(k45):
    """The default fit with the paper's force_domain = "anywhere": the path's quadratic,
    extrapolated to the straight knee of θ^T, falls to about −9.5 kN."""
    from skijump.core.settings import ForceDomain, ForceFitMethod

    session = k45[0]
    anywhere = dataclasses.replace(session, optimize=dataclasses.replace(
        session.optimize, force_domain=ForceDomain.ANYWHERE))
    fitted = fit.fit_session(anywhere)
    verdict = judge_result(anywhere, fitted, optimize.solve(fitted.problem))
    assert _codes(verdict) == ["force-fit-poorly-determined"]
    assert verdict.warnings[0].message.startswith("F(theta3, theta4) (along-path fit) ranges "
                                                  "over -9505")
    assert verdict.warnings[0].message.endswith('optimize.force_domain = "filmed"')
    # The athlete's pooled fit is a determined one too: the remedy is the domain, not a refit.
    pooled = dataclasses.replace(fitted, force_fit=dataclasses.replace(
        fitted.force_fit, method=ForceFitMethod.ATHLETE))
    verdict = judge_result(anywhere, pooled, optimize.solve(pooled.problem))
    assert verdict.warnings[0].message.startswith("F(theta3, theta4) (athlete fit) ranges")
    assert verdict.warnings[0].message.endswith('optimize.force_domain = "filmed"')
