"""The Monte Carlo over the input uncertainties (docs/uncertainty.md), on the sample session."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from skijump import fit, ingest, optimize
from skijump.core.settings import DEFAULT_CONSISTENT_DRAWS, SolverMethod
from skijump.errors import ConfigError
from skijump.ingest.settings import TableReader, parse_uncertainty
from skijump.uncertainty import QUANTITIES, SOURCES, Source, resolve_spreads, run_uncertainty
from skijump.uncertainty.analysis import interval

SAMPLE = Path(__file__).resolve().parents[2] / "sample_data" / "li-baoquan-k45"
#: Every source off: the tests switch on the ones they are about.
ZERO = {s.value: 0.0 for s in Source}


@pytest.fixture(scope="module")
def nominal():
    """The sample read and fitted, with a coarse grid solver (fast, not proved)."""
    session = ingest.read_session(SAMPLE)
    fitted = fit.fit_session(session)
    problem = dataclasses.replace(fitted.problem, method=SolverMethod.GRID,
                                  grid_step_rad=math.radians(2.0))
    fitted = dataclasses.replace(fitted, problem=problem)
    return session, fitted, optimize.solve(problem)


def _run(nominal, spreads, *, draws=8, seed=3):
    session, fitted, solution = nominal
    return run_uncertainty(session, fitted, solution, draws=draws, seed=seed,
                           spreads={**ZERO, **spreads})


def _width(result, quantity="speed_gain_mps"):
    found = result.intervals[quantity]
    return found.high - found.low


def test_every_source_is_a_spread_key_of_the_settings():
    from skijump.core.settings import UNCERTAINTY_SOURCES

    assert tuple(s.value for s in Source) == UNCERTAINTY_SOURCES == tuple(s.value for s in SOURCES)


def test_zero_spreads_collapse_every_interval_to_the_nominal_value(nominal):
    result = _run(nominal, {})
    assert result.evaluations == 0
    assert set(result.intervals) == set(QUANTITIES) - {"distance_gain_m"}  # no hill
    for found in result.intervals.values():
        assert found.low == found.high == found.nominal
        assert found.mc_error == 0.0
    assert all(index.first == index.total == 0.0 for index in result.indices.values())
    session, fitted, solution = nominal
    assert result.intervals["final_speed_mps"].nominal == pytest.approx(solution.speed_mps[-1])


def test_draws_zero_turns_it_off(nominal):
    assert _run(nominal, {"lift_drag_rel": 0.1}, draws=0) is None


def test_doubling_a_spread_widens_the_interval_and_raises_its_index(nominal):
    # Two sources of about equal weight on the gain (segments 0.2, bootstrap 0.2), then the
    # bootstrap's doubled; 16 base draws: Sobol' indices of fewer are too rough to order.
    base = {"force_fit_bootstrap": 0.2, "segments_rel": 0.2}
    narrow = _run(nominal, base, draws=16)
    wide = _run(nominal, {**base, "force_fit_bootstrap": 0.4}, draws=16)
    # N (D + 2) Saltelli draws for the indices, N D more plain ones for the intervals.
    assert narrow.evaluations == wide.evaluations == 16 * (2 + 2) + 16 * 2
    assert _width(wide) > 1.3 * _width(narrow) > 0
    for kind in ("first", "total"):
        assert getattr(wide.indices["force_fit_bootstrap"], kind) > \
            getattr(narrow.indices["force_fit_bootstrap"], kind)
    assert wide.indices["air_density_rel"].total == 0.0  # off: not a factor


def test_the_same_seed_gives_the_same_intervals_and_another_seed_others(nominal):
    spreads = {"lift_drag_rel": 0.3, "force_fit_bootstrap": 1.0}
    first = _run(nominal, spreads, seed=11).as_dict()
    assert json.dumps(first) == json.dumps(_run(nominal, spreads, seed=11).as_dict())
    other = _run(nominal, spreads, seed=12).as_dict()
    assert other["intervals"] != first["intervals"]


def test_a_film_source_is_refitted_and_moves_the_filmed_speed(nominal):
    result = _run(nominal, {"digitising_px": 3.0}, draws=2)
    assert result.evaluations == 2 * 3 + 2 * 1 and result.failed == 0
    filmed = result.intervals["filmed_final_speed_mps"]
    assert filmed.high - filmed.low > 1e-4
    assert filmed.low - 0.5 < filmed.nominal < filmed.high + 0.5


def _drawn_films(monkeypatch, nominal, spreads, *, brute=False):
    """The films the refits were given (``fit.fit_session`` recorded), and the result."""
    seen = []
    refit = fit.fit_session

    def recording(session):
        seen.append(np.array(session.film.position_m))
        return refit(session)

    monkeypatch.setattr(fit, "fit_session", recording)
    session, fitted, solution = nominal
    result = run_uncertainty(session, fitted, solution, draws=1, seed=3, brute=brute,
                             spreads={**ZERO, **spreads})
    return seen, result


def test_a_film_draw_is_made_about_the_fits_model_of_the_film(monkeypatch, nominal):
    from skijump.uncertainty.sources import model_film

    session, fitted, _ = nominal
    model = model_film(fitted, fps=session.film.fps)
    # No digitising noise (the sync drawn alone): every drawn film is the model itself,
    # gaps filled; the brute force's keeps the film's gaps for its refit to bridge.
    films, result = _drawn_films(monkeypatch, nominal, {"sync_s": 1e-3})
    assert len(films) == 3 and result.failed == 0
    gaps = np.isnan(session.film.position_m)
    assert gaps.any()
    for film in films:
        np.testing.assert_array_equal(film, model)
    films, _ = _drawn_films(monkeypatch, nominal, {"sync_s": 1e-3}, brute=True)
    for film in films:
        np.testing.assert_array_equal(np.isnan(film), gaps)
        np.testing.assert_array_equal(film[~gaps], model[~gaps])
    # With digitising noise the draws scatter about the model by the spread.
    films, _ = _drawn_films(monkeypatch, nominal, {"digitising_px": 1.0})
    from skijump.uncertainty.sources import metres_per_px

    scatter = np.sqrt(np.mean((np.array(films) - model) ** 2)) / metres_per_px(session)
    assert scatter == pytest.approx(1.0, rel=0.05)


def test_a_film_without_arms_is_drawn_without_them(monkeypatch, nominal):
    # The model has the arms the fit placed; a drawn film leaves them out again, for its
    # refit to place them as the nominal fit did.
    from skijump.core.body import ARM_LANDMARKS, LANDMARKS

    session, _, _ = nominal
    points = np.array(session.film.position_m)
    arms = [LANDMARKS.index(name) for name in ARM_LANDMARKS]
    points[:, arms, :] = np.nan
    armless = dataclasses.replace(session, film=dataclasses.replace(session.film,
                                                                    position_m=points))
    assert not armless.film.arms_filmed
    fitted = fit.fit_session(armless)
    problem = dataclasses.replace(fitted.problem, method=SolverMethod.GRID,
                                  grid_step_rad=math.radians(2.0))
    fitted = dataclasses.replace(fitted, problem=problem)
    films, result = _drawn_films(monkeypatch, (armless, fitted, optimize.solve(problem)),
                                 {"digitising_px": 1.0})
    assert len(films) == 3 and result.failed == 0
    for film in films:
        assert np.isnan(film[:, arms, :]).all()
        assert np.isfinite(np.delete(film, arms, axis=1)).all()


def test_the_model_of_the_film_keeps_the_fits_centre_of_mass_path(nominal):
    # The low-passed landmarks alone round the step of the acceleration at the edge, and
    # a refit of them reads a filmed speed 0.02 m/s off; moved onto the fit's own path
    # of the centre of mass (the plate's impulse), the refit gives the nominal's.
    from skijump.uncertainty.sources import model_film

    session, fitted, _ = nominal

    def filmed_speed(points):
        refit = fit.fit_session(dataclasses.replace(
            session, film=dataclasses.replace(session.film, position_m=points),
            filter=dataclasses.replace(session.filter, cutoff_hz=fitted.filter_cutoff_hz)))
        return float(np.hypot(*refit.kinematics.state_at(refit.takeoff_end_s)[1]))

    nominal_speed = float(np.hypot(*fitted.kinematics.state_at(fitted.takeoff_end_s)[1]))
    model = model_film(fitted, fps=session.film.fps)
    assert abs(filmed_speed(model) - nominal_speed) < 2e-3
    assert abs(filmed_speed(fitted.kinematics.position_m) - nominal_speed) > 1e-2
    # A whole frame moved: the posture is the low-passed one.
    from skijump.fit.kinematics import posture_over_time

    np.testing.assert_allclose(posture_over_time(model), fitted.kinematics.posture_rad,
                               atol=1e-12)


def test_a_film_source_gives_the_same_intervals_for_the_same_seed(nominal):
    spreads = {"digitising_px": 1.0, "calibration_px": 0.3}
    first = _run(nominal, spreads, draws=1, seed=5).as_dict()
    assert json.dumps(first) == json.dumps(_run(nominal, spreads, draws=1, seed=5).as_dict())
    assert _run(nominal, spreads, draws=1, seed=6).as_dict()["intervals"] != \
        first["intervals"]


def test_the_fast_path_matches_the_brute_force_draw_for_draw(nominal):
    # The same design and seed: the fast path fills the film's gaps from the model, the
    # brute force bridges them again on each draw; both choose the cut-off again.
    session, fitted, solution = nominal
    spreads = {**ZERO, "digitising_px": 1.0, "sync_s": 1e-3, "calibration_px": 0.25}
    found = [run_uncertainty(session, fitted, solution, draws=2, seed=1, brute=brute,
                             spreads=spreads) for brute in (False, True)]
    assert found[0].interval_draws == found[1].evaluations == 2 * (3 + 2)
    for quantity, brute in found[1].intervals.items():
        fast = found[0].intervals[quantity]
        width = brute.high - brute.low
        assert width > 0
        assert abs(fast.low - brute.low) < 0.1 * width
        assert abs(fast.high - brute.high) < 0.1 * width


def test_the_sync_source_moves_only_through_the_refit(nominal):
    result = _run(nominal, {"sync_s": 0.004}, draws=2)
    assert result.failed == 0
    assert _width(result, "final_speed_mps") > 0


def test_the_calibration_is_refitted_to_noisy_control_points(nominal):
    from skijump.uncertainty.sources import perturb_calibration

    session, _, _ = nominal
    points = session.film.position_m
    same = perturb_calibration(session, points, noise_px=0.0, rng=np.random.default_rng(0))
    assert same is points
    moved = perturb_calibration(session, points, noise_px=0.3, rng=np.random.default_rng(0))
    shift = np.nanmax(np.abs(moved - points))
    assert 1e-4 < shift < 0.05  # a few tenths of a pixel at ~11 mm/px, more off the poles
    assert np.array_equal(np.isnan(moved), np.isnan(points))
    result = _run(nominal, {"calibration_px": 0.3}, draws=2)
    assert result.failed == 0
    assert _width(result, "filmed_final_speed_mps") > 1e-3


def test_the_event_timing_moves_the_filmed_speed_without_a_refit(nominal):
    result = _run(nominal, {"takeoff_timing_s": 0.005}, draws=2)
    assert result.evaluations == 2 * 3 + 2 * 1 and result.failed == 0
    assert _width(result, "filmed_final_speed_mps") > 1e-4
    assert _width(result, "final_speed_mps") > 1e-4  # T, v0 and theta0 move with the start


def test_the_optimal_speed_band_holds_the_draws_stage_by_stage(nominal):
    _, _, solution = nominal
    result = _run(nominal, {"lift_drag_rel": 0.3, "frontal_area_rel": 0.2}, draws=4)
    band = result.speed_band()
    assert band.shape == (2, solution.speed_mps.shape[0])
    assert np.all(band[0] <= band[1])
    assert band[0, 0] == pytest.approx(band[1, 0])  # every draw starts from the same v0
    assert band[1, -1] - band[0, -1] > 1e-3
    low, high = result.intervals["final_speed_mps"].low, result.intervals["final_speed_mps"].high
    assert (band[0, -1], band[1, -1]) == pytest.approx((low, high))
    block = result.as_dict()["optimal_speed_band_mps"]
    assert block["low"] == pytest.approx(list(band[0])) and len(block["high"]) == band.shape[1]
    # The recording's bands around every optimal curve, the speed's among them.
    bands = result.bands
    np.testing.assert_allclose(bands["speed_mps"], band)
    assert bands["posture_rad"].shape == (2, *solution.posture_rad.shape)
    assert bands["velocity_mps"].shape == (2, *solution.velocity_mps.shape)
    assert np.all(bands["force_n"][0] <= bands["force_n"][1])
    assert np.ptp(bands["force_n"][:, -1]) > 0.0
    assert _run(nominal, {}).speed_band() is None and _run(nominal, {}).bands is None


def test_the_consistent_model_gets_intervals_from_its_own_draws(nominal):
    session, fitted, solution = nominal
    beyond = optimize.solve_consistent(fitted, solution)
    result = run_uncertainty(session, fitted, solution, draws=1, seed=2,
                             spreads={**ZERO, "lift_drag_rel": 0.3},
                             consistent=beyond, consistent_draws=2)
    found = result.consistent
    assert (found.model, found.draws) == ("consistent", 2)
    assert found.failed < 2
    speed = found.intervals["final_speed_mps"]
    assert speed.nominal == pytest.approx(beyond.optimum.final_speed_mps)
    assert speed.low <= speed.high
    block = result.as_dict()["consistent"]
    assert set(block["intervals"]) == {"final_speed_mps", "takeoff_angle_deg", "speed_gain_mps"}
    assert block["faster_share"] in (0.0, 0.5, 1.0)  # of its (at most) two draws
    assert block["verdict"] == found.verdict() and "draws" in block["verdict"]
    assert _run(nominal, {"lift_drag_rel": 0.3}, draws=1).consistent is None
    # With nothing uncertain the consistent interval is the nominal value itself.
    still = run_uncertainty(session, fitted, solution, draws=1, spreads=ZERO,
                            consistent=beyond, consistent_draws=2).consistent
    assert (still.draws, still.failed, still.faster_share) == (0, 0, 1.0)
    for name, found in still.intervals.items():
        assert found.low == found.high == found.nominal and found.mc_error == 0.0, name
    assert still.intervals["final_speed_mps"].nominal == beyond.optimum.final_speed_mps


def test_default_spreads_come_from_the_session(nominal):
    session, fitted, _ = nominal
    spreads = resolve_spreads(session, fitted, {})
    # The digitising noise is the fit's residual: the film about the fit's model of it, in px
    # (the sample was digitised with 0.8 px of noise).
    assert spreads[Source.DIGITISING] == pytest.approx(0.79, abs=0.02)
    assert spreads[Source.SYNC] == pytest.approx(1 / (session.film.fps * math.sqrt(12)))
    # A homography with a residual: its control points are drawn, not a scale.
    k = session.film.calibration.control_points
    assert spreads[Source.CALIBRATION] == 0.0
    assert spreads[Source.CALIBRATION_POINTS] == pytest.approx(
        session.film.calibration.reprojection_rms_px * math.sqrt(k / (2 * k - 8)))
    assert spreads[Source.EVENTS] == pytest.approx(1 / (session.film.fps * math.sqrt(12)))
    assert spreads[Source.SEGMENTS] == SOURCES[Source.SEGMENTS].default
    given = resolve_spreads(session, fitted, {"segments_rel": 0.5, "digitising_px": 1.5})
    assert given[Source.SEGMENTS] == 0.5 and given[Source.DIGITISING] == 1.5


def test_interval_takes_the_central_ninety_percent():
    values = np.arange(1001, dtype=np.float64)
    found = interval(values, 500.0, rng=np.random.default_rng(0))
    assert (found.low, found.high) == pytest.approx((50.0, 950.0), abs=1e-9)
    assert 0 < found.mc_error < 20
    empty = interval(np.full(3, np.nan), 1.0, rng=np.random.default_rng(0))
    assert math.isnan(empty.low) and empty.nominal == 1.0


def _reader(table):
    return TableReader(table, file="session.toml", prefix="uncertainty")


def test_parse_uncertainty_reads_draws_seed_and_spreads():
    settings = parse_uncertainty(_reader({"draws": 16, "seed": 5,
                                          "spread": {"digitising_px": 2.0}}))
    assert (settings.draws, settings.seed, settings.spread_dict()) == (16, 5,
                                                                      {"digitising_px": 2.0})
    assert parse_uncertainty(None).draws == parse_uncertainty(_reader({})).draws
    assert parse_uncertainty(None).consistent_draws == parse_uncertainty(
        _reader({})).consistent_draws == DEFAULT_CONSISTENT_DRAWS
    # By default at most the design's 2 draws plain rows; 0 turns it off.
    assert parse_uncertainty(_reader({"draws": 2})).consistent_draws == 4
    assert parse_uncertainty(_reader({"consistent_draws": 0})).consistent_draws == 0


@pytest.mark.parametrize(("table", "message"), [
    ({"draws": 12}, r"uncertainty\.draws: expected 0 or a power of two"),
    ({"draws": -1}, r"uncertainty\.draws: expected an integer >= 0"),
    ({"spread": {"digitising": 1.0}},
     r"spread\.digitising: unknown key \(expected one of: air_density_rel, .*digitising_px"),
    ({"spread": {"sync_s": -1.0}}, r"uncertainty\.spread\.sync_s: expected a number >= 0"),
    ({"level": 0.95}, r"uncertainty\.level: unknown key \(expected one of: consistent_draws, "
                      r"draws, seed, spread"),
    ({"draws": 2, "consistent_draws": 5},
     r"uncertainty\.consistent_draws: expected at most 2 draws = 4"),
])
def test_parse_uncertainty_refuses_bad_values(table, message):
    with pytest.raises(ConfigError, match=message):
        parse_uncertainty(_reader(table))


def test_run_writes_the_uncertainty_block_and_prints_the_verdict(tmp_path, capsys):
    from skijump.pipeline.cli import main

    session = tmp_path / "session"
    shutil.copytree(SAMPLE, session, ignore=shutil.ignore_patterns("truth.json"))
    toml = (session / "session.toml").read_text(encoding="utf-8").rstrip("\n")
    toml += '\nmethod = "grid"\ngrid_step_deg = 5.0\n\n[uncertainty]\ndraws = 2\nseed = 4\n' \
            '[uncertainty.spread]\ndigitising_px = 0.0\ncalibration_px = 0.0\nsync_s = 0.0\n' \
            'takeoff_timing_s = 0.0\n'
    (session / "session.toml").write_text(toml, encoding="utf-8")
    assert main(["run", str(session), "--out", str(tmp_path / "out")]) == 0
    results = tmp_path / "out" / "li-baoquan-k45"
    block = json.loads((results / "summary.json").read_text())["uncertainty"]
    assert (block["draws"], block["seed"], block["level"]) == (2, 4, 0.9)
    assert block["evaluations"] == 2 * (5 + 2) + 2 * 5
    gain = block["intervals"]["speed_gain_mps"]
    assert gain["low"] <= gain["high"]
    assert set(block["indices"]) == {s.value for s in Source}
    # The consistent model is drawn by default: its first 2 draws = 4 plain draws.
    beyond = block["consistent"]
    assert (beyond["model"], beyond["draws"]) == ("consistent", 4)
    assert beyond["failed"] < 4
    found = beyond["intervals"]["speed_gain_mps"]
    assert math.isfinite(found["nominal"]) and found["low"] <= found["high"]
    assert set(beyond["intervals"]) == {"final_speed_mps", "takeoff_angle_deg", "speed_gain_mps",
                                        "distance_gain_m"}  # the sample has a hill
    out = capsys.readouterr().out
    assert f"90% in {gain['low']:+.2f}..{gain['high']:+.2f} m/s" in out
    assert block["verdict"] in out and beyond["verdict"] in out
    config = (results / "config.toml").read_text(encoding="utf-8")
    assert "[uncertainty]" in config and "draws = 2" in config
    assert "consistent_draws = 4" in config


def test_draws_that_all_fail_give_no_interval_and_say_so():
    from skijump.uncertainty.analysis import Interval, SourceIndex, UncertaintyResult
    nan = math.nan
    result = UncertaintyResult(
        draws=8, evaluations=80, failed=80, seed=1, level=0.9, brute=False,
        spreads={s.value: 0.0 for s in SOURCES},
        intervals={q: Interval(0.1, nan, nan, nan) for q in QUANTITIES},
        indices={s.value: SourceIndex(nan, nan) for s in SOURCES}, faster_share=nan)
    record = json.loads(json.dumps(result.as_dict(), allow_nan=False))  # summary.json's rule
    assert record["faster_share"] is None and record["failed"] == 80
    assert record["intervals"]["speed_gain_mps"] == {"nominal": 0.1, "low": None, "high": None,
                                                     "mc_error": None}
    assert record["verdict"] == "no interval: none of the 80 draws had an answer " \
                                "(docs/uncertainty.md)"


def test_the_headline_gives_each_model_its_gains_with_intervals_and_its_verdict():
    from skijump.pipeline.commands.run import _model_uncertainty_rows

    speed = {"nominal": 0.14, "low": 0.06, "high": 0.22, "mc_error": 0.01}
    distance = {"nominal": 4.6, "low": 2.2, "high": 6.5, "mc_error": 0.3}
    block = {"intervals": {"speed_gain_mps": speed, "distance_gain_m": distance},
             "verdict": "the optimum is faster in 100% of draws"}
    first, second = _model_uncertainty_rows("paper", block)
    assert first.split() == ("paper: speed gain +0.14 m/s, 90% in +0.06..+0.22 m/s; distance "
                             "gain +4.6 m, 90% in +2.2..+6.5 m").split()
    assert second.strip() == block["verdict"]
    no_hill = {"intervals": {"speed_gain_mps": speed}, "verdict": "no gain beyond ..."}
    assert "distance" not in _model_uncertainty_rows("consistent", no_hill)[0]
    assert _model_uncertainty_rows("consistent", None) == [
        "    consistent: not drawn ([uncertainty] consistent_draws = 0; docs/uncertainty.md)"]
    assert "objective" in _model_uncertainty_rows("consistent", None, "not with objective")[0]


def test_a_consistent_draw_that_leaves_the_table_downwards_is_left_out(nominal, monkeypatch):
    session, fitted, solution = nominal
    beyond = optimize.solve_consistent(fitted, solution)
    solve = optimize.solve_consistent
    calls = []

    def every_other_downwards(*args, **kwargs):  # as kang-jian-k90's seed-0 draw did
        found = solve(*args, **kwargs)
        calls.append(found)
        if len(calls) % 2:
            return found
        velocity = np.array(found.optimum.com_velocity_mps)
        velocity[-1, 1] = -0.75
        return dataclasses.replace(found, optimum=dataclasses.replace(
            found.optimum, com_velocity_mps=velocity))

    monkeypatch.setattr(optimize, "solve_consistent", every_other_downwards)
    found = run_uncertainty(session, fitted, solution, draws=1, seed=2,
                            spreads={**ZERO, "lift_drag_rel": 0.3},
                            consistent=beyond, consistent_draws=2).consistent
    assert len(calls) == 2 and (found.draws, found.failed) == (2, 1)
    assert found.intervals["takeoff_angle_deg"].low > 0.0
