"""K per stage from a wind-tunnel table."""

from pathlib import Path

import numpy as np
import pytest

from skijump.core.records import LiftDragTable
from skijump.fit.aero import interpolate_lift_drag


def _table(posture, k):
    return LiftDragTable(Path("wind_tunnel.csv"), np.radians(posture), np.asarray(k))


def test_a_plane_in_two_varying_angles_is_interpolated_exactly():
    knee, hip = np.meshgrid([80.0, 130.0, 180.0], [40.0, 100.0, 150.0])
    posture = np.stack([np.full(9, 85.0), knee.ravel(), hip.ravel(), np.full(9, 120.0)], -1)
    k = 0.001 * posture[:, 1] + 0.002 * posture[:, 2]
    query = np.array([[85.0, 100.0, 60.0, 120.0], [85.0, 170.0, 145.0, 120.0]])
    got = interpolate_lift_drag(_table(posture, k), np.radians(query))
    assert got == pytest.approx(0.001 * query[:, 1] + 0.002 * query[:, 2])


def test_outside_the_table_the_nearest_posture_is_used():
    knee, hip = np.meshgrid([80.0, 180.0], [40.0, 150.0])
    posture = np.stack([np.full(4, 85.0), knee.ravel(), hip.ravel(), np.full(4, 120.0)], -1)
    k = np.array([0.1, 0.2, 0.3, 0.4])
    got = interpolate_lift_drag(_table(posture, k), np.radians([[85.0, 185.0, 160.0, 120.0]]))
    assert got == pytest.approx([0.4])


def test_one_varying_angle_and_a_single_row():
    posture = [[85.0, 80.0, 40.0, 120.0], [85.0, 180.0, 40.0, 120.0]]
    got = interpolate_lift_drag(_table(posture, [0.1, 0.3]),
                                np.radians([[85.0, 130.0, 40.0, 120.0], [0, 200.0, 0, 0]]))
    assert got == pytest.approx([0.2, 0.3])
    single = interpolate_lift_drag(_table([[85.0, 80.0, 40.0, 120.0]], [0.25]), np.zeros((3, 4)))
    assert single == pytest.approx([0.25] * 3)


def test_postures_that_do_not_span_their_space_fall_back_to_nearest():
    # Knee and hip vary together along a line: no 2-D triangulation exists.
    posture = [[85.0, 80.0 + d, 40.0 + d, 120.0] for d in (0.0, 50.0, 100.0)]
    got = interpolate_lift_drag(_table(posture, [0.1, 0.2, 0.3]),
                                np.radians([[85.0, 128.0, 88.0, 120.0]]))
    assert got == pytest.approx([0.2])
