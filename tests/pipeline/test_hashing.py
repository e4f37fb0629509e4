"""The input hash: content, names, settings and version count; the folder's location does not."""

import shutil

from hypothesis import given, settings
from hypothesis import strategies as st

from skijump.pipeline.hashing import input_hash


def _folder(tmp_path, name, files):
    folder = tmp_path / name
    for relative, data in files.items():
        (folder / relative).parent.mkdir(parents=True, exist_ok=True)
        (folder / relative).write_bytes(data)
    return folder


def test_same_files_elsewhere_give_the_same_hash(tmp_path):
    a = _folder(tmp_path, "a", {"session.toml": b"x = 1\n", "sub/points.csv": b"1,2\n"})
    b = tmp_path / "elsewhere" / "b"
    shutil.copytree(a, b)
    assert input_hash(a) == input_hash(b)
    assert input_hash(a).startswith("sha256:") and len(input_hash(a)) == 7 + 64


def test_content_names_settings_and_version_all_count(tmp_path):
    a = _folder(tmp_path, "a", {"session.toml": b"x = 1\n", "points.csv": b"1,2\n"})
    base = input_hash(a, settings={"results_format": 1}, version="1.0")
    (a / "points.csv").write_bytes(b"1,3\n")
    changed_content = input_hash(a, settings={"results_format": 1}, version="1.0")
    (a / "points.csv").rename(a / "points2.csv")
    renamed = input_hash(a, settings={"results_format": 1}, version="1.0")
    (a / "notes.txt").write_bytes(b"")
    added = input_hash(a, settings={"results_format": 1}, version="1.0")
    other_settings = input_hash(a, settings={"results_format": 2}, version="1.0")
    other_version = input_hash(a, settings={"results_format": 1}, version="1.1")
    hashes = [base, changed_content, renamed, added, other_settings, other_version]
    assert len(set(hashes)) == len(hashes)


def test_moving_bytes_between_files_changes_the_hash(tmp_path):
    # "ab" + "c" and "a" + "bc" must not collide (names and contents are framed).
    a = _folder(tmp_path, "a", {"f1": b"ab", "f2": b"c"})
    b = _folder(tmp_path, "b", {"f1": b"a", "f2": b"bc"})
    assert input_hash(a) != input_hash(b)


@settings(max_examples=30, deadline=None)
@given(st.binary(max_size=64), st.binary(max_size=64))
def test_hash_equal_exactly_when_content_equal(tmp_path_factory, first, second):
    root = tmp_path_factory.mktemp("h")
    a = _folder(root, "a", {"session.toml": first})
    b = _folder(root, "b", {"session.toml": second})
    assert (input_hash(a) == input_hash(b)) == (first == second)
