"""Film frames from the sample's video: one decoder thread, the pixels of a default decode."""

from pathlib import Path

import cv2
import numpy as np

from skijump.ingest.video import probe_video
from skijump.viz.video import DECODER_THREADS, _open, iter_frames, read_frame

FILM = Path(__file__).resolve().parents[2] / "sample_data" / "li-baoquan-k45" / "film.mp4"


def _default_decode(path):
    capture = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, image = capture.read()
        if not ok:
            break
        frames.append(image)
    capture.release()
    return frames


def test_the_film_is_decoded_on_one_thread():
    capture = _open(probe_video(FILM))
    try:
        assert capture.get(cv2.CAP_PROP_N_THREADS) == DECODER_THREADS == 1
    finally:
        capture.release()


def test_frames_are_those_of_a_default_decode_in_any_order_of_indices():
    video = probe_video(FILM)
    expected = _default_decode(FILM)
    assert len(expected) == video.frame_count
    wanted = np.array([40, 3, 3, -1, 72, 0], dtype=np.int64)
    got = list(iter_frames(video, wanted))
    assert [index for index, _ in got] == [0, 3, 40, 72]  # sorted, repeats and -1 dropped
    for index, image in got:
        np.testing.assert_array_equal(image, expected[index])
    np.testing.assert_array_equal(read_frame(video, 40), expected[40])
    assert read_frame(video, video.frame_count) is None  # past the end: a warning, no frame
