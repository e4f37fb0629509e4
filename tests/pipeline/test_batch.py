"""The batch's machinery on stand-in stages: isolation, incremental runs, kill -9, Dask."""

import csv
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pipeline_fakes
import pytest

from skijump.pipeline.batch import BATCH_COLUMNS, find_sessions, run_batch
from skijump.pipeline.session import Status

HERE = Path(__file__).parent


def _sessions(root, count=20, broken=(3, 9, 14)):
    for i in range(count):
        pipeline_fakes.make_session(root, f"jump-{i:02d}", broken=i in broken)
    return root


def _table(path, *, drop=("seconds",)):
    """batch.csv as rows of dicts, without the columns that differ between equal runs."""
    with path.open() as stream:
        reader = csv.DictReader(stream)
        assert tuple(reader.fieldnames) == BATCH_COLUMNS
        return [{k: v for k, v in row.items() if k not in drop} for row in reader]


def _batch(root, out, **kwargs):
    return run_batch(root, out, task=pipeline_fakes.fake_task, **kwargs)


@pytest.fixture(scope="module")
def season(tmp_path_factory):
    return _sessions(tmp_path_factory.mktemp("season"))


def test_finds_session_folders_not_inside_sessions_hidden_or_out(tmp_path):
    for name in ("a", "b/c", "b/c/nested", ".hidden/d", "out/e"):
        (tmp_path / name).mkdir(parents=True)
        (tmp_path / name / "session.toml").write_text("")
    (tmp_path / "empty").mkdir()
    assert find_sessions(tmp_path, exclude=[tmp_path / "out"]) == [tmp_path / "a",
                                                                    tmp_path / "b" / "c"]


def test_twenty_sessions_three_broken_then_incremental(season, tmp_path):
    out = tmp_path / "out"
    report = _batch(season, out, workers=2)
    assert (report.count(Status.OK), report.count(Status.FAILED)) == (17, 3)
    rows = _table(out / "batch.csv")
    assert [r["session_id"] for r in rows] == sorted(r["session_id"] for r in rows)
    failed = {r["session_id"]: r["error"] for r in rows if r["status"] == "failed"}
    assert sorted(failed) == ["jump-03", "jump-09", "jump-14"]
    assert all("athlete.body_mass_kg: expected a number >= 20, found 5" in e
               for e in failed.values())
    assert all(r["input_hash"].startswith("sha256:") for r in rows)
    assert all(float(r["final_speed_mps"]) > 18 for r in rows if r["status"] == "ok")
    assert not (out / ".skijump-batch.journal").exists()

    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    again = _batch(season, out, workers=2)
    assert (again.count(Status.SKIPPED), again.count(Status.FAILED)) == (17, 3)
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")} == stamps
    second = _table(out / "batch.csv")
    assert [r["status"] for r in second] == ["skipped" if r["status"] == "ok" else "failed"
                                             for r in rows]
    assert [r["final_speed_mps"] for r in second] == [r["final_speed_mps"] for r in rows]

    forced = _batch(season, out, workers=1, force=True)
    assert forced.count(Status.OK) == 17


def test_duplicate_session_ids_fail_instead_of_overwriting(tmp_path):
    pipeline_fakes.make_session(tmp_path / "root" / "a", "same")
    pipeline_fakes.make_session(tmp_path / "root" / "b", "same")
    report = _batch(tmp_path / "root", tmp_path / "out", workers=1)
    assert [o.status for o in report.outcomes] == [Status.OK, Status.FAILED]
    assert "'same' is also the id of" in report.failed[0].error


KILLABLE = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[3])
    import pipeline_fakes
    from skijump.pipeline.batch import run_batch
    run_batch(sys.argv[1], sys.argv[2], workers=2, task=pipeline_fakes.fake_task)
""")


def test_killed_half_way_and_restarted_ends_like_an_uninterrupted_run(season, tmp_path):
    out = tmp_path / "killed"
    env = os.environ | {"SKIJUMP_FAKE_SECONDS": "0.4"}
    proc = subprocess.Popen([sys.executable, "-c", KILLABLE, str(season), str(out), str(HERE)],
                            env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list(out.glob("*/summary.json"))) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the batch and its workers, as the OOM killer does
        proc.wait()
    finished = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    assert 5 <= len(finished) < 17
    assert not (out / "batch.csv").exists()
    for folder in out.iterdir():  # complete results under final names, at most temp folders
        if not folder.name.startswith("."):
            assert (folder / "summary.json").exists() and (folder / "stages.csv").exists()

    report = _batch(season, out, workers=2)
    assert report.resumed >= len(finished) - 2  # the last outcomes may have missed the journal
    assert not [p for p in out.iterdir() if ".partial-" in p.name or ".old-" in p.name]
    assert {name: (out / name / "summary.json").stat().st_mtime_ns
            for name in finished} == finished  # nothing finished was redone

    uninterrupted = tmp_path / "uninterrupted"
    _batch(season, uninterrupted, workers=2)
    assert _table(out / "batch.csv") == _table(uninterrupted / "batch.csv")


def test_a_dask_cluster_gives_the_same_results_as_local_workers(season, tmp_path):
    distributed = pytest.importorskip("distributed")
    local = tmp_path / "local"
    _batch(season, local, workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        report = _batch(season, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert (report.count(Status.OK), report.count(Status.FAILED)) == (17, 3)
    assert _table(tmp_path / "dask" / "batch.csv") == _table(local / "batch.csv")
    for summary in local.glob("*/summary.json"):
        for name in ("summary.json", "stages.csv", "kinematics.csv", "fit.json"):
            a, b = summary.parent / name, tmp_path / "dask" / summary.parent.name / name
            assert a.read_bytes() == b.read_bytes(), name


def test_an_unreachable_scheduler_is_reported(tmp_path, monkeypatch):
    from skijump.pipeline import batch
    from skijump.pipeline.batch import BatchError

    monkeypatch.setattr(batch, "SCHEDULER_TIMEOUT_S", 1.0)
    _sessions(tmp_path / "root", count=1, broken=())
    with pytest.raises(BatchError, match="could not connect to the Dask scheduler at "
                                         "tcp://127.0.0.1:9"):
        _batch(tmp_path / "root", tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    shutil.rmtree(tmp_path / "out")
