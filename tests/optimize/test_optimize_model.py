"""Hand-checkable tests of every formula in skijump.optimize.model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skijump.core.body import SegmentParameters, segment_com_positions
from skijump.core.records import ForceCoefficients
from skijump.optimize.model import (
    exact_momentum_coefficients,
    frontal_area,
    frontal_area_gradient,
    momentum_residual,
    motion_fraction,
    normal_force,
    normal_force_gradient,
    paper_momentum_coefficients,
    posture_at,
    stage_velocity,
)

PAPER_INERTIA = np.array([0.075, 0.229, 0.997, 0.016, 0.027, 0.042])
PAPER_AREA = np.array([0.08, 0.13, 0.32, 0.04])
GF = 9.8e-3  # newtons per gram-force with g = 9.8
PAPER_FORCE = ForceCoefficients.from_array(
    np.array([87718.58, -18677.67, 41601.79, 144303.73, -125597.99, 93827.44]) * GF)


def test_motion_fraction_reaches_the_published_fractions():
    # MODEL.md: after j of 9 stages, 0.0088, 0.0655, 0.1955, 0.3900, 0.6100, ...
    s = motion_fraction(np.arange(1, 10) * 0.2 / 9, 0.2)
    np.testing.assert_allclose(
        s, [0.0088, 0.0655, 0.1955, 0.3900, 0.6100, 0.8045, 0.9345, 0.9912, 1.0], atol=5e-5)
    assert motion_fraction(0.0, 0.2) == 0.0


def test_posture_at_starts_at_initial_and_ends_at_final():
    start, end = np.radians([80, 81, 37, 98]), np.radians([90, 179, 146, 169])
    path = posture_at([0.0, 0.1, 0.2], start, end, 0.2)
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[2], end)
    np.testing.assert_allclose(path[1], (start + end) / 2)  # s(T/2) = 1/2 by symmetry


def test_frontal_area_upright_is_the_sum_and_crouched_is_by_hand():
    upright = np.radians([90.0, 180.0, 180.0, 180.0])  # every segment vertical
    assert frontal_area(upright, PAPER_AREA) == pytest.approx(PAPER_AREA.sum())
    # shank 60°, thigh back at 180+60-90 = 150°, trunk 60-90+90 = 60°, head 60-90 = ... by (3.5):
    theta = np.radians([60.0, 90.0, 90.0, 120.0])
    by_hand = (0.08 * np.sin(np.radians(60)) + 0.13 * np.sin(np.radians(30))
               + 0.32 * np.sin(np.radians(60)) + 0.04 * np.sin(np.radians(120 - 90 + 90 - 60)))
    assert frontal_area(theta, PAPER_AREA) == pytest.approx(by_hand)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.5, 3.0), min_size=4, max_size=4))
def test_frontal_area_gradient_matches_finite_differences(angles):
    theta = np.array(angles)
    eps = 1e-6
    numeric = [(frontal_area(theta + eps * e, PAPER_AREA)
                - frontal_area(theta - eps * e, PAPER_AREA)) / (2 * eps) for e in np.eye(4)]
    np.testing.assert_allclose(frontal_area_gradient(theta, PAPER_AREA), numeric, atol=1e-8)


def test_normal_force_at_table1_stage8_is_5200_newtons():
    # MODEL.md, "Units": 530,630 gf = 5,200 N at θ3 = 179.176°, θ4 = 145.405°
    force = normal_force(np.radians(179.176), np.radians(145.405), PAPER_FORCE)
    assert force / GF == pytest.approx(530_630, abs=5)
    assert force == pytest.approx(5200.2, abs=0.1)


def test_normal_force_of_a_pure_quadratic_and_its_gradient():
    coeffs = ForceCoefficients(a=1.0, b=2.0, c=3.0, e=4.0, f=5.0, h=6.0)
    assert normal_force(1.0, 2.0, coeffs) == pytest.approx(1 + 2 + 12 + 8 + 10 + 6)
    np.testing.assert_allclose(normal_force_gradient(1.0, 2.0, coeffs),
                               [2 + 2 + 10, 12 + 4 + 5])


def test_stage_velocity_by_hand():
    # m = 72, Δt = 0.2/9, ρ = 1.225, A = 0.3, F = 1000, K = 0.5, μ = 0.1, g = 9.8, v0 = (18, 1)
    dt = 0.2 / 9
    drag = 1.225 * 18**2 * 0.3 / (2 * 72)
    v = stage_velocity([18.0, 1.0], 0.3, 1000.0, 0.5, stage_duration_s=dt, total_mass_kg=72,
                       air_density_kgpm3=1.225, friction_coefficient=0.1, gravity_mps2=9.8)
    assert v[0] == pytest.approx(18 - (drag + 0.1 * 1000 / 72) * dt)
    assert v[1] == pytest.approx(1 + (1000 / 72 + 0.5 * drag - 9.8) * dt)


def test_stage_velocity_on_an_inclined_table_resolves_gravity():
    # nothing but gravity: 30° table, g = 10 → +5 along, −8.66 perpendicular, per second
    v = stage_velocity([0.0, 0.0], 0.0, 0.0, 0.0, stage_duration_s=1.0, total_mass_kg=1.0,
                       air_density_kgpm3=1.2, friction_coefficient=0.0, gravity_mps2=10.0,
                       table_inclination_rad=np.radians(30))
    np.testing.assert_allclose(v, [5.0, -10 * np.cos(np.radians(30))])


def test_paper_momentum_coefficients_are_the_inertia_sums_with_i5():
    w = paper_momentum_coefficients(PAPER_INERTIA)
    np.testing.assert_allclose(w, [1.386, -1.311, 1.082, -0.016])


def test_momentum_residual_is_the_dot_product():
    assert momentum_residual([1.0, 2.0, 3.0, 4.0], [1.0, 1.0, 1.0, 1.0],
                             [0.0, 0.0, 0.0, 0.0]) == pytest.approx(10.0)


def _segments(mass):
    return SegmentParameters(
        mass_kg=mass, length_m=[0.0, 0.42, 0.42, 0.49, 0.31, 0.32, 0.25],
        com_fraction=[0.0, 0.56, 0.59, 0.55, 0.6, 0.58, 0.68],
        inertia_kgm2=np.concatenate([[0.0], PAPER_INERTIA]), ski_com_m=[0.0, -0.07])


def test_exact_momentum_without_masses_is_the_paper_constraint():
    h = exact_momentum_coefficients(np.radians([80, 90, 60, 100]), _segments(np.zeros(7)),
                                    PAPER_INERTIA)
    np.testing.assert_allclose(h, paper_momentum_coefficients(PAPER_INERTIA))


def test_exact_momentum_of_two_point_masses_by_hand():
    # only the ankle turns (θ2): two 1-kg points, the skis' at the ankle and the shank's
    # 0.5 m up the shank. About their midpoint each is 0.25 m away: H = 2·1·0.25²·θ̇2.
    seg = SegmentParameters(mass_kg=[1.0, 1.0, 0, 0, 0, 0, 0], length_m=[0, 1.0, 1, 1, 1, 1, 1],
                            com_fraction=[0, 0.5, 0, 0, 0, 0, 0], inertia_kgm2=np.zeros(7))
    h = exact_momentum_coefficients(np.radians([70, 90, 60, 100]), seg, np.zeros(6))
    assert h[0] == pytest.approx(2 * 0.25**2)
    np.testing.assert_allclose(h[1:], 0.0, atol=1e-15)


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(0.5, 3.0), min_size=4, max_size=4),
       st.lists(st.floats(-5.0, 5.0), min_size=4, max_size=4))
def test_exact_momentum_matches_finite_difference_angular_momentum(angles, rates):
    mass = np.array([11.7, 5.4, 17.6, 27.0, 4.3, 3.4, 2.8])
    seg = _segments(mass)
    theta, rate = np.array(angles), np.array(rates)
    eps = 1e-6
    rho = segment_com_positions(theta, seg)
    rho_dot = (segment_com_positions(theta + eps * rate, seg)
               - segment_com_positions(theta - eps * rate, seg)) / (2 * eps)
    c, c_dot = mass @ rho / mass.sum(), mass @ rho_dot / mass.sum()
    rel, rel_dot = rho - c, rho_dot - c_dot
    omega = np.array([[1, 0, 0, 0], [1, -1, 0, 0], [1, -1, 1, 0], [1, -1, 1, -1],
                      [1, -1, 1, 0], [1, -1, 1, 0]]) @ rate
    angular = PAPER_INERTIA @ omega + mass @ (rel[:, 0] * rel_dot[:, 1] - rel[:, 1] * rel_dot[:, 0])
    h = exact_momentum_coefficients(theta, seg, PAPER_INERTIA)
    assert h @ rate == pytest.approx(angular, rel=1e-6, abs=1e-8)


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(0.0, 6.3), min_size=4, max_size=4))
def test_direction_matrix_is_the_body_models_segment_directions(angles):
    from skijump.core.body import segment_directions
    from skijump.optimize.model import SEGMENT_DIRECTION_MATRIX, SEGMENT_DIRECTION_OFFSET

    theta = np.array(angles)
    np.testing.assert_allclose(theta @ SEGMENT_DIRECTION_MATRIX.T + SEGMENT_DIRECTION_OFFSET,
                               segment_directions(theta)[:4], atol=1e-12)
