"""Benchmark of ingest: reading the bundled sample session, imports excluded.

Run from the repository root::

    python bench/ingest_bench.py                                   # every sample session
    python bench/ingest_bench.py sample_data/li-baoquan-k45 --repeat 50

For each session folder (default: every ``sample_data/*`` with a
``session.toml``): the median and best of ``--repeat`` calls of

- ``read_session`` as a whole (session.toml, points, calibration, force log,
  and the video's header when the session names one; frames are never decoded),
- and its parts alone: ``session.toml``, the points file, the calibration, the
  force log, the video probe.

Imports (numpy, pandas, cv2, ezc3d) are done once before timing. The target
(issue 3) is under 50 ms for the whole read. Timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import cv2  # noqa: F401  (imported before timing)
import ezc3d  # noqa: F401
import pandas  # noqa: F401

from skijump.ingest import read_session
from skijump.ingest.calibration import homography_calibration, read_control_points
from skijump.ingest.force import read_force_log
from skijump.ingest.points import read_points
from skijump.ingest.session import read_session_toml
from skijump.ingest.video import probe_video

REPO = Path(__file__).resolve().parents[1]
TARGET_MS = 50.0


def _time_ms(call: Callable[[], object], repeat: int) -> tuple[float, float]:
    call()  # warm: file cache, lazy imports
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        call()
        times.append((time.perf_counter() - started) * 1000.0)
    return statistics.median(times), min(times)


def bench_session(root: Path, repeat: int) -> dict[str, tuple[float, float]]:
    """Median and best [ms] of the whole read and of each part."""
    settings = read_session_toml(root)
    parts: dict[str, Callable[[], object]] = {
        "read_session": lambda: read_session(root),
        "  session.toml": lambda: read_session_toml(root),
        "  points file": lambda: read_points(settings.points_format, settings.points),
        "  force log": lambda: read_force_log(settings.log_format, settings.force),
    }
    if settings.calibration is not None and settings.calibration.file is not None:
        path = root / settings.calibration.file
        parts["  calibration"] = lambda: homography_calibration(read_control_points(path))
    if settings.video is not None:
        parts["  video probe"] = lambda: probe_video(root / settings.video)
    return {name: _time_ms(call, repeat) for name, call in parts.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sessions", nargs="*", type=Path, help="session folders "
                        "(default: every sample_data/* with a session.toml)")
    parser.add_argument("--repeat", type=int, default=30, help="timed calls per part")
    args = parser.parse_args(argv)
    sessions = args.sessions or sorted(p.parent for p in (REPO / "sample_data").glob(
        "*/session.toml"))
    if not sessions:
        print("no session folders found (sample_data/*/session.toml)", file=sys.stderr)
        return 1
    slow = False
    for root in sessions:
        session = read_session(root)
        print(f"{root.name}: {len(session.film.frame)} frames, "
              f"{len(session.force.time_s)} force samples, "
              f"video {'probed' if session.video else 'none'}")
        for name, (median, best) in bench_session(root, args.repeat).items():
            print(f"  {name:<16} median {median:7.2f} ms   best {best:7.2f} ms")
            if name == "read_session" and median > TARGET_MS:
                slow = True
    print(f"target: read_session under {TARGET_MS:g} ms " + ("MISSED" if slow else "met"))
    return 1 if slow else 0


if __name__ == "__main__":
    sys.exit(main())
