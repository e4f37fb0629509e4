"""Film frames out of the video file, decoded with OpenCV.

The recording stores each frame as a JPEG image rather than the H.264 stream:
the headless native viewer did not decode an H.264 asset, JPEG frames it did,
and frames at film times need no seeking in the viewer.
"""

from __future__ import annotations

import logging
import os
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor

import cv2
import numpy as np
from numpy.typing import NDArray

from skijump.core.records import VideoSource
from skijump.errors import DataFileError

__all__ = ["iter_frames", "read_frame", "resize", "encode_jpeg", "jpeg_frames"]

logger = logging.getLogger(__name__)

#: JPEG quality of the frames in the recording [0-100]: small files, good enough to see a posture.
JPEG_QUALITY = 75


#: FFmpeg's own decoding threads: one. A film's frames are small and decoded in
#: order; frame threading spent 1.7 times the CPU for a slower decode of the sample
#: (0.108 against 0.062 s of CPU for its 73 frames), and the cores are better
#: left to the JPEG encoding and to a batch's other workers.
DECODER_THREADS = 1


def _open(video: VideoSource) -> cv2.VideoCapture:
    capture = cv2.VideoCapture(str(video.path), cv2.CAP_ANY,
                               [cv2.CAP_PROP_N_THREADS, DECODER_THREADS])
    if not capture.isOpened():  # a backend that refuses the setting: its default
        capture = cv2.VideoCapture(str(video.path))
    if not capture.isOpened():
        raise DataFileError("OpenCV could not open the video", file=video.path)
    return capture


def resize(image: NDArray[np.uint8], scale: float) -> NDArray[np.uint8]:
    """``image`` scaled by ``scale`` (bilinear: several times faster than area averaging)."""
    if scale == 1.0:
        return image
    height, width = image.shape[:2]
    size = (int(round(width * scale)), int(round(height * scale)))
    return np.asarray(cv2.resize(image, size, interpolation=cv2.INTER_LINEAR), dtype=np.uint8)


def iter_frames(video: VideoSource, indices: NDArray[np.int64], *,
                scale: float = 1.0) -> Iterator[tuple[int, NDArray[np.uint8]]]:
    """Decode the frames at ``indices`` in one forward pass.

    Parameters
    ----------
    video
        The film.
    indices
        Video frame indices wanted, any order, repeats allowed; negative ones
        are skipped.
    scale
        Resize factor [-].

    Yields
    ------
    tuple
        ``(index, image)``, BGR ``uint8``, in increasing index order. A video
        that ends early ends the iteration with a warning.
    """
    wanted = np.unique(indices[indices >= 0])
    if wanted.size == 0:
        return
    capture = _open(video)
    try:
        position = 0
        for target in wanted:
            while position < target:  # grab without decoding what is not shown
                if not capture.grab():
                    logger.warning("%s: video ended at frame %d, expected %d frames",
                                   video.path, position, video.frame_count)
                    return
                position += 1
            ok, image = capture.read()
            position += 1
            if not ok:
                logger.warning("%s: could not decode frame %d", video.path, target)
                return
            yield int(target), resize(np.asarray(image, dtype=np.uint8), scale)
    finally:
        capture.release()


def read_frame(video: VideoSource, index: int, *, scale: float = 1.0) -> NDArray[np.uint8] | None:
    """One frame (BGR), or ``None`` when the video does not have it."""
    for _, image in iter_frames(video, np.array([index], dtype=np.int64), scale=scale):
        return image
    return None


def encode_jpeg(image: NDArray[np.uint8], *, quality: int = JPEG_QUALITY) -> bytes:
    """A BGR image as JPEG bytes."""
    ok, data = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 image
        raise RuntimeError("OpenCV failed to encode a JPEG frame")
    return data.tobytes()


def _encode(image: NDArray[np.uint8], scale: float) -> bytes:
    return encode_jpeg(resize(image, scale))


def jpeg_frames(video: VideoSource, indices: NDArray[np.int64], *,
                scale: float = 1.0) -> Iterator[tuple[int, bytes]]:
    """The frames at ``indices`` as JPEG, decoded in order and encoded on worker threads.

    OpenCV releases the GIL while it resizes and encodes, so encoding frame k
    overlaps decoding frame k+1; a short queue bounds the decoded frames held
    in memory. Yields ``(index, jpeg)`` in increasing index order.
    """
    workers = max(1, min(4, os.cpu_count() or 1))
    pending: deque[tuple[int, Future[bytes]]] = deque()
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for index, image in iter_frames(video, indices):
            pending.append((index, pool.submit(_encode, image, scale)))
            while len(pending) > 2 * workers:
                done_index, future = pending.popleft()
                yield done_index, future.result()
        while pending:
            done_index, future = pending.popleft()
            yield done_index, future.result()
