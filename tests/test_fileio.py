"""Atomic writes: all or nothing, and ordinary permissions."""

import os
import stat

import pytest

from gcs_planner.fileio import write_bytes_atomic, write_text_atomic


def test_writes_the_text_with_lf_endings_unchanged(tmp_path):
    target = tmp_path / "a.txt"
    write_text_atomic(target, "one\ntwo\n")
    assert target.read_bytes() == b"one\ntwo\n"


def test_new_file_gets_umask_permissions_and_existing_file_keeps_its_own(tmp_path):
    umask = os.umask(0o022)
    try:
        new = tmp_path / "new.txt"
        write_text_atomic(new, "x")
        assert stat.S_IMODE(new.stat().st_mode) == 0o644
        kept = tmp_path / "kept.txt"
        kept.write_text("old")
        kept.chmod(0o640)
        write_text_atomic(kept, "new")
        assert stat.S_IMODE(kept.stat().st_mode) == 0o640 and kept.read_text() == "new"
    finally:
        os.umask(umask)


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "mission.plan"
    target.write_text("old")

    with pytest.raises(TypeError):
        write_bytes_atomic(target, "not bytes")  # type: ignore[arg-type]
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["mission.plan"]


def test_a_missing_folder_is_bad_input_naming_the_file(tmp_path):
    from gcs_planner.errors import InputError

    target = tmp_path / "absent" / "x.plan"
    with pytest.raises(InputError, match="cannot write here") as info:
        write_text_atomic(target, "x")
    assert info.value.path == str(target)


def test_a_folder_in_place_of_the_file_is_bad_input(tmp_path):
    from gcs_planner.errors import InputError

    (tmp_path / "x.plan").mkdir()
    with pytest.raises(InputError, match="cannot write here"):
        write_text_atomic(tmp_path / "x.plan", "x")
    assert [p.name for p in tmp_path.iterdir()] == ["x.plan"]
