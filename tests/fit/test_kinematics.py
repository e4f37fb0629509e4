"""Filmed kinematics: centres of mass, velocity, film lengths, force resampling."""

import numpy as np
import pytest
from fit_synthetic import SEGMENTS, landmarks, posture_at

from skijump.core.body import LANDMARKS, segment_com_positions, system_com
from skijump.fit.kinematics import (
    arm_offsets,
    com_velocity,
    posture_over_time,
    resample_to_film,
    rigid_chain,
    segment_com_from_landmarks,
    segment_lengths,
    ski_com_offset,
)

TIME = np.arange(60) / 200.0


def _points():
    posture = posture_at(TIME, start_s=0.05, duration_s=0.2)
    ankle = np.stack([18.0 * TIME, np.full_like(TIME, 0.1)], axis=-1)
    return posture, ankle, landmarks(posture, ankle)


def test_centres_from_landmarks_match_the_body_model():
    posture, ankle, points = _points()
    from_points = segment_com_from_landmarks(points, SEGMENTS)
    from_model = segment_com_positions(posture, SEGMENTS, ankle_m=ankle)
    np.testing.assert_allclose(from_points, from_model, atol=1e-12)


def test_angles_film_lengths_and_arm_offsets_come_back():
    posture, _, points = _points()
    np.testing.assert_allclose(posture_over_time(points), posture, atol=1e-12)
    np.testing.assert_allclose(segment_lengths(points)[1:], SEGMENTS.length_m[1:], atol=1e-12)
    assert segment_lengths(points)[0] == pytest.approx(2.1)  # ski tail to tip
    np.testing.assert_allclose(arm_offsets(points), SEGMENTS.arm_offset_rad, atol=1e-12)


def test_ski_centre_is_mass_weighted_between_ski_middle_and_ankle():
    _, _, points = _points()
    # The ski's middle is 0.15 m ahead of and 0.08 m below the ankle (fit_synthetic).
    offset = ski_com_offset(points, ski_mass_kg=10.0, feet_mass_kg=2.0)
    assert offset == pytest.approx(10.0 / 12.0 * np.array([0.15, -0.08]))


def test_velocity_of_a_quadratic_trajectory_is_exact():
    # numpy.gradient is exact for a quadratic, ends included (edge_order=2).
    com = np.stack([18.0 * TIME - 2.0 * TIME**2, 0.5 + 3.0 * TIME**2], axis=-1)
    v = com_velocity(com, 200.0)
    np.testing.assert_allclose(v, np.stack([18.0 - 4.0 * TIME, 6.0 * TIME], axis=-1),
                               atol=1e-10)


def test_whole_body_centre_moves_with_the_sliding_jumper():
    _, _, points = _points()
    com = system_com(segment_com_from_landmarks(points, SEGMENTS), SEGMENTS.mass_kg)
    v = com_velocity(com, 200.0)
    # Before the take-off (still posture) the centre moves with the ankle.
    assert v[:8] == pytest.approx(np.tile([18.0, 0.0], (8, 1)), abs=1e-9)


def test_resampling_averages_the_frame_and_skips_invalid_samples():
    t = np.arange(0.0, 0.1, 0.001)
    f = 1000.0 * t  # a ramp: the frame mean is the value at the frame's centre
    valid = np.ones_like(t, dtype=bool)
    out = resample_to_film(t, f, valid, [0.02, 0.05, 0.5], frame_s=0.005)
    assert out[:2] == pytest.approx([20.0, 50.0], abs=1e-9)
    assert np.isnan(out[2])  # outside the log
    valid[(t > 0.047) & (t < 0.053)] = False
    assert np.isnan(resample_to_film(t, f, valid, [0.05], frame_s=0.005)[0])


def test_the_rigid_chain_leaves_an_exact_chain_as_it_is():
    _, _, points = _points()
    np.testing.assert_allclose(rigid_chain(points, SEGMENTS.length_m[1:5]), points, atol=1e-12)


def test_the_rigid_chain_keeps_its_lengths_and_reduces_the_angle_noise():
    # The paper's take-off: the knee 81 -> 132 degrees, bent throughout.
    posture = posture_at(TIME, start_s=0.05, duration_s=0.2,
                         thetat_deg=np.array([92.0, 132.0, 99.0, 112.0]))
    points = landmarks(posture, np.stack([18.0 * TIME, np.full_like(TIME, 0.1)], axis=-1))
    noisy = points + np.random.default_rng(11).normal(0.0, 0.009, points.shape)  # 0.8 px
    chained = rigid_chain(noisy, SEGMENTS.length_m[1:5])
    np.testing.assert_allclose(segment_lengths(chained)[1:5], SEGMENTS.length_m[1:5],
                               atol=1e-9)
    # Only the chain moves: skis and arms are as measured.
    for name in ("ski_tip", "ski_tail", "elbow", "wrist"):
        k = LANDMARKS.index(name)
        np.testing.assert_array_equal(chained[:, k], noisy[:, k])

    def rms(p):
        return np.sqrt(np.mean((posture_over_time(p) - posture) ** 2))

    # Frame by frame 12-20 % less angle noise over five seeds (the hip most).
    assert rms(chained) < 0.9 * rms(noisy)
