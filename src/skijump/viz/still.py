"""``posture.png``: filmed and optimal posture at the table's edge, drawn with OpenCV.

For reports and the README: the film frame nearest the end of take-off (or a
plain background without a video), both stick figures as in the recording's
film view, a legend and the edge numbers.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from skijump.core.atomic import write_bytes_atomic
from skijump.core.body import LANDMARKS
from skijump.core.records import FitResult, Session, StagedSolution
from skijump.viz.scene import BONES, FILMED_RGB, OPTIMAL_RGB, Scene, build_scene
from skijump.viz.summary import edge_summary
from skijump.viz.video import read_frame

__all__ = ["write_posture_png", "draw_posture"]

PLAIN_BGR = (255, 255, 255)
#: Longer side of a close-up on a plain background [px].
PLAIN_SIZE_PX = 800.0
TEXT_BGR = (30, 30, 30)


def _bgr(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    return rgb[2], rgb[1], rgb[0]


def _draw_figure(image: NDArray[np.uint8], points_px: NDArray[np.float64],
                 rgb: tuple[int, int, int], thickness: int) -> None:
    colour = _bgr(rgb)
    for a, b in BONES:
        p, q = points_px[LANDMARKS.index(a)], points_px[LANDMARKS.index(b)]
        if np.all(np.isfinite(p)) and np.all(np.isfinite(q)):
            cv2.line(image, tuple(np.rint(p).astype(int)), tuple(np.rint(q).astype(int)),
                     colour, thickness, cv2.LINE_AA)
    for p in points_px:
        if np.all(np.isfinite(p)):
            cv2.circle(image, tuple(np.rint(p).astype(int)), int(1.5 * thickness), colour, -1,
                       cv2.LINE_AA)


def _draw_legend(image: NDArray[np.uint8], scene: Scene, unit: float) -> None:
    summary = edge_summary(scene)
    rows = [
        (FILMED_RGB, f"filmed   {summary.filmed_speed_mps:.2f} m/s, "
                     f"{summary.filmed_angle_deg:.1f} deg"),
        (OPTIMAL_RGB, f"optimal  {summary.optimal_speed_mps:.2f} m/s, "
                      f"{summary.optimal_angle_deg:.1f} deg"),
    ]
    scale = 0.5 * unit
    thickness = max(1, int(round(unit)))
    line_h = int(28 * unit)
    (text_w, _), _ = cv2.getTextSize(rows[0][1], cv2.FONT_HERSHEY_SIMPLEX, scale, thickness)
    x0, y0 = int(10 * unit), int(10 * unit)
    box_w = int(text_w + 60 * unit)
    box_h = int(line_h * (len(rows) + 1) + 10 * unit)
    overlay = image.copy()
    cv2.rectangle(overlay, (x0, y0), (x0 + box_w, y0 + box_h), (255, 255, 255), -1)
    cv2.addWeighted(overlay, 0.8, image, 0.2, 0, dst=image)
    cv2.putText(image, f"{scene.session_id}: at the edge", (x0 + int(8 * unit), y0 + line_h),
                cv2.FONT_HERSHEY_SIMPLEX, scale, TEXT_BGR, thickness, cv2.LINE_AA)
    for i, (rgb, text) in enumerate(rows, start=2):
        y = y0 + i * line_h
        cv2.line(image, (x0 + int(8 * unit), y - int(6 * unit)),
                 (x0 + int(40 * unit), y - int(6 * unit)), _bgr(rgb), int(4 * unit), cv2.LINE_AA)
        cv2.putText(image, text, (x0 + int(48 * unit), y), cv2.FONT_HERSHEY_SIMPLEX, scale,
                    TEXT_BGR, thickness, cv2.LINE_AA)


def _close_up(points_px: NDArray[np.float64], *, size_px: float = PLAIN_SIZE_PX,
              margin: float = 0.2) -> tuple[NDArray[np.float64], tuple[int, int]]:
    """Points moved and scaled onto a plain canvas around them, and the canvas size."""
    finite = points_px[np.all(np.isfinite(points_px), axis=-1)]
    low, high = finite.min(axis=0), finite.max(axis=0)
    extent = np.maximum(high - low, 1.0)
    scale = size_px * (1.0 - 2.0 * margin) / float(extent.max())
    pad = margin * size_px
    width, height = (int(np.ceil(v * scale + 2.0 * pad)) for v in extent)
    # Room above the figures for the legend.
    top = 0.12 * size_px
    return (points_px - low) * scale + [pad, pad + top], (width, int(height + top))


def draw_posture(scene: Scene) -> NDArray[np.uint8]:
    """The still as a BGR image.

    Over the film frame at the edge it has the size of the recording's film
    view; on a plain background it is a close-up of the two figures.
    """
    edge = scene.edge_index
    filmed, optimal = scene.filmed_px[edge], scene.optimal_px[edge]
    image = None
    view = scene.view
    if view.video is not None and view.video_index[edge] >= 0:
        image = read_frame(view.video, int(view.video_index[edge]), scale=view.image_scale)
    if image is None:
        both, (width, height) = _close_up(np.concatenate([filmed, optimal]))
        filmed, optimal = both[:len(LANDMARKS)], both[len(LANDMARKS):]
        image = np.full((height, width, 3), PLAIN_BGR, dtype=np.uint8)
    height, width = image.shape[:2]
    unit = max(width, height) / 800.0
    thickness = max(2, int(round(3 * unit)))
    _draw_figure(image, filmed, FILMED_RGB, thickness)
    _draw_figure(image, optimal, OPTIMAL_RGB, thickness)
    _draw_legend(image, scene, unit)
    return image


def write_posture_png(path: str | Path, session: Session, fit: FitResult,
                      solution: StagedSolution) -> None:
    """Write ``posture.png``: filmed and optimal posture at the edge, whole or not at all.

    Parameters
    ----------
    path
        The PNG to write.
    session, fit, solution
        The three stage records of the jump.
    """
    image = draw_posture(build_scene(session, fit, solution))
    ok, data = cv2.imencode(".png", image)
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 image
        raise RuntimeError("OpenCV failed to encode posture.png")
    write_bytes_atomic(path, data.tobytes())
