"""The consistent model beyond the paper (optimize.consistent; docs/model.md).

The bar of issue 14: the outputs are consistent (checked on ``optimal_motion.csv``
with ``fit.json``'s segments), the filmed take-off through the model gives back
the plate's force and the filmed speed, the optimum is never below the filmed
take-off, and a hand-solvable case matches its closed form.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import skijump.optimize.consistent as consistent
from skijump.core.body import (
    LANDMARKS,
    SEGMENTS,
    SegmentParameters,
    segment_com_positions,
    system_com,
)
from skijump.core.records import (
    FitResult,
    ForceCoefficients,
    ForceFitReport,
    Kinematics,
    TakeoffProblem,
)
from skijump.core.settings import Objective
from skijump.errors import OptimizeError

REPO = Path(__file__).resolve().parents[2]
SAMPLES = sorted(p.name for p in (REPO / "sample_data").iterdir()
                 if (p / "session.toml").is_file())


def _rows(path: Path) -> dict[str, np.ndarray]:
    with path.open(encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    return {k: np.array([float(r[k]) if r[k] else math.nan for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One `skijump run` of the bundled sample: its results folder."""
    from skijump.pipeline.cli import main

    out = tmp_path_factory.mktemp("consistent")
    assert main(["run", str(REPO / "sample_data" / "li-baoquan-k45"), "--out", str(out)]) == 0
    return out / "li-baoquan-k45"


def test_the_centre_of_mass_rises_as_fast_as_its_velocity_says(run):
    motion = _rows(run / "optimal_motion.csv")
    rate = np.gradient(motion["com_y_m"], motion["time_s"], edge_order=2)
    v2 = motion["com_v2_mps"]
    assert np.max(np.abs(rate - v2)) <= 0.01 * np.ptp(v2)


def test_the_centre_of_mass_is_the_posture_s_with_fit_json_s_segments(run):
    fit = json.loads((run / "fit.json").read_text())
    seg = fit["segments"]
    geometry = fit["segment_geometry"]
    segments = SegmentParameters(
        mass_kg=np.array([seg[n]["mass_kg"] for n in SEGMENTS]),
        length_m=np.array([seg[n]["length_m"] for n in SEGMENTS]),
        com_fraction=np.array([seg[n]["com_fraction"] for n in SEGMENTS]),
        inertia_kgm2=np.array([seg[n]["inertia_kgm2"] for n in SEGMENTS]),
        arm_offset_rad=np.radians(geometry["arm_offset_deg"]),
        ski_com_m=np.array(geometry["ski_com_m"]))
    for name in ("optimal_motion.csv", "filmed_motion.csv"):
        motion = _rows(run / name)
        posture = np.radians(np.column_stack([motion[f"{k}_deg"] for k in
                                              ("ankle", "knee", "hip", "neck")]))
        ankle = np.column_stack([motion["ankle_x_m"], motion["ankle_y_m"]])
        com = system_com(segment_com_positions(posture, segments, ankle_m=ankle),
                         segments.mass_kg)
        assert np.max(np.abs(com[:, 1] - motion["com_y_m"])) < 0.002, name
        assert np.max(np.abs(com[:, 0] - motion["com_x_m"])) < 0.002, name


def test_the_table_pushes_no_harder_than_the_capacity_and_never_pulls(run):
    motion = _rows(run / "optimal_motion.csv")
    assert np.all(motion["normal_force_n"] <= motion["force_capacity_n"] + 0.01)
    assert np.all(motion["normal_force_n"] >= -0.01)


def test_the_centre_of_pressure_stays_under_the_foot(run):
    motion, filmed = _rows(run / "optimal_motion.csv"), _rows(run / "filmed_motion.csv")
    force = motion["normal_force_n"]
    loaded = force > 1.0
    ankle = motion["ankle_x_m"]
    moment = (motion["cop_x_m"] - ankle)[loaded] * force[loaded]
    heel = (motion["cop_heel_x_m"] - ankle)[loaded]
    toe = (motion["cop_toe_x_m"] - ankle)[loaded]
    slack = consistent.COP_MOMENT_SLACK_NM + 1e-3
    assert np.all(moment >= heel * force[loaded] - slack)
    assert np.all(moment <= toe * force[loaded] + slack)
    # The bounds are the foot's: the balanced samples' film and plate reconcile with the centre
    # of pressure under it, so nothing is widened; only the toe is kept behind the table's edge
    # (where the ankle is at the last node) over the last nodes.
    foot_heel, foot_toe = consistent.FOOT_ON_SKI_M
    filmed_heel = filmed["cop_heel_x_m"] - filmed["ankle_x_m"]
    filmed_toe = filmed["cop_toe_x_m"] - filmed["ankle_x_m"]
    np.testing.assert_allclose(filmed_heel, motion["cop_heel_x_m"] - ankle, atol=1e-9)
    np.testing.assert_allclose(filmed_heel, foot_heel, atol=1e-9)
    edge = filmed["ankle_x_m"][-1]
    assert np.all(filmed_toe <= foot_toe + 1e-9)
    np.testing.assert_allclose(filmed_toe[:-3], foot_toe, atol=1e-9)
    assert filmed_toe[-1] == pytest.approx(0.0, abs=0.005)
    for name, m in (("optimum", motion), ("filmed", filmed)):
        f = m["normal_force_n"]
        pushing = f > 1.0
        assert np.all(m["cop_toe_x_m"] <= edge + 0.005), name
        beyond = (m["cop_x_m"] - edge)[pushing] * f[pushing]
        assert np.all(beyond <= slack + 0.005 * f[pushing]), name  # the table pushes behind it
    cop = (filmed["cop_x_m"] - filmed["ankle_x_m"])[loaded]
    f = filmed["normal_force_n"][loaded]
    assert np.all(cop * f >= foot_heel * f - slack) and np.all(cop * f <= foot_toe * f + slack)
    terms = json.loads((run / "summary.json").read_text())["consistent_solver"]
    assert terms["cop_bounds_m"] == pytest.approx([foot_heel, foot_toe])
    assert terms["filmed_within_foot"] is True


def test_the_summary_holds_both_models_and_what_the_consistent_one_tried(run):
    summary = json.loads((run / "summary.json").read_text())
    assert summary["model"] == "paper"
    assert summary["final_speed_mps"] == summary["paper"]["final_speed_mps"]
    terms = summary["consistent_solver"]
    assert terms["optimum"] == "local"
    assert [s["name"] for s in terms["starts"]] == list(consistent.STARTS)
    assert summary["consistent"]["final_speed_mps"] == pytest.approx(terms["objective_value"])


@pytest.fixture(scope="module")
def solved():
    """Every bundled session fitted, staged and solved by the consistent model."""
    from skijump.fit import fit_session
    from skijump.ingest import read_session
    from skijump.optimize import solve

    out = {}
    for name in SAMPLES:
        session = read_session(REPO / "sample_data" / name)
        fitted = fit_session(session)
        paper = solve(fitted.problem)
        out[name] = (fitted, consistent.solve_consistent(fitted, paper), session, paper)
    return out


@pytest.mark.parametrize("name", SAMPLES)
def test_the_filmed_take_off_through_the_model_gives_back_the_plate_and_the_film(solved, name):
    fitted, result, *_ = solved[name]
    filmed = result.filmed
    kin = fitted.kinematics
    measured = consistent._measured_on_grid(filmed.time_s, kin.time_s - fitted.takeoff_start_s,
                                            kin.force_n)
    inner = slice(1, -1)  # the plate steps at both ends, between film frames
    rms = float(np.sqrt(np.nanmean((filmed.normal_force_n - measured)[inner] ** 2)))
    assert rms <= fitted.force_fit.rms_n
    _, velocity = kin.state_at(fitted.takeoff_end_s)
    assert filmed.final_speed_mps == pytest.approx(float(np.hypot(*velocity)), abs=0.05)
    # ... with a posture the film shows (reconciled within a degree RMS).
    raw = consistent._filmed_on_grid(fitted, filmed.time_s)[0]
    assert np.degrees(np.sqrt(np.mean((filmed.posture_rad - raw) ** 2))) < 1.0


@pytest.mark.parametrize("name", SAMPLES)
def test_the_consistent_optimum_is_never_below_the_filmed_take_off(solved, name):
    _, result, *_ = solved[name]
    assert result.objective_value >= result.filmed_objective_value
    assert result.optimum.final_speed_mps >= result.filmed.final_speed_mps - 1e-9
    assert np.all(result.filmed.normal_force_n <= result.filmed.force_capacity_n)


@pytest.mark.parametrize("name", SAMPLES)
def test_the_optimum_is_no_stronger_than_the_filmed_take_off(solved, name):
    """Ankle, knee and hip: |τ| of the optimum within the filmed motion's peak (+1 N·m) at
    every node. Without the bound the optimum asked 1.0-1.5 kN·m at the hip of these 62 kg
    samples, two to four times what their film shows."""
    _, result, *_ = solved[name]
    joints = list(consistent.TORQUE_BOUNDED_JOINTS)
    peak = np.abs(result.filmed.joint_torque_nm[:, joints]).max(axis=0)
    np.testing.assert_allclose(result.torque_bounds_nm,
                               consistent.TORQUE_FACTOR * peak + consistent.TORQUE_SLACK_NM)
    assert np.all(np.abs(result.optimum.joint_torque_nm[:, joints])
                  <= result.torque_bounds_nm + 1e-3)
    assert consistent.TORQUE_FACTOR == 1.0 and joints == [0, 1, 2]


@pytest.mark.parametrize("name", SAMPLES)
def test_the_consistent_optimum_of_every_sample_is_plausible(solved, name):
    from skijump.judge import judge_result

    fitted, result, session, paper = solved[name]
    assert judge_result(session, fitted, paper, result).warnings == ()
    assert result.improved  # a start beat the filmed take-off: the column is an optimum
    ran = [s for s in result.starts if s.status != consistent.SKIPPED]
    assert [s.name for s in result.starts] == list(consistent.STARTS)
    assert len(ran) >= 2 and all(s.status == "Solve_Succeeded" for s in ran)


def _judged(solved, **changes):
    from skijump.judge import judge_result

    fitted, result, session, paper = solved["li-baoquan-k45"]
    optimum = dataclasses.replace(result.optimum, **changes)
    return judge_result(session, fitted, paper, dataclasses.replace(result, optimum=optimum))


def test_a_consistent_optimum_that_falls_into_the_table_is_implausible(solved):
    velocity = solved["li-baoquan-k45"][1].optimum.com_velocity_mps.copy()
    velocity[-1, 1] = -1.5
    verdict = _judged(solved, com_velocity_mps=velocity)
    assert [w.code.value for w in verdict.warnings] == ["consistent-takeoff-angle"]
    assert verdict.warnings[0].message.startswith(
        "the consistent optimum's centre of mass leaves the edge at -")
    assert not verdict.plausible


def test_a_consistent_optimum_beyond_a_joint_s_range_is_implausible(solved):
    posture = solved["li-baoquan-k45"][1].optimum.posture_rad.copy()
    posture[7, 1] = np.radians(20.0)  # the knee folded beyond 150° of flexion
    verdict = _judged(solved, posture_rad=posture)
    assert [w.code.value for w in verdict.warnings] == ["consistent-joint-range"]
    assert "consistent optimum's knee angle 20.0 deg at node 7" in verdict.warnings[0].message


def test_a_consistent_optimum_far_above_the_measured_force_is_implausible(solved):
    fitted = solved["li-baoquan-k45"][0]
    peak = float(np.nanmax(fitted.kinematics.force_n))
    force = solved["li-baoquan-k45"][1].optimum.normal_force_n.copy()
    force[5] = 1.6 * peak
    verdict = _judged(solved, normal_force_n=force)
    assert [w.code.value for w in verdict.warnings] == ["consistent-force-extrapolated"]
    assert verdict.warnings[0].message.startswith(f"the consistent optimum asks {1.6 * peak:.0f}")
    force[5] = 1.45 * peak
    assert _judged(solved, normal_force_n=force).plausible


def test_a_consistent_optimum_off_the_foot_is_implausible(solved):
    optimum = solved["li-baoquan-k45"][1].optimum
    k = int(np.argmax(optimum.normal_force_n))
    cop = optimum.cop_x_m.copy()
    cop[k] = optimum.ankle_m[k, 0] - 0.5  # half a metre behind the ankle, at the peak force
    verdict = _judged(solved, cop_x_m=cop)
    assert [w.code.value for w in verdict.warnings] == ["consistent-cop-off-foot"]
    assert verdict.warnings[0].message.startswith(
        "the consistent optimum's centre of pressure is -0.50 m from the ankle at t = ")
    assert not verdict.plausible
    cop[k] = optimum.ankle_m[k, 0] - 0.115  # within the tolerance behind the heel
    assert _judged(solved, cop_x_m=cop).plausible


def test_a_consistent_optimum_beyond_a_human_s_knee_torque_is_implausible(solved):
    from skijump.judge import thresholds as th

    most = th.TORQUE_LIMIT_FACTOR * th.LEGS * th.JOINT_TORQUE_LIMITS["knee"].per_leg_nm
    torque = solved["li-baoquan-k45"][1].optimum.joint_torque_nm.copy()
    torque[9, 1] = 1.2 * most
    verdict = _judged(solved, joint_torque_nm=torque)
    assert [w.code.value for w in verdict.warnings] == ["consistent-joint-torque"]
    assert verdict.warnings[0].message.startswith(
        f"the consistent optimum needs {1.2 * most:.0f} N*m at the knee: expected at most "
        f"{most:.0f} N*m")
    torque[9, 1] = -0.95 * most
    assert _judged(solved, joint_torque_nm=torque).plausible


def test_the_bundled_samples_ask_a_human_s_torques_and_keep_the_foot(solved):
    """What the checks above guard, on the regenerated (balanced) samples: every sample's film
    reconciles under the foot, and its optimum stays below the torque limits."""
    from skijump.judge import thresholds as th

    for name, (_, result, *_) in solved.items():
        assert result.filmed_within_foot, name
        for i, joint in enumerate(("ankle", "knee")):
            most = th.TORQUE_LIMIT_FACTOR * th.LEGS * th.JOINT_TORQUE_LIMITS[joint].per_leg_nm
            assert np.max(np.abs(result.optimum.joint_torque_nm[:, i])) < most, (name, joint)


def test_a_draw_warm_started_from_its_own_nominal_ends_at_the_nominal_optimum(solved):
    """The uncertainty's warm start (``warm=``) on the nominal's own inputs: one start, from
    the nominal's optimum, which it gives back (IPOPT's tolerance)."""
    fitted, result, _, paper = solved["li-baoquan-k45"]
    again = consistent.solve_consistent(fitted, paper, warm=result)
    assert [(s.name, s.status) for s in again.starts] == [(consistent.WARM_START,
                                                           "Solve_Succeeded")]
    assert again.optimum.final_speed_mps == pytest.approx(result.optimum.final_speed_mps,
                                                          abs=1e-6)
    assert np.max(np.abs(again.optimum.posture_rad - result.optimum.posture_rad)) < 1e-4
    assert np.max(np.abs(again.filmed.posture_rad - result.filmed.posture_rad)) < 1e-6
    assert again.capacity_margin_n == pytest.approx(result.capacity_margin_n, abs=1e-3)
    kept = result.warm_start
    assert kept is not None and kept.optimum_x is not None
    assert kept.optimum_x.shape == kept.reconciled_x.shape == kept.optimum_lam_x.shape


def test_a_warm_start_that_fails_falls_back_to_the_multi_start(solved, monkeypatch):
    """IPOPT's warm start stopped before it solved (no iteration allowed): the draw runs the
    multi-start, whose answer it keeps."""
    fitted, result, _, paper = solved["li-baoquan-k45"]
    monkeypatch.setattr(consistent, "_WARM_IPOPT", {**consistent._WARM_IPOPT, "max_iter": 0})
    consistent._warm_solver.cache_clear()
    try:
        again = consistent.solve_consistent(fitted, paper, warm=result)
    finally:
        consistent._warm_solver.cache_clear()
    names = [s.name for s in again.starts]
    assert names == [consistent.WARM_START, *consistent.STARTS]
    assert again.starts[0].status == "Maximum_Iterations_Exceeded"
    assert again.starts[1].status == "Solve_Succeeded"
    assert again.improved and again.objective_value > again.filmed_objective_value


def test_the_headline_s_distance_row_has_the_consistent_column(run):
    from skijump.pipeline.commands.run import headline
    from skijump.pipeline.run_results import SessionSummary

    data = json.loads((run / "summary.json").read_text())
    # The sample flies on its hill (Garmisch-Partenkirchen HS47): both models have a distance.
    assert data["hill_profile"] == "Garmisch-Partenkirchen HS47"
    assert data["paper"]["distance_m"] == pytest.approx(data["optimal_distance_m"])
    assert isinstance(data["consistent"]["distance_m"], float)
    data |= {"hill_profile": "Sapporo HS100", "filmed_distance_m": 90.0,
             "optimal_distance_m": 93.5, "distance_per_speed_m_per_mps": 15.0,
             "distance_per_v2_m_per_mps": 11.0, "distance_per_angle_m_per_deg": 4.0}
    data["paper"]["distance_m"], data["consistent"]["distance_m"] = 93.5, 96.25
    lines = headline(SessionSummary.from_dict(data), run).splitlines()
    row = next(line for line in lines if line.lstrip().startswith("distance [m]"))
    assert row.split() == ["distance", "[m]", "90.0", "93.5", "96.2", "(+3.5,", "+6.2", "m",
                           "on", "Sapporo", "HS100;", "docs/flight.md)"]
    assert "consistent: a local optimum, not proved global" in "\n".join(lines)
    data["consistent_solver"]["optimum"] = "filmed (no start beat it)"
    assert "consistent: no start beat the filmed take-off" in headline(
        SessionSummary.from_dict(data), run)


# --- a hand-solvable case ---------------------------------------------------------------------

MASS_KG, SHANK_M, V1_MPS, T_S = 60.0, 0.5, 20.0, 0.2
THETA0 = np.radians([60.0, 120.0, 100.0, 150.0])
RATE = np.array([0.5, 0.0, 0.0, 0.0])  # rad/s: the "film" turns the shank only


def _point_mass_fit(capacity_n: float) -> FitResult:
    """One rigid body: all mass at the knee (a point on a massless shank), no air, no friction.

    The centre of mass is y = L sin θ2 above the ankle, H about it is 0, so the
    table's force may reach the capacity C throughout; the closed form of the
    best v2 at the edge is v2(0) + (C/m − g) T (pushing at C all along).
    """
    time_s = np.arange(-0.05, T_S + 0.05 + 1e-9, 0.005)
    posture = THETA0 + np.outer(time_s, RATE)
    y_acc = -SHANK_M * np.sin(posture[:, 0]) * RATE[0] ** 2
    position = np.zeros((time_s.size, len(LANDMARKS), 2))
    position[:, LANDMARKS.index("ankle")] = np.column_stack([V1_MPS * time_s,
                                                             np.full(time_s.size, 0.1)])
    v2 = SHANK_M * np.cos(posture[:, 0]) * RATE[0]
    kin = Kinematics(frame=np.arange(time_s.size), time_s=time_s, posture_rad=posture,
                     com_m=np.zeros((time_s.size, 2)),
                     com_velocity_mps=np.column_stack([np.full(time_s.size, V1_MPS), v2]),
                     force_n=MASS_KG * (y_acc + 9.8), position_m=position)
    segments = SegmentParameters(mass_kg=np.array([0.0, MASS_KG, 0, 0, 0, 0, 0]),
                                 length_m=np.array([1.0, SHANK_M, 0.4, 0.5, 0.2, 0.3, 0.3]),
                                 com_fraction=np.array([0.5, 1.0, 0.5, 0.5, 0.5, 0.5, 0.5]),
                                 inertia_kgm2=np.zeros(7))
    force = ForceCoefficients(0.0, 0.0, 0.0, 0.0, 0.0, capacity_n)
    problem = TakeoffProblem(
        total_mass_kg=MASS_KG, inertia_kgm2=np.zeros(6), frontal_area_m2=np.zeros(4),
        force=force, takeoff_duration_s=T_S, lift_drag_ratio=np.zeros(9),
        initial_velocity_mps=np.array([V1_MPS, v2[10]]), initial_posture_rad=THETA0,
        final_posture_rad=np.radians([90.0, 179.0, 146.0, 169.0]), segments=segments)
    return FitResult(kinematics=kin, takeoff_start_s=0.0, takeoff_end_s=T_S, film_offset_s=0.0,
                     filter_cutoff_hz=10.0, segments=segments, inertia_table="point mass",
                     force_fit=ForceFitReport(force, "along-path", 1.0, 1.0, 1.0),
                     problem=problem)


def _rise(v1, v2):
    return v2  # the speed off the table: "speed" would rather fall (|v| grows either way)


def test_one_rigid_body_pushes_at_its_capacity_and_reaches_the_closed_form(monkeypatch):
    # The bounds on rates and joint torques stay out of the way, so that the capacity alone
    # binds (the "film" turns the shank at constant rate: its knee torque is no strength).
    monkeypatch.setattr(consistent, "RATE_FLOOR", (20.0, 500.0, 1e5))
    monkeypatch.setattr(consistent, "TORQUE_FACTOR", 1e3)
    capacity = 1.1 * MASS_KG * 9.8
    result = consistent.solve_consistent(_point_mass_fit(capacity), edge_objective=_rise)
    cap = capacity + result.capacity_margin_n  # the filmed motion needs < C: δ is the slack
    assert result.capacity_margin_n == pytest.approx(consistent.CAPACITY_SLACK_N)
    v2_0 = result.optimum.com_velocity_mps[0, 1]
    # F ≤ C holds at the 31 nodes; between them the transcription's polynomial posture
    # overshoots by O(h²) (h = 6.7 ms): 0.3 mm/s here, so 0.5 mm/s of tolerance.
    assert result.optimum.com_velocity_mps[-1, 1] == pytest.approx(
        v2_0 + (cap / MASS_KG - 9.8) * T_S, abs=5e-4)
    np.testing.assert_allclose(result.optimum.normal_force_n, cap, rtol=1e-6)
    assert result.optimum.com_velocity_mps[:, 0] == pytest.approx(V1_MPS)  # no air, no friction


def test_an_objective_without_a_function_is_refused():
    with pytest.raises(OptimizeError, match="objective 'distance'"):
        consistent.solve_consistent(_point_mass_fit(700.0),
                                    objective=Objective.DISTANCE)


def test_a_film_that_misses_part_of_the_take_off_is_refused():
    fit = _point_mass_fit(700.0)
    short = FitResult(**{**fit.__dict__, "takeoff_start_s": -0.1})
    with pytest.raises(OptimizeError, match="film frames over the whole take-off"):
        consistent.solve_consistent(short)


def test_a_film_with_no_posture_is_refused_with_the_solver_s_reason():
    fit = _point_mass_fit(700.0)
    kin = fit.kinematics
    blank = Kinematics(**{**kin.__dict__, "posture_rad": np.full(kin.posture_rad.shape, np.nan)})
    with pytest.raises(OptimizeError, match="expected a solvable consistent model, found"):
        consistent.solve_consistent(FitResult(**{**fit.__dict__, "kinematics": blank}))
