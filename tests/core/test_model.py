"""The formulas fit and optimize share: the motion law (3.8)/(3.12) and the frontal area (3.5)."""

import numpy as np
import pytest

from skijump.core.model import frontal_area, motion_fraction, posture_at

AREAS = np.array([0.08, 0.13, 0.32, 0.04])


def test_stage_fractions_of_the_motion_law_match_model_md():
    # MODEL.md: after j of 9 stages 0.0088, 0.0655, 0.1955, 0.3900, 0.6100, ...
    s = motion_fraction(np.arange(1, 10) / 9, 1.0)
    assert s == pytest.approx([0.0088, 0.0655, 0.1955, 0.3900, 0.6100, 0.8045, 0.9345,
                               0.9912, 1.0], abs=5e-5)


def test_the_motion_law_is_half_way_at_half_time():
    p = posture_at(np.array([0.5, 1.0]), [0.0, 1.0, 2.0, 3.0], [1.0, 2.0, 1.0, 3.0], 1.0)
    np.testing.assert_allclose(p, [[0.5, 1.5, 1.5, 3.0], [1.0, 2.0, 1.0, 3.0]], atol=1e-15)


def test_an_upright_jumper_shows_every_segment_whole():
    # θ2 = 90°, straight knee, hip and neck: every segment stands perpendicular to the table.
    assert frontal_area(np.radians([90.0, 180.0, 180.0, 180.0]), AREAS) == \
        pytest.approx(AREAS.sum())


def test_frontal_area_is_the_printed_eq_3_5():
    t2, t3, t4, t5 = np.radians([80.57, 81.17, 37.68, 98.84])
    printed = (0.08 * np.sin(t2) + 0.13 * np.sin(t3 - t2) + 0.32 * np.sin(t4 - t3 + t2)
               + 0.04 * np.sin(t5 - t4 + t3 - t2))
    assert frontal_area(np.array([t2, t3, t4, t5]), AREAS) == pytest.approx(printed)
