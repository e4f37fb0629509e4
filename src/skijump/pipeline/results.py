"""Writers for the optimisation's result files (OUTPUTS.md): ``stages.csv`` and the
``summary.json`` of ``skijump optimize``.

Every file is written whole or not at all (:mod:`skijump.core.atomic`).
Degrees appear here, at the file edge; numbers in full precision (``repr``).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from skijump import __version__
from skijump.core.atomic import write_text_atomic
from skijump.core.body import posture_to_degrees_dict
from skijump.core.records import StagedSolution, TakeoffProblem

__all__ = ["STAGES_COLUMNS", "write_stages_csv", "optimize_summary", "write_optimize_summary"]

#: ``stages.csv`` columns, in order (OUTPUTS.md).
STAGES_COLUMNS: tuple[str, ...] = (
    "stage", "time_s", "lift_drag_ratio", "ankle_deg", "knee_deg", "hip_deg", "neck_deg",
    "v1_mps", "v2_mps", "v_mps", "force_n", "momentum_residual",
)


def _cell(value: float) -> str:
    """A float in full precision; NaN (K of row 0) as an empty cell."""
    return "" if math.isnan(value) else repr(float(value))


def write_stages_csv(solution: StagedSolution, path: str | Path) -> None:
    """Write ``stages.csv``: one row per stage, row 0 the start (OUTPUTS.md).

    Parameters
    ----------
    solution
        The staged optimum.
    path
        Target file; written atomically.
    """
    degrees = np.degrees(solution.posture_rad)
    speed = solution.speed_mps
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(STAGES_COLUMNS)
    for j in range(solution.time_s.shape[0]):
        writer.writerow([
            j, _cell(solution.time_s[j]), _cell(solution.lift_drag_ratio[j]),
            *(_cell(d) for d in degrees[j]),
            _cell(solution.velocity_mps[j, 0]), _cell(solution.velocity_mps[j, 1]),
            _cell(speed[j]), _cell(solution.force_n[j]), _cell(solution.momentum_residual[j]),
        ])
    write_text_atomic(path, buffer.getvalue())


def _finite_or_none(value: float) -> float | None:
    return None if not math.isfinite(value) else float(value)


def optimize_summary(problem_id: str, problem: TakeoffProblem, solution: StagedSolution, *,
                     input_hash: str) -> dict[str, Any]:
    """The headline of an optimisation alone (OUTPUTS.md ``summary.json``).

    The ``filmed_*`` keys and ``speed_gain_mps`` are ``null``: a problem file
    has no film. The solver settings and the proof (largest optimality gap,
    largest momentum residual) are added so the result carries its own terms.
    """
    gaps = solution.optimality_gap_mps[1:]
    return {
        "session_id": problem_id,
        "final_speed_mps": float(solution.speed_mps[-1]),
        "takeoff_angle_deg": math.degrees(solution.takeoff_angle_rad),
        "final_posture_deg": posture_to_degrees_dict(solution.posture_rad[-1]),
        "filmed_final_speed_mps": None,
        "filmed_takeoff_angle_deg": None,
        "filmed_final_posture_deg": None,
        "speed_gain_mps": None,
        "software_version": __version__,
        "input_hash": input_hash,
        "method": solution.method.value,
        "stage_box": problem.stage_box.value,
        "angular_momentum": problem.angular_momentum.value,
        "stages": problem.stages,
        "max_optimality_gap_mps": _finite_or_none(float(np.max(gaps))) if gaps.size else 0.0,
        "max_abs_momentum_residual": float(np.max(np.abs(solution.momentum_residual))),
    }


def write_optimize_summary(path: str | Path, summary: dict[str, Any]) -> None:
    """Write a summary (from :func:`optimize_summary`) as JSON, atomically."""
    write_text_atomic(path, json.dumps(summary, indent=2, allow_nan=False) + "\n")
