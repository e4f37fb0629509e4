"""recording.rrd, read back with Rerun's own reader."""

from collections import defaultdict

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from viz_synthetic import FRAMES, OPTIMAL_FINAL_DEG, TAKEOFF_START_FRAME

from skijump.errors import ConfigError, DataFileError
from skijump.viz import recording, write_recording
from skijump.viz.scene import build_scene

ENTITIES = {
    "/film/video", "/film/filmed/bones", "/film/filmed/joints", "/film/optimal/bones",
    "/film/optimal/joints", "/film/legend",
    "/posture/filmed/bones", "/posture/filmed/joints", "/posture/optimal/bones",
    "/posture/optimal/joints", "/posture/legend",
    *(f"/curves/velocity/{who}/{v}" for who in ("filmed", "optimal") for v in ("v1", "v2", "v")),
    *(f"/curves/posture/{who}/{j}" for who in ("filmed", "optimal")
      for j in ("ankle", "knee", "hip", "neck")),
    "/curves/force/measured", "/curves/force/fitted", "/curves/force/optimal",
    "/stages", "/summary",
}


def read_rrd(path):
    """``{entity: [record batches of its temporal chunks]}`` and the static entities."""
    reader = rr.chunk.RrdReader(path)
    temporal, static = defaultdict(list), set()
    for chunk in reader.stream():
        if chunk.is_static:
            static.add(chunk.entity_path)
        else:
            temporal[chunk.entity_path].append(chunk.to_record_batch())
    return reader, temporal, static


def column(batches, name):
    return pa.concat_arrays([b.column(name).combine_chunks() if isinstance(b.column(name),
                             pa.ChunkedArray) else b.column(name) for b in batches])


def seconds(array):
    return np.asarray(array.cast(pa.int64()).to_numpy(zero_copy_only=False)) / 1e9


@pytest.fixture
def rrd(records, tmp_path):
    path = tmp_path / "out" / "recording.rrd"
    write_recording(path, *records, strict=True)
    return path


def test_recording_holds_every_entity_and_a_blueprint(rrd):
    reader, temporal, static = read_rrd(rrd)
    assert ENTITIES <= set(temporal) | static
    assert len(reader.blueprints()) == 1
    assert [r.application_id for r in reader.recordings()] == ["skijump"]


def test_every_film_frame_is_logged_on_both_timelines(rrd):
    _, temporal, _ = read_rrd(rrd)
    video = [b for b in temporal["/film/video"] if "EncodedImage:blob" in b.schema.names]
    assert sum(b.num_rows for b in video) == FRAMES
    frames = np.sort(column(video, "frame").to_numpy())
    assert frames.tolist() == list(range(FRAMES))
    t = np.sort(seconds(column(video, "takeoff_time")))
    assert t[0] == pytest.approx(-TAKEOFF_START_FRAME / 100.0)
    assert t[-1] == pytest.approx((FRAMES - 1 - TAKEOFF_START_FRAME) / 100.0)
    assert sum(b.num_rows for b in temporal["/film/filmed/joints"]) == FRAMES
    blob = column(video, "EncodedImage:blob")[0].as_py()[0]  # one blob per row
    assert bytes(blob[:2]) == b"\xff\xd8"  # JPEG


def test_film_and_figures_carry_the_follow_shift(rrd, records):
    scene = build_scene(*records)
    _, temporal, _ = read_rrd(rrd)
    for path in ("/film/video", "/film/filmed", "/film/optimal"):
        batches = [b for b in temporal[path] if "Transform3D:translation" in b.schema.names]
        frames = column(batches, "frame").to_numpy()
        shift = np.array(column(batches, "Transform3D:translation").to_pylist())[:, 0, :2]
        rows = np.searchsorted(scene.frame, frames)
        assert shift == pytest.approx(scene.follow_shift_px[rows])


def test_optimal_knee_at_the_last_stage_is_the_solution(rrd, records):
    _, _, solution = records
    _, temporal, _ = read_rrd(rrd)
    knee = temporal["/curves/posture/optimal/knee"]
    t = seconds(column(knee, "takeoff_time"))
    values = np.concatenate(column(knee, "Scalars:scalars").to_pylist())
    last = np.argmax(t)
    assert t[last] == pytest.approx(solution.time_s[-1])
    assert values[last] == pytest.approx(np.degrees(solution.posture_rad[-1, 1]))
    assert values[last] == pytest.approx(OPTIMAL_FINAL_DEG[1])
    assert len(values) == solution.time_s.shape[0]


def test_recording_without_video_has_figures_but_no_frames(records_without_video, tmp_path):
    path = tmp_path / "recording.rrd"
    write_recording(path, *records_without_video, strict=True)
    _, temporal, static = read_rrd(path)
    assert "/film/video" not in set(temporal) | static
    assert sum(b.num_rows for b in temporal["/film/optimal/joints"]) == FRAMES


def test_rerun_off_is_refused_not_silently_empty(records, tmp_path, monkeypatch):
    monkeypatch.setenv("RERUN", "off")
    path = tmp_path / "recording.rrd"
    with pytest.raises(ConfigError, match="RERUN=off in the environment disables"):
        write_recording(path, *records)
    assert not path.exists()


def test_a_failed_write_leaves_no_file(records, tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(recording, "log_scene", boom)
    path = tmp_path / "recording.rrd"
    with pytest.raises(RuntimeError, match="disk full"):
        write_recording(path, *records)
    assert not [p.name for p in tmp_path.iterdir() if p.suffix in {".rrd", ".tmp"}]


def test_an_unreadable_video_is_named(records, tmp_path):
    from dataclasses import replace

    session, fit, solution = records
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(b"not a video")
    session = replace(session, video=replace(session.video, path=broken))
    with pytest.raises(DataFileError, match=r"broken\.mp4: OpenCV could not open the video"):
        write_recording(tmp_path / "recording.rrd", session, fit, solution)
    assert not (tmp_path / "recording.rrd").exists()
