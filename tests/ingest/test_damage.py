"""Random damage to the CSV, DLTdv and TOML files: always a SessionError or the right record.

Properties, for every file and damage:

- reading ends in a :class:`SessionError` or a :class:`Session`, never another exception;
- damage that cannot form a number (letters, punctuation, control bytes) gives a
  SessionError or exactly the undamaged record (it fell in a comment or the
  header block);
- layout changes that keep the content (a BOM, CRLF, columns in another order)
  give exactly the undamaged record;
- truncation gives a SessionError or the undamaged record's first rows (a cut
  inside the last number is indistinguishable from a shorter number: the one
  row that may differ is the last).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ingest_factory import dltdv_spec, dump_toml, valid_spec

from skijump.core.records import Session
from skijump.errors import SessionError
from skijump.ingest import read_session

SPECS = {"film_points.csv": valid_spec(), "force_plate.csv": valid_spec(),
         "xypts.csv": dltdv_spec()[0], "calibration.csv": valid_spec()}
TARGETS = sorted(SPECS)
FUZZ = settings(max_examples=40, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _read(spec, replace: dict[str, bytes]) -> Session | SessionError:
    with tempfile.TemporaryDirectory() as folder:
        root = spec.write(Path(folder) / "s")
        for name, content in replace.items():
            (root / name).write_bytes(content)
        try:
            return read_session(root)
        except SessionError as error:
            assert str(error).startswith(str(root)) or error.file is not None
            return error


def _original(name: str) -> bytes:
    content = SPECS[name].files[name]
    return content.encode() if isinstance(content, str) else content


BASELINE = {name: _read(SPECS[name], {}) for name in TARGETS}


def _same(a: Session, b: Session, *, rows: slice = slice(None)) -> bool:
    fa, fb = a.film, b.film
    if not np.array_equal(fa.frame[rows], fb.frame[rows]):
        return False
    return np.allclose(fa.position_m[rows], fb.position_m[rows], equal_nan=True, atol=0) and \
        np.array_equal(a.force.normal_n, b.force.normal_n, equal_nan=True) and \
        np.array_equal(a.force.time_s, b.force.time_s)


def test_baselines_read():
    assert all(isinstance(r, Session) for r in BASELINE.values())


@FUZZ
@given(name=st.sampled_from(TARGETS), data=st.data())
def test_any_junk_bytes_give_an_error_or_a_record(name, data):
    original = _original(name)
    at = data.draw(st.integers(0, len(original)))
    junk = data.draw(st.binary(min_size=1, max_size=8))
    result = _read(SPECS[name], {name: original[:at] + junk + original[at:]})
    assert isinstance(result, Session | SessionError)


NON_NUMERIC = st.text(alphabet="ghjkmopqrstuvwxyzGHJKMOPQRSTUVWXYZ!?@$%&*()[]{}<>|~^'\"\x01\x7f",
                      min_size=1, max_size=6)


@FUZZ
@given(name=st.sampled_from(TARGETS), data=st.data())
def test_non_numeric_junk_is_refused_or_harmless(name, data):
    original = _original(name)
    at = data.draw(st.integers(0, len(original)))
    junk = data.draw(NON_NUMERIC).encode()
    result = _read(SPECS[name], {name: original[:at] + junk + original[at:]})
    assert isinstance(result, SessionError) or _same(result, BASELINE[name])


@FUZZ
@given(name=st.sampled_from(TARGETS), data=st.data())
def test_truncation_is_refused_or_a_prefix(name, data):
    original = _original(name)
    at = data.draw(st.integers(0, len(original) - 1))
    result = _read(SPECS[name], {name: original[:at]})
    if isinstance(result, Session):
        base = BASELINE[name]
        if name in ("film_points.csv", "xypts.csv"):
            n = len(result.film.frame)
            assert n <= len(base.film.frame)
            assert np.allclose(result.film.position_m[: n - 1], base.film.position_m[: n - 1],
                               equal_nan=True)
        elif name == "force_plate.csv":
            m = len(result.force.time_s)
            np.testing.assert_array_equal(result.force.normal_n[: m - 1],
                                          base.force.normal_n[: m - 1])


@pytest.mark.parametrize("name", TARGETS)
def test_empty_file(name):
    result = _read(SPECS[name], {name: b""})
    assert isinstance(result, SessionError)
    assert name in str(result) and "found no data" in str(result)


@pytest.mark.parametrize("name", TARGETS)
@pytest.mark.parametrize("encoding", ["utf-16", "utf-32"])
def test_wrong_encoding(name, encoding):
    result = _read(SPECS[name], {name: _original(name).decode().encode(encoding)})
    assert isinstance(result, SessionError)
    assert "expected UTF-8 text" in str(result) or "NUL byte" in str(result)


@pytest.mark.parametrize("name", TARGETS)
def test_latin1_header_is_refused(name):
    damaged = ("# Messgerät: Kistler\n" + _original(name).decode()).encode("latin-1")
    result = _read(SPECS[name], {name: damaged})
    assert isinstance(result, SessionError)
    assert "line 1: expected UTF-8 text, found byte 0xe4" in str(result)


@pytest.mark.parametrize("name", TARGETS)
@pytest.mark.parametrize("layout", ["bom", "crlf", "bom+crlf"])
def test_layout_changes_keep_the_record(name, layout):
    text = _original(name).decode()
    if "crlf" in layout:
        text = text.replace("\n", "\r\n")
    if "bom" in layout:
        text = "\ufeff" + text
    assert _same(_read(SPECS[name], {name: text.encode()}), BASELINE[name])


def _permuted(text: str, order: list[int], header_line: int) -> str:
    lines = text.splitlines()
    out = lines[:header_line]
    for line in lines[header_line:]:
        cells = line.split(",")
        out.append(",".join(cells[i] for i in order))
    return "\n".join(out) + "\n"


@FUZZ
@given(name=st.sampled_from(TARGETS), data=st.data())
def test_swapped_columns_keep_the_record(name, data):
    text = _original(name).decode()
    header_line = 4 if name == "force_plate.csv" else 0
    width = len(text.splitlines()[header_line].split(","))
    order = data.draw(st.permutations(range(width)))
    result = _read(SPECS[name], {name: _permuted(text, order, header_line).encode()})
    assert _same(result, BASELINE[name])


# --- session.toml --------------------------------------------------------------------------


def _leaves(table: dict, prefix: tuple = ()) -> list[tuple]:
    out = []
    for key, value in table.items():
        if isinstance(value, dict):
            out += _leaves(value, prefix + (key,))
        out.append(prefix + (key,))
    return out


LEAVES = _leaves(valid_spec().toml)
TOML_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
    st.text(max_size=12), st.lists(st.floats(-1e3, 1e3), max_size=10),
    st.dictionaries(st.sampled_from(["a", "knee", "file", "x"]), st.integers(), max_size=3))


@FUZZ
@given(path=st.sampled_from(LEAVES), value=TOML_VALUES)
def test_toml_values_of_any_type(path, value):
    """Any key set to any value (None: deleted): an error, or a record read the same way."""
    spec = valid_spec()
    table = spec.toml
    for key in path[:-1]:
        table = table[key]
    if value is None:
        del table[path[-1]]
    else:
        table[path[-1]] = value
    result = _read(spec, {})
    assert isinstance(result, Session | SessionError)


@FUZZ
@given(data=st.data())
def test_toml_bytes_damage(data):
    spec = valid_spec()
    original = dump_toml(spec.toml).encode()
    at = data.draw(st.integers(0, len(original)))
    kind = data.draw(st.sampled_from(["truncate", "junk", "non-numeric"]))
    if kind == "truncate":
        damaged = original[:at]
    elif kind == "junk":
        damaged = original[:at] + data.draw(st.binary(min_size=1, max_size=6)) + original[at:]
    else:
        damaged = original[:at] + data.draw(NON_NUMERIC).encode() + original[at:]
    result = _read(spec, {"session.toml": damaged})
    assert isinstance(result, Session | SessionError)
    if kind == "non-numeric" and isinstance(result, Session):
        base = BASELINE["film_points.csv"]
        assert result.athlete.body_mass_kg == base.athlete.body_mass_kg
        assert result.film.fps == base.film.fps


def test_toml_with_bom_and_crlf_reads_the_same():
    spec = valid_spec()
    text = "\ufeff" + dump_toml(spec.toml).replace("\n", "\r\n")
    assert _same(_read(spec, {"session.toml": text.encode()}), BASELINE["film_points.csv"])
