"""Files written by real capture systems and tools (shared/data/real/README.md).

Expected values come from that README and from the files' own headers; the
force values are checked to 0.1 N because ezc3d computes them from scaled
analog counts in float32.
"""

from __future__ import annotations

import numpy as np
import pytest

from skijump.ingest import (
    read_c3d_markers,
    read_c3d_platforms,
    read_kinovea_text,
    read_kinovea_xml,
    read_mot,
    read_trc,
)

C3D_FILES = {
    # file: markers, frames, marker rate, analog channels, analog rate, first frame
    "c3d/Qualisys.c3d": (55, 340, 200.0, 69, 2000.0, 704),
    "c3d/Eb015pi.c3d": (26, 450, 50.0, 16, 200.0, 0),
    "c3d/pc_real.c3d": (36, 89, 50.0, 16, 200.0, 0),
}


@pytest.mark.parametrize("name", sorted(C3D_FILES))
def test_c3d_markers(real_file, name):
    points, frames, rate, _, _, first = C3D_FILES[name]
    data, meta = read_c3d_markers(real_file(name))
    assert meta["point_count"] == points == len(data) == len(meta["labels"])
    assert meta["frame_count"] == frames
    assert meta["rate_hz"] == rate
    assert meta["units"] == "mm"
    assert meta["first_frame"] == first
    assert all(v.shape == (frames, 3) for v in data.values())


@pytest.mark.parametrize("name", sorted(C3D_FILES))
def test_c3d_platforms(real_file, name):
    _, frames, rate, channels, analog_rate, _ = C3D_FILES[name]
    platforms, meta = read_c3d_platforms(real_file(name))
    assert meta["analog_channel_count"] == channels
    assert meta["analog_rate_hz"] == analog_rate
    assert meta["platform_count"] == len(platforms) == 2
    assert meta["platform_types"] == (2, 2)
    assert meta["force_units"] == ("N", "N")
    samples = frames * int(analog_rate / rate)
    assert all(p["force_n"].shape == (samples, 3) for p in platforms)


def test_qualisys_values(real_file):
    data, meta = read_c3d_markers(real_file("c3d/Qualisys.c3d"))
    assert meta["labels"][:4] == ("L_IAS", "L_IPS", "R_IPS", "R_IAS")
    np.testing.assert_allclose(data["L_IAS"][0], [-220.1226, 306.4248, 846.3361], atol=1e-3)
    platforms, pmeta = read_c3d_platforms(real_file("c3d/Qualisys.c3d"))
    assert pmeta["analog_units"][0] == "V"
    assert np.nanmax(platforms[0]["force_n"][:, 2]) == pytest.approx(808.43, abs=0.1)


def test_c3d_org_sample1_integer_storage(real_file):
    """Eb015pi: integer storage scaled by GEN_SCALE; analog units 'nt' / 'ntmm'."""
    data, meta = read_c3d_markers(real_file("c3d/Eb015pi.c3d"))
    assert meta["labels"][:3] == ("RFT1", "RFT2", "RFT3")
    np.testing.assert_allclose(data["RFT1"][0], [248.5833, 226.8333, 37.4167], atol=1e-3)
    platforms, pmeta = read_c3d_platforms(real_file("c3d/Eb015pi.c3d"))
    assert pmeta["analog_units"][:4] == ("nt", "nt", "nt", "ntmm")
    assert np.nanmax(platforms[0]["force_n"][:, 2]) == pytest.approx(838.56, abs=0.1)


def test_c3d_org_sample2_invalid_points_are_nan(real_file):
    data, _ = read_c3d_markers(real_file("c3d/pc_real.c3d"))
    assert np.all(np.isnan(data["RFT1"][0]))
    assert np.isfinite(data["RFT1"]).any()


def test_trc(real_file):
    data, meta = read_trc(real_file("opensim/subject01_walk1.trc"))
    assert meta["rate_hz"] == 60.0
    assert meta["units"] == "mm"
    assert meta["NumFrames"].strip() == "151"  # space-padded in the file
    assert len(meta["labels"]) == len(data) == 41
    assert meta["labels"][:3] == ("R.ASIS", "L.ASIS", "V.Sacral")
    assert meta["labels"][-1] == "Top.Head"
    np.testing.assert_array_equal(meta["frame"], np.arange(1, 152))
    assert meta["time_s"][-1] == pytest.approx(2.5)
    np.testing.assert_allclose(data["R.ASIS"][0], [617.24762, 1055.27502, 170.78198])
    assert all(v.shape == (151, 3) for v in data.values())


def test_mot(real_file):
    data, meta = read_mot(real_file("opensim/subject01_walk1_grf.mot"))
    assert meta["version"] == "1"
    assert meta["row_count"] == len(data) == 1501
    assert meta["rate_hz"] == pytest.approx(600.0)
    assert data.shape[1] == 19  # two plates: force, point, torque each
    assert list(data.columns[:3]) == ["time", "ground_force_vx", "ground_force_vy"]
    assert "1_ground_force_vy" in data.columns
    assert data["ground_force_vy"].iloc[0] == pytest.approx(745.4661142)
    assert data["ground_force_vy"].max() == pytest.approx(804.859797)


def test_kinovea_text(real_file):
    data, meta = read_kinovea_text(real_file("kinovea/pas_camera_01.txt"))
    assert meta["labels"] == ("métatarses", "tarse", "jarret", "hanche", "pointe dos")
    assert set(meta["sample_counts"].values()) == {100}
    assert meta["rate_hz"] == pytest.approx(120.0)  # times truncated to 1 ms
    np.testing.assert_allclose(data["métatarses"][0], [0.0, 77.20, -21.97])  # ',' decimals
    np.testing.assert_allclose(data["tarse"][0], [0.0, 120.68, 30.90])


def test_kinovea_xml(real_file):
    data, meta = read_kinovea_xml(real_file("kinovea/box_jump.xml"))  # BOM, CRLF
    assert meta["units"] == "cm"
    assert len(meta["labels"]) == 9
    assert meta["labels"][:3] == ("Hanche", "Genou", "Malleole")
    counts = meta["sample_counts"]
    assert counts["Coude"] == 30 and {counts[k] for k in counts if k != "Coude"} == {29}
    np.testing.assert_allclose(data["Hanche"][:2], [[0.0, 209.34, 64.55], [0.04, 207.03, 55.31]])
    assert data["Hanche"][3, 0] == data["Hanche"][4, 0] == pytest.approx(0.12)  # the duplicate
