"""Benchmark of the uncertainty (docs/uncertainty.md) on a sample session.

Run from the repository root::

    python bench/uncertainty_bench.py [--session sample_data/li-baoquan-k45] [--draws 8]
                                      [--brute-draws 8] [--skip-run] [--staged 96]
                                      [--consistent-draws 16]
                                      [--staged-repeats 3] [--blas-threads N] [--brute-only]
                                      [--brute-hold-cutoff] [--brute-film-only]

It reports

- the wall and CPU time ``run_session`` adds with the default ``[uncertainty]`` (the
  consistent model's draws included) and with ``consistent_draws = 0`` beside the same run
  with ``draws = 0`` (each into a temporary folder, the runs interleaved);
- the consistent model's draws (``--consistent-draws``): each warm-started from the nominal
  (what a run does) beside from scratch (the multi-start), CPU time a draw, and how far
  apart their optima's speeds are;
- the staged certified solve of ``--staged`` drawn problems of the fitted session, all
  together (``skijump.optimize.batch.solve_many``, what a run does) beside one after
  another (``skijump.optimize.solve``) in the same process, wall and CPU time a draw (the
  best of ``--staged-repeats``, after an untimed warm-up), with the largest proved gap and
  how many stages were not proved to 1e-6 m/s; ``--blas-threads 1`` pins numpy's BLAS
  threads for the whole run (on this 2-core machine they add CPU time, not speed);
- the cost of one draw: ``run_uncertainty`` with only the sources that need no refit
  (segments, areas, K, the force fit's bootstrap, air density: one staged solve each),
  and with every source (the fit's refits included), divided by the draws made;
- the fast path against the brute force (``bench_brute``), every source drawn
  (``--brute-film-only``: the film's alone), ``--brute-draws`` base draws N: the N (D + 2)
  plain draws of the intervals, the ends of each interval and how far apart they are as a
  share of the brute force's width (the bar: within 10% at 2000 draws, N = 182 with nine
  sources). ``--brute-only`` runs this alone.

Timings are noisy on a shared machine; bench/README.md says where it ran and the load.
"""

from __future__ import annotations

import argparse
import functools
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from skijump import fit, ingest, optimize
from skijump.pipeline.session import run_session
from skijump.uncertainty import Source, run_uncertainty

FILM_SOURCES = (Source.DIGITISING, Source.CALIBRATION, Source.SYNC, Source.CALIBRATION_POINTS)


#: The run_session configurations timed side by side: name -> the [uncertainty] table added
#: (None: the session's own, i.e. the defaults).
RUN_CASES: dict[str, str | None] = {
    "default": None,
    "consistent_draws = 0": "consistent_draws = 0",
    "draws = 0": "draws = 0",
}


def _copy(session: Path, folder: Path, name: str, table: str | None) -> Path:
    target = folder / f"{session.name}-{name.replace(' ', '').replace('=', '-')}"
    shutil.copytree(session, target, ignore=shutil.ignore_patterns("truth.json"))
    if table is not None:
        toml = target / "session.toml"
        toml.write_text(toml.read_text(encoding="utf-8").rstrip("\n")
                        + f"\n\n[uncertainty]\n{table}\n", encoding="utf-8")
    return target


def bench_run(session: Path, repeats: int) -> None:
    """``run_session`` with the default ``[uncertainty]`` (the consistent draws included),
    with ``consistent_draws = 0`` (the staged draws alone) and with ``draws = 0``, the runs
    interleaved, wall and CPU time, the best of ``repeats`` each."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        paths = {name: _copy(session, folder, name, table) for name, table in RUN_CASES.items()}
        walls: dict[str, list[float]] = {name: [] for name in RUN_CASES}
        cpus: dict[str, list[float]] = {name: [] for name in RUN_CASES}
        run_session(paths["draws = 0"], folder / "out" / "warm-up", force=True)  # imports
        for _ in range(repeats):
            for name in reversed(RUN_CASES):
                started, cpu = time.perf_counter(), time.process_time()
                run_session(paths[name], folder / "out" / name, force=True)
                walls[name].append(time.perf_counter() - started)
                cpus[name].append(time.process_time() - cpu)
        wall = {k: min(v) for k, v in walls.items()}
        cpu = {k: min(v) for k, v in cpus.items()}
        print(f"run_session, best of {repeats}, load {os.getloadavg()[0]:.1f}: " + ", ".join(
            f"{name} {wall[name]:.2f} s wall ({cpu[name]:.2f} s CPU)" for name in RUN_CASES))
        for name in ("default", "consistent_draws = 0"):
            print(f"  {name} adds {wall[name] - wall['draws = 0']:.2f} s wall "
                  f"({cpu[name] - cpu['draws = 0']:.2f} s CPU) to draws = 0")


def bench_consistent_draws(session_dir: Path, count: int) -> None:
    """The consistent model's draws: each of the first ``count`` plain draws of the default
    design solved warm-started from the nominal (what a run does) and from scratch (the
    multi-start), CPU time a draw, and how far the warm-started optimum's speed is from the
    multi-start's (the draws that land on another local optimum)."""
    import numpy as np

    from skijump.uncertainty import analysis

    session = ingest.read_session(session_dir)
    fitted = fit.fit_session(session)
    solution = optimize.solve(fitted.problem)
    nominal = optimize.solve_consistent(fitted, solution)
    drawn: dict[str, Any] = {}
    keep = analysis._consistent_intervals

    def capture(consistent, fits, solved, *args, **kwargs):  # type: ignore[no-untyped-def]
        drawn.update(fits=fits, solved=solved)
        return keep(consistent, {}, solved, *args, **kwargs)

    analysis._consistent_intervals = capture  # type: ignore[assignment]
    try:
        run_uncertainty(session, fitted, solution, consistent=nominal, consistent_draws=count)
    finally:
        analysis._consistent_intervals = keep  # type: ignore[assignment]
    fits, solved = drawn["fits"], drawn["solved"]
    optimize.solve_consistent(fitted, solution, warm=nominal)  # the warm solver's build
    apart, warm_cpu, cold_cpu, fell_back = [], [], [], 0
    for row, fit_draw in fits.items():
        cpu = time.process_time()
        cold = optimize.solve_consistent(fit_draw, solved[row])
        cold_cpu.append(time.process_time() - cpu)
        cpu = time.process_time()
        warm = optimize.solve_consistent(fit_draw, solved[row], warm=nominal)
        warm_cpu.append(time.process_time() - cpu)
        fell_back += len(warm.starts) > 1
        apart.append(warm.optimum.final_speed_mps - cold.optimum.final_speed_mps)
    gap = np.array(apart)
    print(f"consistent draws of {session_dir.name}, {gap.size} draws, load "
          f"{os.getloadavg()[0]:.1f}: warm {np.mean(warm_cpu):.3f} s CPU a draw (median "
          f"{np.median(warm_cpu):.3f}), from scratch {np.mean(cold_cpu):.3f} s (median "
          f"{np.median(cold_cpu):.3f}); warm - multi-start speed: max |.| "
          f"{np.max(np.abs(gap)):.2e} m/s, {int((gap < -1e-4).sum())} draws on a worse local "
          f"optimum (by {-gap.min():.3f} m/s at most), {int((gap > 1e-4).sum())} on a better; "
          f"{fell_back} fell back to the multi-start")


def bench_staged(session_dir: Path, count: int, repeats: int = 3) -> None:
    """The staged certified solve of ``count`` drawn problems: together against one by one."""
    import numpy as np

    from skijump.optimize.batch import solve_many
    from skijump.uncertainty.analysis import _perturb_problem
    from skijump.uncertainty.sources import resolve_spreads

    session = ingest.read_session(session_dir)
    fitted = fit.fit_session(session)
    nominal = optimize.solve(fitted.problem)
    spreads = resolve_spreads(session, fitted)
    rng = np.random.default_rng(1)
    problems = [_perturb_problem(fitted, session, spreads,
                                 {s: float(rng.random()) for s in Source}, 7)
                for _ in range(count)]
    alone = problems[:max(count // 4, 5)]
    solve_many(problems[:4], warm_start=nominal)  # caches and lazy imports, not timed
    timings: dict[str, tuple[float, float]] = {}
    for label, run in (("one at a time", lambda: [optimize.solve(p) for p in alone]),
                       ("together", lambda: solve_many(problems, warm_start=nominal))):
        size = len(alone) if label == "one at a time" else count
        walls, cpus = [], []
        for _ in range(repeats):
            started, cpu = time.perf_counter(), time.process_time()
            found = run()
            walls.append(time.perf_counter() - started)
            cpus.append(time.process_time() - cpu)
        timings[label] = (1000 * min(walls) / size, 1000 * min(cpus) / size)
        gaps = np.array([f.optimality_gap_mps[1:] for f in found])
        print(f"staged certified solve, {label} ({size} drawn problems, best of {repeats}): "
              f"{timings[label][0]:.2f} ms wall, {timings[label][1]:.2f} ms CPU a draw "
              f"(median {1000 * sorted(walls)[repeats // 2] / size:.2f} ms wall); largest "
              f"proved gap {gaps.max():.2e} m/s, stages not proved to 1e-6 m/s: "
              f"{int((gaps > 1e-6).sum())} of {gaps.size}", flush=True)
    print(f"  together / one at a time: wall "
          f"{timings['together'][0] / timings['one at a time'][0]:.2f}, CPU "
          f"{timings['together'][1] / timings['one at a time'][1]:.2f}")


def bench_draws(session_dir: Path, draws: int, brute_draws: int) -> None:
    if draws <= 0:  # --draws 0: the uncertainty is off, there is no draw to time
        print("--draws 0: no draws timed")
    else:
        _time_draws(session_dir, draws)
    if brute_draws > 0:
        bench_brute(session_dir, brute_draws, film_only=False)


def _time_draws(session_dir: Path, draws: int) -> None:
    session = ingest.read_session(session_dir)
    fitted = fit.fit_session(session)
    solution = optimize.solve(fitted.problem)
    no_film = {s.value: 0.0 for s in FILM_SOURCES}
    for label, spreads in (("no refit (problem sources only)", no_film), ("every source", None)):
        started, cpu = time.perf_counter(), time.process_time()
        result = run_uncertainty(session, fitted, solution, draws=draws, spreads=spreads)
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu
        assert result is not None
        print(f"{label}: {result.evaluations} draws in {wall:.2f} s wall ({cpu:.2f} s CPU), "
              f"{1000 * wall / result.evaluations:.0f} ms a draw; failed {result.failed}")


def bench_brute(session_dir: Path, draws: int, *, film_only: bool,
                hold_cutoff: bool = False) -> None:
    """The fast path against the brute force, ``draws`` base rows: N (D + 2) plain draws.

    Brute force: every draw of the intervals refitted from its drawn film with the
    film's gaps left in it (drawn about the fit's model of the film, as on the fast path;
    the gaps bridged and the cut-off chosen by residual analysis again, as
    ``fit_session`` does on a session), its problem drawn, solved on its own
    (``optimize.solve``: the certified branch and bound with its SLSQP polish) and, with
    a hill, the filmed and the optimal take-off flown (as on the fast path,
    ``flown_gain_m``). Draws that share every film factor share their refit in both (the
    same drawn film gives the same fit). The Sobol' rows that only the indices need are
    not made by the brute force. ``hold_cutoff``: the refits of both keep the nominal's
    cut-off instead of choosing it again.
    """
    from skijump.uncertainty import analysis

    refit, count = analysis._refit, [0, time.perf_counter()]

    def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
        count[0] += 1
        if count[0] % 200 == 0:
            print(f"    {count[0]} refits, {time.perf_counter() - count[1]:.0f} s, load "
                  f"{os.getloadavg()[0]:.1f}", flush=True)
        return refit(*args, **kwargs)

    analysis._refit = counted  # type: ignore[assignment]
    session = ingest.read_session(session_dir)
    fitted = fit.fit_session(session)
    solution = optimize.solve(fitted.problem)
    from skijump.pipeline.flights import flown_gain_m, fly_session

    flights = fly_session(session, fitted, solution)
    spreads = {s.value: 0.0 for s in Source if s not in FILM_SOURCES} if film_only else None
    found = {}
    for brute in (False, True):
        started, cpu = time.perf_counter(), time.process_time()
        found[brute] = run_uncertainty(
            session, fitted, solution, flights=flights, draws=draws, spreads=spreads,
            brute=brute, solve=optimize.solve if brute else None,
            distance=functools.partial(flown_gain_m, session),
            hold_cutoff=hold_cutoff)
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu
        print(f"{'brute force' if brute else 'fast path'}: {found[brute].evaluations} draws "
              f"({found[brute].failed} failed), {wall:.1f} s wall, {cpu:.1f} s CPU, load "
              f"{os.getloadavg()[0]:.1f}", flush=True)
    for quantity, reference in found[True].intervals.items():
        fast = found[False].intervals[quantity]
        width = reference.high - reference.low
        off = max(abs(fast.low - reference.low), abs(fast.high - reference.high))
        share = off / width if width > 0 else float("nan")
        print(f"  {quantity}: fast [{fast.low:.4f}, {fast.high:.4f}] (mc_error "
              f"{fast.mc_error:.4f}), brute [{reference.low:.4f}, {reference.high:.4f}] "
              f"(mc_error {reference.mc_error:.4f}); ends apart by {100 * share:.1f}% of the "
              f"brute width", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--session", type=Path, default=Path("sample_data/li-baoquan-k45"))
    parser.add_argument("--draws", type=int, default=8)
    parser.add_argument("--brute-draws", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--skip-run", action="store_true", help="leave out the run_session runs")
    parser.add_argument("--consistent-draws", type=int, default=16,
                        help="consistent draws timed warm against from scratch (0: none)")
    parser.add_argument("--brute-only", action="store_true",
                        help="only the fast path against the brute force")
    parser.add_argument("--brute-hold-cutoff", action="store_true",
                        help="the refits of both keep the nominal's cut-off")
    parser.add_argument("--brute-film-only", action="store_true",
                        help="the brute force with the film's sources alone")
    parser.add_argument("--staged", type=int, default=96,
                        help="drawn problems for the staged solve's cost (together, one by one)")
    parser.add_argument("--staged-repeats", type=int, default=3,
                        help="timed runs of each, the best reported")
    parser.add_argument("--blas-threads", type=int, default=None,
                        help="BLAS threads (OPENBLAS/OMP/MKL_NUM_THREADS, set before numpy "
                             "loads: the bench re-runs itself with them); default: as is")
    args = parser.parse_args()
    if args.blas_threads is not None and os.environ.get("_BENCH_BLAS") is None:
        threads = str(args.blas_threads)
        env = {**os.environ, "_BENCH_BLAS": threads, "OPENBLAS_NUM_THREADS": threads,
               "OMP_NUM_THREADS": threads, "MKL_NUM_THREADS": threads}
        raise SystemExit(subprocess.run([sys.executable, *sys.argv], env=env).returncode)
    print(f"BLAS threads: {os.environ.get('OPENBLAS_NUM_THREADS', 'default')}")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.brute_only:
        bench_brute(args.session, args.brute_draws, film_only=args.brute_film_only,
                    hold_cutoff=args.brute_hold_cutoff)
        return
    if not args.skip_run:
        bench_run(args.session, args.repeats)
    if args.consistent_draws > 0:
        bench_consistent_draws(args.session, args.consistent_draws)
    if args.staged > 0:
        bench_staged(args.session, args.staged, args.staged_repeats)
    bench_draws(args.session, args.draws, args.brute_draws)
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
