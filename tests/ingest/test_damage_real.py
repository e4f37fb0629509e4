"""Random damage to the real exports (TRC, MOT, Kinovea text and XML): a SessionError or data."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skijump.errors import SessionError
from skijump.ingest import read_kinovea_text, read_kinovea_xml, read_mot, read_trc

READERS = {
    "opensim/subject01_walk1.trc": read_trc,
    "opensim/subject01_walk1_grf.mot": read_mot,
    "kinovea/pas_camera_01.txt": read_kinovea_text,
    "kinovea/box_jump.xml": read_kinovea_xml,
}


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=st.sampled_from(sorted(READERS)), data=st.data())
def test_damaged_exports(real_data, name, data):
    original = (real_data / name).read_bytes()
    at = data.draw(st.integers(0, len(original)))
    kind = data.draw(st.sampled_from(["truncate", "junk", "delete"]))
    if kind == "truncate":
        damaged = original[:at]
    elif kind == "junk":
        damaged = original[:at] + data.draw(st.binary(min_size=1, max_size=8)) + original[at:]
    else:
        damaged = original[:at] + original[at + data.draw(st.integers(1, 200)):]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / Path(name).name
        path.write_bytes(damaged)
        try:
            READERS[name](path)
        except SessionError as error:
            assert str(error).startswith(str(path))
