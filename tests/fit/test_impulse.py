"""The centre of mass's velocity from the forces, fitted to the film (skijump.fit.impulse)."""

import dataclasses

import numpy as np
import pytest
from fit_synthetic import make_session, true_com_velocity, with_film, with_force
from scipy.integrate import cumulative_trapezoid

from skijump.fit import fit_session
from skijump.fit.filtering import butter_lowpass
from skijump.fit.impulse import (
    air_drag_n,
    external_acceleration,
    fit_integration_constants,
)
from skijump.fit.kinematics import com_velocity

AREAS = np.array([0.08, 0.13, 0.32, 0.04])


def test_acceleration_is_the_right_hand_side_of_3_3_and_3_4():
    drag = air_drag_n(0.4, 18.0, air_density_kgpm3=1.225)
    assert drag == pytest.approx(0.5 * 1.225 * 0.4 * 324.0)
    a = external_acceleration(1500.0, 80.0, 0.5, mass_kg=72.0, friction_coefficient=0.03,
                              gravity_mps2=9.8, table_inclination_rad=0.0)
    assert a == pytest.approx([-(80.0 + 45.0) / 72.0, (1500.0 + 40.0) / 72.0 - 9.8])
    # A table sloping 10° down: gravity helps along it and presses less across it.
    a = external_acceleration(0.0, 0.0, 0.0, mass_kg=72.0, friction_coefficient=0.0,
                              gravity_mps2=9.8, table_inclination_rad=np.radians(10.0))
    assert a == pytest.approx(9.8 * np.array([np.sin(np.radians(10)), -np.cos(np.radians(10))]))


def _kinked_jump(fps=200.0, noise_m=0.0, seed=0):
    """On the plate ÿ = +6 m/s² for 0.2 s, then ballistic (−9.8): a kink at the edge."""
    t = np.arange(0.0, 0.3 + 1e-9, 1.0 / fps)
    grid = np.linspace(0.0, 0.3, 3001)
    a = np.stack([np.full_like(grid, -1.2), np.where(grid <= 0.2, 6.0, -9.8)], axis=-1)
    v0 = np.array([18.5, 0.1])
    v = v0 + cumulative_trapezoid(a, grid, axis=0, initial=0.0)
    c = np.array([-3.0, 1.0]) + cumulative_trapezoid(v, grid, axis=0, initial=0.0)
    com = np.stack([np.interp(t, grid, c[:, k]) for k in range(2)], axis=-1)
    com += np.random.default_rng(seed).normal(0.0, noise_m, com.shape)
    truth = np.stack([np.interp(t, grid, v[:, k]) for k in range(2)], axis=-1)
    return t, com, grid, a, truth


def test_a_known_force_history_gives_the_velocity_exactly():
    t, com, grid, a, truth = _kinked_jump()
    fitted = fit_integration_constants(t, com, grid, a)
    assert fitted.frames.size == t.size
    np.testing.assert_allclose(fitted.velocity_mps, truth, atol=1e-6)
    np.testing.assert_allclose(fitted.start_velocity_mps, [18.5, 0.1], atol=1e-6)
    assert fitted.residual_rms_m == pytest.approx([0.0, 0.0], abs=1e-7)


def test_the_kink_at_the_edge_is_kept_where_the_filter_smears_it():
    t, com, grid, a, truth = _kinked_jump(noise_m=0.004, seed=7)
    edge = int(np.searchsorted(t, 0.2))
    fitted = fit_integration_constants(t, com, grid, a)
    filtered = com_velocity(butter_lowpass(com, 200.0, cutoff_hz=12.0), 200.0)
    # 4 mm of noise on 61 frames over 0.3 s: the slope to σ/√(Σ(t − t̄)²) ≈ 0.006 m/s.
    assert np.abs(fitted.velocity_mps - truth).max() < 0.03
    assert np.hypot(*(filtered[edge] - truth[edge])) > 0.05
    # The residual is the noise.
    assert fitted.residual_rms_m == pytest.approx([0.004, 0.004], rel=0.3)


def test_fewer_than_three_frames_in_the_window_are_refused():
    t, com, grid, a, _ = _kinked_jump()
    with pytest.raises(ValueError, match="at least 3 film frames"):
        fit_integration_constants(t[:2] - 1.0, com[:2], grid, a)


def test_without_the_force_log_over_the_takeoff_the_film_is_differentiated():
    # The log ends before the edge; the film marks give the take-off, the offset the sync.
    session = make_session(noise_m=0.001, seed=2)
    session = with_film(session, takeoff_start_frame=20, takeoff_end_frame=60)
    cut = session.force.time_s < 0.05 + 0.25
    session = with_force(session, time_s=session.force.time_s[cut],
                         normal_n=session.force.normal_n[cut],
                         tangential_n=session.force.tangential_n[cut],
                         valid=session.force.valid[cut])
    fit = fit_session(session)
    assert fit.sources["com_velocity_mps"] == ("the low-passed film differentiated (the force "
                                               "log does not cover the take-off)")
    # kinematics.com_m is the low-passed centre of mass.
    np.testing.assert_array_equal(fit.kinematics.com_velocity_mps,
                                  com_velocity(fit.kinematics.com_m, session.film.fps))


def test_the_initial_velocity_is_the_fitted_trajectorys_at_takeoff_start():
    session = make_session(noise_m=0.002, seed=5)
    fit = fit_session(session)
    assert fit.problem.initial_velocity_mps == pytest.approx([18.0, 0.0], abs=0.01)
    assert "plate's force" in fit.sources["initial_velocity_mps"]
    explicit = fit_session(dataclasses.replace(session, optimize=dataclasses.replace(
        session.optimize, initial_velocity_mps=(18.76, 0.0))))
    assert explicit.problem.initial_velocity_mps == pytest.approx([18.76, 0.0])
    end = np.flatnonzero(fit.kinematics.time_s <= fit.takeoff_end_s)[-1]
    assert fit.kinematics.com_velocity_mps[end] == pytest.approx(
        true_com_velocity(fit.kinematics.time_s)[end], abs=0.01)


def test_forces_that_do_not_explain_the_film_are_refused(caplog):
    # The athlete's mass a quarter too high: F/m misses the rise by 5 m/s^2.
    session = make_session(noise_m=0.002, seed=5)
    heavy = dataclasses.replace(session, athlete=dataclasses.replace(
        session.athlete, body_mass_kg=session.athlete.body_mass_kg * 1.25))
    fit = fit_session(heavy)
    assert fit.sources["com_velocity_mps"].startswith(
        "the low-passed film differentiated (the plate's forces do not explain the filmed "
        "centre of mass: residual RMS")
    assert "check the sync, the masses and the plate's calibration" in caplog.text
    np.testing.assert_array_equal(fit.kinematics.com_velocity_mps,
                                  com_velocity(fit.kinematics.com_m, session.film.fps))


def test_film_marks_before_the_plate_loads_start_the_forces_at_the_loading():
    # Marked 4 frames (20 ms) before the plate loads at 0.1 s: no free fall in between.
    session = with_film(make_session(), takeoff_start_frame=16, takeoff_end_frame=60)
    fit = fit_session(session)
    assert fit.takeoff_start_s == pytest.approx(0.08)
    assert fit.sources["com_velocity_mps"].startswith("0.1000 to 0.4000 s")
    t = fit.kinematics.time_s
    loaded = (t > 0.1) & (t <= 0.3)  # the plate crosses its threshold just after 0.1 s
    error = np.abs(fit.kinematics.com_velocity_mps - true_com_velocity(t))
    assert error[loaded].max() < 0.01
    # v0 at the marked start, before the forces' window: the film differentiated there.
    assert fit.problem.initial_velocity_mps == pytest.approx([18.0, 0.0], abs=0.02)
