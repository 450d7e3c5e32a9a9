"""binform_common.files: a file written whole or not at all, and the line a refused write
is told in (the full-disk behaviour of every verb: tests/integration/test_full_disk.py)."""

from __future__ import annotations

import errno

import pytest

from binform_common import files


def test_a_write_that_fails_leaves_the_earlier_file_and_no_temporary(tmp_path):
    path = tmp_path / "metrics.json"
    files.write_text(path, "old")
    with pytest.raises(OSError) as raised, files.replaced(path) as temporary:
        temporary.write_text("half")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert raised.value.filename == str(path)  # the file asked for, not the temporary one
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]
    files.write_text(path, "new")
    assert path.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_the_temporary_name_is_hidden_and_keeps_the_suffix(tmp_path):
    assert files.temporary_name(tmp_path / "fig1.png") == tmp_path / ".fig1.tmp.png"


@pytest.mark.parametrize(
    ("code", "fix"),
    [
        (errno.ENOSPC, "free space, then run it"),
        (errno.EDQUOT, "free space, then run it"),
        (errno.EROFS, "give a writable place, then run it"),
        (errno.EACCES, "give a place you may write, then run it"),
    ],
)
def test_the_line_names_the_file_the_cause_and_the_way_back(code, fix):
    exc = OSError(code, "reason", "/out/x.csv")
    assert (
        files.cannot_write(exc, "/out", "run it")
        == f"error: cannot write /out/x.csv: reason; {fix}"
    )


def test_a_reserve_takes_its_room_until_released(tmp_path):
    reserve = tmp_path / ".reserve"
    assert files.reserve(reserve, 64 * 1024)
    assert reserve.stat().st_blocks * 512 >= 64 * 1024
    files.release(reserve)
    assert not reserve.exists()
