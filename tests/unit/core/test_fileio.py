"""Atomic writes: all or nothing, and ordinary permissions."""

import errno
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


def test_below_a_file_is_bad_input_naming_the_file(tmp_path):
    from gcs_planner.errors import InputError

    (tmp_path / "README.md").write_text("x")
    target = tmp_path / "README.md" / "x.waypoints"
    with pytest.raises(InputError) as info:
        write_text_atomic(target, "x")
    assert str(info.value) == f"{target}: cannot write here: Not a directory"


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux /proc")
def test_an_unwritable_system_location_is_bad_input(tmp_path):
    from gcs_planner.errors import InputError

    with pytest.raises(InputError) as info:
        write_text_atomic("/proc/x/y.waypoints", "x")
    assert str(info.value) == "/proc/x/y.waypoints: cannot write here: No such file or directory"


def test_a_nul_in_the_name_is_bad_input(tmp_path):
    from gcs_planner.errors import InputError

    with pytest.raises(InputError, match="cannot write here: embedded null byte"):
        write_text_atomic(tmp_path / "a\0b.plan", "x")


@pytest.mark.parametrize(("code", "kind", "text"), [
    (errno.EROFS, "InputError", "cannot write here: Read-only file system"),
    (errno.EACCES, "InputError", "cannot write here: Permission denied"),
    (errno.ENOSPC, "OperationError", "write: writing {target} failed: No space left on device"),
    (errno.EDQUOT, "OperationError", "write: writing {target} failed: Disk quota exceeded"),
    (errno.EIO, "OperationError", "write: writing {target} failed: Input/output error"),
])
def test_each_errno_is_one_line_naming_the_file_and_keeps_the_old_file(tmp_path, monkeypatch,
                                                                      code, kind, text):
    # The kernel's answer at the last step is simulated: a real full disk or read-only mount
    # cannot be made in a test without root mounts.
    from gcs_planner import errors

    target = tmp_path / "m.plan"
    target.write_text("old")

    def fail(*args, **kwargs):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(os, "replace" if kind == "InputError" else "fsync", fail)
    with pytest.raises(getattr(errors, kind)) as info:
        write_text_atomic(target, "new")
    message = text.format(target=target)
    assert str(info.value) == (message if kind == "OperationError" else f"{target}: {message}")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["m.plan"]


def test_all_or_nothing_replaces_every_file_or_none(tmp_path):
    from gcs_planner.fileio import all_or_nothing

    a, b = tmp_path / "a.waypoints", tmp_path / "b.plan"
    a.write_text("old a")
    with all_or_nothing([a, b]) as (ta, tb):
        assert ta.suffix == ".waypoints" and tb.suffix == ".plan" and ta.parent == tmp_path
        ta.write_text("new a")
        tb.write_text("new b")
    assert (a.read_text(), b.read_text()) == ("new a", "new b")
    with pytest.raises(RuntimeError), all_or_nothing([a, b]) as (ta, tb):
        ta.write_text("newer a")
        raise RuntimeError("the second writer failed")
    assert (a.read_text(), b.read_text()) == ("new a", "new b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.waypoints", "b.plan"]


def test_all_or_nothing_puts_back_what_a_failed_rename_had_replaced(tmp_path):
    from gcs_planner.errors import InputError
    from gcs_planner.fileio import all_or_nothing

    a = tmp_path / "a.waypoints"
    a.write_text("old a")
    blocked = tmp_path / "dir.plan"
    blocked.mkdir()  # a folder where the second file should go: its rename fails
    (blocked / "x").write_text("keeps the folder non-empty")
    with pytest.raises(InputError, match=f"^{blocked}: cannot write here"), \
            all_or_nothing([a, blocked]) as (ta, tb):
        ta.write_text("new a")
        tb.write_text("new b")
    assert a.read_text() == "old a" and blocked.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.waypoints", "dir.plan"]
