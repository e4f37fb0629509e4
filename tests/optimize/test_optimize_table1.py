"""The paper's Table 1 (tests/data/table1.csv) against our forward model."""

from __future__ import annotations

import numpy as np
import pytest
from optimize_cases import TABLE1_CSV

from skijump.optimize.paper import (
    TABLE1_LIFT_DRAG,
    TABLE1_POSTURE_DEG,
    TABLE1_SPEED_MPS,
    TABLE1_VELOCITY_MPS,
    replay_velocity,
)


@pytest.fixture(scope="module")
def table1():
    rows = [line for line in TABLE1_CSV.read_text().splitlines() if not line.startswith("#")]
    assert rows[0].split(",")[:3] == ["stage", "K", "ankle_deg"]
    return np.array([[float(x) for x in row.split(",")] for row in rows[1:]])


def test_the_package_copy_of_table1_matches_the_test_transcription(table1):
    np.testing.assert_array_equal(table1[:, 0], np.arange(1, 10))
    np.testing.assert_array_equal(table1[:, 1], TABLE1_LIFT_DRAG)
    np.testing.assert_array_equal(table1[:, 2:6], TABLE1_POSTURE_DEG)
    np.testing.assert_array_equal(table1[:, 6:8], TABLE1_VELOCITY_MPS)
    np.testing.assert_array_equal(table1[:, 8], TABLE1_SPEED_MPS)


def test_replayed_table1_postures_give_its_v1_column(paper_problem, table1):
    # MODEL.md: with μ = 0, (3.3) gives Table 1's v1 within 0.01 m/s at every stage
    velocity = replay_velocity(paper_problem, np.radians(table1[:, 2:6]))
    assert paper_problem.friction_coefficient == 0.0
    np.testing.assert_allclose(velocity[1:, 0], table1[:, 6], atol=0.01)


def test_replayed_table1_postures_do_not_give_its_v2_column(paper_problem, table1):
    # MODEL.md: the replay ends at v2 = 8.76 m/s, not 6.967; the paper's stage-1 increment
    # is about a third of the replay's. Documented in docs/paper-example.md.
    velocity = replay_velocity(paper_problem, np.radians(table1[:, 2:6]))
    assert velocity[-1, 1] == pytest.approx(8.76, abs=0.01)
    assert table1[0, 7] / velocity[1, 1] == pytest.approx(0.33, abs=0.01)
    assert np.all(velocity[1:, 1] > table1[:, 7] + 0.3)


def test_table1_speed_column_is_the_norm_of_its_velocities(table1):
    np.testing.assert_allclose(np.hypot(table1[:, 6], table1[:, 7]), table1[:, 8], atol=1.5e-3)
