"""Building blocks of ``tools/make_sample_data.py``: simulated jumps written as sessions.

- :mod:`.anthropometry` — segment parameters from published regression tables.
- :mod:`.simulate` — the physically consistent take-off (skis on the table, posture
  along smooth laws that extend faster towards the edge, centre of mass ballistic after
  the edge).
- :mod:`.camera` — the film's homography and digitising noise.
- :mod:`.writers` — one function per file a session holds.
- :mod:`.sessions` — the sample sessions, as data.
- ``tune.py`` — checks each session's plate-force shape, and the search that timed
  its technique.
"""
