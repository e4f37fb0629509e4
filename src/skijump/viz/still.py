"""``posture.png``: filmed and optimal posture at the table's edge, drawn with OpenCV.

For reports and the README: a close-up of the film frame nearest the end of
take-off (or a plain background without a video), both stick figures as in the
recording's film view, a legend and the edge numbers.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from skijump.core.atomic import write_bytes_atomic
from skijump.core.body import LANDMARKS, SEGMENT_ENDS
from skijump.core.records import FitResult, Session, StagedSolution
from skijump.viz.scene import FILMED_RGB, OPTIMAL_RGB, Scene, build_scene, focus_region
from skijump.viz.summary import edge_summary
from skijump.viz.video import read_frame

__all__ = ["write_posture_png", "draw_posture"]

PLAIN_BGR = (255, 255, 255)
#: Longer side of the still [px].
STILL_SIZE_PX = 800
TEXT_BGR = (30, 30, 30)


def _bgr(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    return rgb[2], rgb[1], rgb[0]


def _draw_figure(image: NDArray[np.uint8], points_px: NDArray[np.float64],
                 rgb: tuple[int, int, int], thickness: int) -> None:
    colour = _bgr(rgb)
    for a, b in SEGMENT_ENDS:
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


def draw_posture(scene: Scene, *, size_px: int = STILL_SIZE_PX) -> NDArray[np.uint8]:
    """The still as a BGR image: a close-up of both figures at the edge.

    The film frame nearest the edge is cut and scaled to the region around the
    figures (plain where the region passes the frame's border, or where there
    is no film); the longer side is ``size_px``.
    """
    edge = scene.edge_index
    filmed, optimal = scene.filmed_px[edge], scene.optimal_px[edge]
    # Room above the figures for the legend.
    x0, y0, x1, y1 = focus_region(np.concatenate([filmed, optimal]), scene.view.size_px,
                                  margin=0.4, above=0.45)
    scale = size_px / max(x1 - x0, y1 - y0)
    size = (int(round((x1 - x0) * scale)), int(round((y1 - y0) * scale)))
    to_still = np.array([[scale, 0.0, -x0 * scale], [0.0, scale, -y0 * scale]])
    view = scene.view
    frame = None
    if view.video is not None and view.video_index[edge] >= 0:
        frame = read_frame(view.video, int(view.video_index[edge]), scale=view.image_scale)
    image: NDArray[np.uint8]
    if frame is None:
        image = np.full((size[1], size[0], 3), PLAIN_BGR, dtype=np.uint8)
    else:
        image = np.asarray(cv2.warpAffine(frame, to_still, size, flags=cv2.INTER_LINEAR,
                                          borderMode=cv2.BORDER_CONSTANT,
                                          borderValue=PLAIN_BGR), dtype=np.uint8)
    unit = size_px / 800.0
    thickness = max(2, int(round(3 * unit)))
    for points, rgb in ((filmed, FILMED_RGB), (optimal, OPTIMAL_RGB)):
        _draw_figure(image, points @ to_still[:, :2].T + to_still[:, 2], rgb, thickness)
    _draw_legend(image, scene, unit)
    return np.asarray(image, dtype=np.uint8)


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
