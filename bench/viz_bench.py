"""How long ``write_recording`` takes for a 200-frame session with video (target: < 1 s).

Run: ``python bench/viz_bench.py [--frames 200] [--size 1280x720] [--repeat 3]``, or
``python bench/viz_bench.py --session sample_data/li-baoquan-k45`` for a real session.

The synthetic session is the jump of the viz tests; its film is written here
with film-grain noise, so JPEG re-encoding costs what a real film costs rather
than what a flat grey frame costs. With ``--session`` the session is read,
fitted and optimised first (not timed). Imports and building the records are
not timed; decoding, re-encoding, logging and writing the file are. Wall time
and CPU time of all threads are printed: on a machine shared with other jobs
the CPU time moves less than the wall time.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "viz"))
from viz_synthetic import FPS, make_records  # noqa: E402  (the tests' synthetic jump)

from skijump.core.records import VideoSource  # noqa: E402
from skijump.viz import write_posture_png, write_recording  # noqa: E402
from skijump.viz.scene import build_scene  # noqa: E402


def grainy_video(path: Path, frames: int, size: tuple[int, int]) -> VideoSource:
    rng = np.random.default_rng(0)
    base = np.tile(np.linspace(60, 200, size[0], dtype=np.float32), (size[1], 1))
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), FPS, size)
    for _ in range(frames):
        grain = rng.normal(0.0, 8.0, (size[1], size[0])).astype(np.float32)
        grey = np.clip(base + grain, 0, 255).astype(np.uint8)
        writer.write(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR))
    writer.release()
    return VideoSource(path, frames, FPS, size[0], size[1])


def synthetic_records(root: Path, frames: int, size: tuple[int, int]) -> tuple:
    session, fit, solution = make_records(root, video=False, frames=frames)
    return replace(session, video=grainy_video(root / "grain.mp4", frames, size)), fit, solution


def session_records(session_dir: Path) -> tuple:
    from skijump import fit, ingest, optimize

    session = ingest.read_session(session_dir)
    fitted = fit.fit_session(session)
    return session, fitted, optimize.solve(fitted.problem)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--size", default="1280x720", help="video WIDTHxHEIGHT")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--session", type=Path, help="a session folder instead of the "
                        "synthetic jump (--frames and --size are then the session's)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        if args.session is None:
            size = tuple(int(v) for v in args.size.split("x"))
            session, fit, solution = synthetic_records(root, args.frames, size)
        else:
            session, fit, solution = session_records(args.session)
        scene = build_scene(session, fit, solution)
        frames = int(np.count_nonzero(scene.view.video_index >= 0))
        video = session.video
        size = (0, 0) if video is None else (video.width_px, video.height_px)
        steps = {
            "build_scene": lambda: build_scene(session, fit, solution),
            "write_recording": lambda: write_recording(root / "recording.rrd", session, fit,
                                                       solution),
            "write_posture_png": lambda: write_posture_png(root / "posture.png", session, fit,
                                                           solution),
        }
        wall: dict[str, list[float]] = {name: [] for name in steps}
        cpu: dict[str, list[float]] = {name: [] for name in steps}
        for _ in range(args.repeat):
            for name, step in steps.items():
                t0, c0 = time.perf_counter(), time.process_time()
                step()
                wall[name].append(time.perf_counter() - t0)
                cpu[name].append(time.process_time() - c0)
        megabytes = (root / "recording.rrd").stat().st_size / 1e6
    print(f"{session.session_id}: {scene.frame.shape[0]} film frames, {frames} with video "
          f"{size[0]}x{size[1]} (logged at scale {scene.view.image_scale:.2f}), "
          f"recording {megabytes:.1f} MB")
    for name, values in wall.items():
        print(f"  {name:18s} first {values[0]:.3f} s, best {min(values):.3f} s, "
              f"median {np.median(values):.3f} s of {args.repeat}; "
              f"CPU (all threads) median {np.median(cpu[name]):.3f} s")


if __name__ == "__main__":
    main()
