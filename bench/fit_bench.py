"""Benchmark of fit: ``fit_session`` on the sample sessions, reading excluded.

Run from the repository root::

    python bench/fit_bench.py                                # every sample session
    python bench/fit_bench.py sample_data/<session> --repeat 20

For each session folder (default: every ``sample_data/*`` with a
``session.toml``), the session is read once; then the median and best of
``--repeat`` calls of ``fit_session`` as a whole and of its costly parts:
gap bridging, Winter's residual analysis, the force fit (six-point and
least-squares with its leave-one-out refits). Timings on a shared machine
are noisy.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from skijump.core.settings import ForceFitMethod
from skijump.fit import fit_force, fit_session, force_samples
from skijump.fit.filtering import residual_analysis
from skijump.fit.session import filled_landmarks
from skijump.ingest import read_session

REPO = Path(__file__).resolve().parents[1]


def _time(function: Callable[[], object], repeat: int) -> tuple[float, float]:
    seconds = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), min(seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sessions", nargs="*", type=Path)
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()
    roots = args.sessions or sorted(p.parent for p in (REPO / "sample_data").glob(
        "*/session.toml"))
    print(f"{'session':32s} {'part':28s} {'median ms':>10s} {'best ms':>9s}")
    for root in roots:
        session = read_session(root)
        fit = fit_session(session)
        samples = force_samples(fit.kinematics, fit.takeoff_start_s, fit.takeoff_end_s,
                                fps=session.film.fps)
        filled = filled_landmarks(session)
        given_cutoff = dataclasses.replace(session, filter=dataclasses.replace(
            session.filter, cutoff_hz=fit.filter_cutoff_hz))
        parts: dict[str, Callable[[], object]] = {
            "fit_session": lambda s=session: fit_session(s),
            "bridge gaps": lambda s=session: filled_landmarks(s),
            "residual analysis": lambda f=filled, s=session: residual_analysis(f, s.film.fps),
            "six-point fit": lambda x=samples: fit_force(x, method=ForceFitMethod.SIX_POINT),
            "least-squares fit (+LOO)": lambda x=samples: fit_force(
                x, method=ForceFitMethod.LEAST_SQUARES),
            "fit_session, cut-off given": lambda s=given_cutoff: fit_session(s),
        }
        label = f"{root.name} ({session.film.frame.shape[0]} fr)"
        for name, function in parts.items():
            median, best = _time(function, args.repeat)
            print(f"{label:32s} {name:28s} {1e3 * median:10.1f} {1e3 * best:9.1f}")


if __name__ == "__main__":
    main()
