"""skijump.ingest: a session folder in the formats labs have → one validated :class:`Session`.

:func:`read_session` is the stage's entry point. The lower-level readers return
``(data, metadata)`` in the file's own units, for use without a session.
"""

from skijump.ingest.c3d import read_c3d_markers, read_c3d_platforms
from skijump.ingest.kinovea import read_kinovea_text, read_kinovea_xml
from skijump.ingest.opensim import read_mot, read_trc
from skijump.ingest.session import read_session

__all__ = [
    "read_session",
    "read_c3d_markers",
    "read_c3d_platforms",
    "read_trc",
    "read_mot",
    "read_kinovea_text",
    "read_kinovea_xml",
    "read_problem",
]
from skijump.ingest.problem import read_problem as read_problem  # noqa: E402  (problem.toml)
