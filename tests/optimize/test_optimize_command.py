"""``skijump optimize`` end to end, through skijump.pipeline.cli.main."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from optimize_cases import PAPER_PROBLEM

from skijump.ingest import read_problem
from skijump.optimize.solve import MOMENTUM_MODELS
from skijump.optimize.stage import stage_box
from skijump.pipeline.cli import main
from skijump.pipeline.results import STAGES_COLUMNS


def test_optimize_writes_stages_and_summary(tmp_path, capsys):
    assert main(["optimize", str(PAPER_PROBLEM), "--out", str(tmp_path)]) == 0
    with (tmp_path / "stages.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert tuple(rows[0]) == STAGES_COLUMNS
    assert len(rows) == 10 and rows[0]["lift_drag_ratio"] == ""
    problem = read_problem(PAPER_PROBLEM)
    posture = np.radians([[float(r[k]) for k in ("ankle_deg", "knee_deg", "hip_deg",
                                                   "neck_deg")] for r in rows])
    for j in range(1, 10):
        lower, upper = stage_box(problem, j, posture[j - 1])
        assert np.all(posture[j] >= lower - 1e-12) and np.all(posture[j] <= upper + 1e-12)
        residual = (posture[j] - posture[j - 1]) @ MOMENTUM_MODELS[problem.angular_momentum](
            problem, posture[j - 1])
        assert abs(float(rows[j]["momentum_residual"])) <= 1e-9
        assert abs(residual) <= 1e-9  # also after the round trip through degrees in the file
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["session_id"] == "paper-example"
    assert summary["final_speed_mps"] == pytest.approx(float(rows[-1]["v_mps"]))
    assert summary["takeoff_angle_deg"] == pytest.approx(26.03, abs=0.01)
    assert summary["filmed_final_speed_mps"] is None
    assert summary["max_optimality_gap_mps"] <= 1e-6
    assert len(summary["input_hash"]) == 64
    assert "v = 20.597 m/s at 26.03 deg" in capsys.readouterr().out


def test_compare_paper_prints_table1_and_the_replay(tmp_path, capsys):
    assert main(["optimize", str(PAPER_PROBLEM), "--out", str(tmp_path),
                 "--compare-paper"]) == 0
    out = capsys.readouterr().out
    assert "beside the paper's Table 1" in out
    assert " 9  0.120 |  90.060 179.260" in out  # ours
    assert "90.062 179.263 145.405 169.010  18.496  6.967  19.765" in out  # the paper's
    assert " 9 |   18.506   18.496  +0.010 |    8.761    6.967  +1.794" in out  # the replay


def test_a_bad_problem_exits_1_with_one_line(tmp_path, capsys):
    bad = tmp_path / "problem.toml"
    bad.write_text(PAPER_PROBLEM.read_text().replace('method = "certified"',
                                                     'method = "newton"'))
    assert main(["optimize", str(bad), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("skijump optimize: error: ")
    assert "optimize.method: expected one of 'certified', 'grid', found string 'newton'" in err
    assert not (tmp_path / "out").exists()


def test_an_infeasible_literal_box_exits_1_naming_the_stage(tmp_path, capsys):
    text = PAPER_PROBLEM.read_text().replace('stage_box = "envelope"', 'stage_box = "literal"')
    text = text.replace("hip = 146.4, neck = 169.0", "hip = 150.0, neck = 169.0")
    bad = tmp_path / "problem.toml"
    bad.write_text(text)
    assert main(["optimize", str(bad), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "stage 9: no posture in the stage box meets the momentum constraint" in err
