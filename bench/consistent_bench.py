"""Benchmark of the consistent model (optimize.consistent) beside the paper's staged solver.

Run from the repository root::

    python bench/consistent_bench.py [--sessions NAME ...] [--repeats 3] [--foot]
        [--grids 20 30 40 80]

For each sample session (fitted once, outside the timings) it reports the wall and
CPU time of the staged solve (``optimize.solve``, the default certified solver,
median of ``--repeats``) and of the consistent model (``solve_consistent``: the
reconciliation of film and plate, then IPOPT from the starts of ``STARTS``).
The consistent model builds its program (casadi, exact derivatives node by node)
once per process and grid: ``build`` is that, timed alone for each session (the
program is dropped before), ``cold`` is the first session of a process (build
included), ``warm`` every later solve (median of ``--repeats``). The load average
is printed beside each session (the machine is shared). Also the IPOPT status of
every start and the speeds, so that a faster run that answers worse shows.

``--foot`` prints, per session, the filmed motion's centre of pressure through the model
(where the table carries at least a tenth of its peak force) against the foot
(``FOOT_ON_SKI_M``), the heel and toe bounds the solve used, and the peak joint
torques of the filmed motion and of the optimum.

``--grids`` then solves every session on each number of intervals (the program's
grid, ``GRID_INTERVALS``) and prints the optimum's speed, angle and the capacity's
lift against the finest grid given: the discretisation error of the transcription.
bench/README.md says where the numbers were taken.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SESSIONS = ["li-baoquan-k45", "li-baoquan-k45-c3d", "li-baoquan-k45-dltdv",
                    "li-baoquan-k45-hip-first", "kang-jian-k90"]


def _timed(call: Callable[[], Any]) -> tuple[Any, float, float]:
    wall, cpu = time.perf_counter(), time.process_time()
    result = call()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def _drop_programs(consistent: Any) -> None:
    """Forget the compiled programs, so that the next solve builds its own (a cold start)."""
    consistent._program.cache_clear()
    consistent._node_functions.cache_clear()


def _speeds(fitted: dict[str, Any], grids: list[int]) -> None:
    import skijump.optimize.consistent as consistent
    from skijump.optimize.consistent import solve_consistent

    finest = max(grids)
    print(f"\n# the optimum against the grid (intervals; differences against {finest}), "
          f"load {os.getloadavg()[0]:.1f}")
    print(f"{'session':26s} {'n':>3s} {'v m/s':>8s} {'dv mm/s':>8s} {'angle':>7s} "
          f"{'d deg':>6s} {'lift N':>7s} {'warm s':>7s}")
    saved = consistent.GRID_INTERVALS
    try:
        for name, (fit, paper) in fitted.items():
            rows = {}
            for n in sorted(grids):
                consistent.GRID_INTERVALS = n
                solve_consistent(fit, paper)  # builds the grid's program
                result, wall, _ = _timed(lambda f=fit, p=paper: solve_consistent(f, p))
                rows[n] = (result.optimum.final_speed_mps,
                           math.degrees(result.optimum.takeoff_angle_rad),
                           result.capacity_margin_n, wall)
            v_ref, a_ref = rows[finest][0], rows[finest][1]
            for n, (v, angle, lift, wall) in rows.items():
                print(f"{name:26s} {n:3d} {v:8.4f} {1000 * (v - v_ref):8.1f} {angle:7.2f} "
                      f"{angle - a_ref:6.2f} {lift:7.1f} {wall:7.2f}")
    finally:
        consistent.GRID_INTERVALS = saved


def _foot(fitted: dict[str, Any]) -> None:
    import numpy as np

    import skijump.optimize.consistent as consistent
    from skijump.core.body import POSTURE_KEYS
    from skijump.optimize.consistent import solve_consistent

    heel, toe = consistent.FOOT_ON_SKI_M
    print(f"\n# the centre of pressure from the ankle [m] (foot {heel:+.2f}..{toe:+.2f}) and the "
          "peak joint torques [N m], filmed / optimum")
    print(f"{'session':26s} {'filmed CoP':>15s} {'bounds':>15s}  "
          + "  ".join(f"{k:>11s}" for k in POSTURE_KEYS))
    for name, (fit, paper) in fitted.items():
        result = solve_consistent(fit, paper)
        filmed = result.filmed
        force = filmed.normal_force_n
        loaded = force > 0.1 * float(np.max(force))
        cop = (filmed.cop_x_m - filmed.ankle_m[:, 0])[loaded]
        peaks = [f"{np.max(np.abs(filmed.joint_torque_nm[:, i])):5.0f}/"
                 f"{np.max(np.abs(result.optimum.joint_torque_nm[:, i])):<5.0f}"
                 for i in range(len(POSTURE_KEYS))]
        low, high = result.cop_bounds_m
        print(f"{name:26s} {np.nanmin(cop):+7.2f}..{np.nanmax(cop):+6.2f} "
              f"{low:+7.2f}..{high:+6.2f}  " + "  ".join(f"{p:>11s}" for p in peaks))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", nargs="*", default=DEFAULT_SESSIONS)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--foot", action="store_true",
                        help="the filmed centre of pressure and the peak joint torques")
    parser.add_argument("--grids", nargs="*", type=int, default=[],
                        help="numbers of intervals to compare (none: skip)")
    args = parser.parse_args(argv)

    import skijump.optimize.consistent as consistent
    from skijump.core.settings import Objective
    from skijump.fit import fit_session
    from skijump.ingest import read_session
    from skijump.optimize import solve
    from skijump.optimize.consistent import solve_consistent

    print(f"# {platform.node()} {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}, "
          f"{consistent.GRID_INTERVALS} intervals")
    print(f"{'session':26s} {'load':>5s} {'staged s':>9s} {'build s':>8s} {'cold s':>7s} "
          f"{'cpu cold':>8s} {'warm s':>7s} {'cpu warm':>8s} {'warm/staged':>11s}  {'v paper':>7s} "
          f"{'v cons.':>7s} {'v film':>7s}  starts")
    fitted = {}
    for name in args.sessions:
        fit = fit_session(read_session(REPO / "sample_data" / name))
        staged = [_timed(lambda f=fit: solve(f.problem)) for _ in range(args.repeats)]
        paper = staged[0][0]
        fitted[name] = (fit, paper)
        _drop_programs(consistent)
        _, build, _ = _timed(lambda: consistent._program(
            consistent.GRID_INTERVALS, consistent.OBJECTIVES[Objective.SPEED]))
        _drop_programs(consistent)
        cold = _timed(lambda f=fit, p=paper: solve_consistent(f, p))
        warm = [_timed(lambda f=fit, p=paper: solve_consistent(f, p))
                for _ in range(args.repeats)]
        result = warm[0][0]
        t_staged = statistics.median(t for _, t, _ in staged)
        t_warm = statistics.median(t for _, t, _ in warm)
        cpu_warm = statistics.median(c for _, _, c in warm)
        starts = ", ".join(f"{s.name}: {s.status.split(':')[0]} {s.objective:.3f}"
                           for s in result.starts)
        print(f"{name:26s} {os.getloadavg()[0]:5.1f} {t_staged:9.3f} {build:8.2f} "
              f"{cold[1]:7.2f} {cold[2]:8.2f} {t_warm:7.2f} {cpu_warm:8.2f} "
              f"{t_warm / t_staged:11.1f}  "
              f"{paper.speed_mps[-1]:7.3f} {result.optimum.final_speed_mps:7.3f} "
              f"{result.filmed.final_speed_mps:7.3f}  {starts}")
    if args.foot:
        _foot(fitted)
    if args.grids:
        _speeds(fitted, args.grids)
    return 0


if __name__ == "__main__":
    sys.exit(main())
