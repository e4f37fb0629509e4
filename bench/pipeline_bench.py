"""Benchmarks of the whole pipeline: one ``skijump run``, batches, memory over many sessions.

Run from the repository root::

    python bench/pipeline_bench.py                       # the sizes of the issue
    python bench/pipeline_bench.py --sessions 20 --memory-sessions 60 --repeat 3

1. ``skijump run`` on the bundled sample as a whole process (interpreter start,
   imports, ingest, fit, optimize, replay file, results), beside
   ``python -c "import skijump"`` and ``skijump --help``: the median of
   ``--repeat`` runs.
2. A batch of ``--sessions`` copies of the sample with 1 and 2 local workers and
   through a local Dask cluster (2 worker processes, 1 thread each), from an
   empty output folder each time: wall time and speed-up over 1 worker.
3. The machine's own ceiling for that speed-up, without the batch: ``--sessions
   // 10`` sessions run back to back (read, fit, optimize, recording, still) in
   one process and in each of two processes at once, with and without the film
   in the recording. Twice the one-process time over the two-process time is the
   most any 2-worker batch can reach here.
4. Peak memory over ``--memory-sessions`` sessions (2 workers, by default with a
   coarse grid solver so that many sessions pass quickly): the resident
   memory of the batch process and its workers, sampled as sessions finish, at
   the first, middle and last tenth of the batch. Flat means no growth per session.

The copies are hard links of the sample's files (the pipeline never writes into
a session) with their own ``session_id``. Timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import psutil

REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "skijump.pipeline.cli"]


def _median_seconds(command: list[str], repeat: int, **kwargs) -> float:
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, **kwargs)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


#: ``--solver``: what is appended to each copy's ``[optimize]`` (the sample's last table).
SOLVERS = {"sample": "", "grid5": '\nmethod = "grid"\ngrid_step_deg = 5.0\n'}


def make_copies(sample: Path, root: Path, count: int, solver: str = "sample") -> Path:
    """``count`` sessions under ``root``, hard links of ``sample`` with their own ids."""
    text = (sample / "session.toml").read_text(encoding="utf-8").rstrip("\n") + "\n"
    text += SOLVERS[solver]
    for i in range(count):
        folder = root / f"bench-{i:04d}"
        for source in sample.rglob("*"):
            target = folder / source.relative_to(sample)
            if source.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            if source.name == "session.toml":
                body = re.sub(r'(?m)^session_id\s*=.*$', f'session_id = "{folder.name}"', text)
                target.write_text(body, encoding="utf-8")
            else:
                try:
                    os.link(source, target)
                except OSError:
                    shutil.copy2(source, target)
    return root


def bench_run(sample: Path, repeat: int, work: Path) -> dict[str, float]:
    return {
        "python -c 'import skijump' [s]": _median_seconds(
            [sys.executable, "-c", "import skijump"], repeat),
        "skijump --help [s]": _median_seconds([*CLI, "--help"], repeat),
        "skijump run SAMPLE [s]": _median_seconds(
            [*CLI, "run", str(sample), "--out", str(work / "run")], repeat),
    }


def _batch_seconds(root: Path, out: Path, extra: list[str]) -> float:
    shutil.rmtree(out, ignore_errors=True)
    started = time.perf_counter()
    done = subprocess.run([*CLI, "batch", str(root), "--out", str(out), *extra],
                          stdout=subprocess.PIPE, text=True)
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"batch {extra} failed: {done.stdout}")
    return seconds


def bench_batch(root: Path, work: Path) -> dict[str, float]:
    from distributed import LocalCluster

    one = _batch_seconds(root, work / "w1", ["--workers", "1"])
    two = _batch_seconds(root, work / "w2", ["--workers", "2"])
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        dask = _batch_seconds(root, work / "dask", ["--scheduler", cluster.scheduler_address])
    return {"1 worker [s]": one, "2 workers [s]": two, "dask, 2 workers [s]": dask,
            "speed-up 2 workers / 1": one / two, "speed-up dask / 1": one / dask}


def _stage_loop(sample: Path, count: int, film: bool, results: Any) -> None:
    """``count`` sessions through the stages in this process; puts seconds a session."""
    import tempfile as _tempfile

    from skijump import fit, ingest, optimize, viz
    from skijump.viz import recording

    if not film:
        recording.jpeg_frames = lambda *args, **kwargs: iter(())
    out = Path(_tempfile.mkdtemp(prefix="skijump-ceiling-"))

    def one(i: int) -> None:
        session = ingest.read_session(sample)
        fitted = fit.fit_session(session)
        solution = optimize.solve(fitted.problem)
        viz.write_recording(out / f"{i}.rrd", session, fitted, solution)
        viz.write_posture_png(out / f"{i}.png", session, fitted, solution)

    one(-1)  # imports and first-call costs, not timed
    started = time.perf_counter()
    for i in range(count):
        one(i)
    results.put((time.perf_counter() - started) / count)
    shutil.rmtree(out)


def bench_ceiling(sample: Path, count: int) -> dict[str, float]:
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    found: dict[str, float] = {}
    for film in (True, False):
        per_session = {}
        for processes in (1, 2):
            results = context.Queue()
            workers = [context.Process(target=_stage_loop, args=(sample, count, film, results))
                       for _ in range(processes)]
            for w in workers:
                w.start()
            per_session[processes] = statistics.mean(results.get() for _ in workers)
            for w in workers:
                w.join()
        label = "with the film" if film else "without the film"
        found[f"{label}: 1 process [s a session]"] = per_session[1]
        found[f"{label}: each of 2 processes [s a session]"] = per_session[2]
        found[f"{label}: ceiling 2 x t1 / t2"] = 2 * per_session[1] / per_session[2]
    return found


def _tree_rss_mb() -> float:
    me = psutil.Process()
    total = 0
    for proc in [me, *me.children(recursive=True)]:
        try:
            total += proc.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    return total / 2**20


def bench_memory(root: Path, work: Path, count: int) -> dict[str, float]:
    from skijump.pipeline.batch import run_batch

    samples: list[float] = []
    run_batch(root, work / "memory", workers=2, on_outcome=lambda _: samples.append(
        _tree_rss_mb()))
    tenth = max(1, count // 10)
    return {"RSS, first tenth [MiB]": max(samples[:tenth]),
            "RSS, middle tenth [MiB]": max(samples[count // 2 - tenth // 2:][:tenth]),
            "RSS, last tenth [MiB]": max(samples[-tenth:])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sample", type=Path, default=REPO / "sample_data" / "li-baoquan-k45")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--sessions", type=int, default=200)
    parser.add_argument("--memory-sessions", type=int, default=1000)
    parser.add_argument("--solver", choices=SOLVERS, default="sample",
                        help="the batch's solver: the sample's own (certified) or a coarse "
                             "grid, to measure the pipeline's overhead (default: %(default)s)")
    parser.add_argument("--memory-solver", choices=SOLVERS, default="grid5")
    parser.add_argument("--skip", nargs="*", default=(),
                        choices=("run", "batch", "ceiling", "memory"))
    args = parser.parse_args()
    results: dict[str, object] = {"sizes": {"repeat": args.repeat, "sessions": args.sessions,
                                            "memory_sessions": args.memory_sessions,
                                            "solver": args.solver,
                                            "memory_solver": args.memory_solver},
                                  "cores": len(os.sched_getaffinity(0))}
    with tempfile.TemporaryDirectory(prefix="skijump-bench-") as tmp:
        work = Path(tmp)
        if "run" not in args.skip:
            results["run"] = bench_run(args.sample, args.repeat, work)
            print(json.dumps(results["run"], indent=2), flush=True)
        if "batch" not in args.skip:
            root = make_copies(args.sample, work / "batch-sessions", args.sessions, args.solver)
            results["batch"] = bench_batch(root, work)
            print(json.dumps(results["batch"], indent=2), flush=True)
        if "ceiling" not in args.skip:
            results["ceiling"] = bench_ceiling(args.sample, max(2, args.sessions // 10))
            print(json.dumps(results["ceiling"], indent=2), flush=True)
        if "memory" not in args.skip:
            root = make_copies(args.sample, work / "memory-sessions", args.memory_sessions,
                               args.memory_solver)
            results["memory"] = bench_memory(root, work, args.memory_sessions)
            print(json.dumps(results["memory"], indent=2), flush=True)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
