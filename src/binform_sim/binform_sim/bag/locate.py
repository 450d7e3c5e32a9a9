"""Which bag a path names: a rosbag2 directory or a run directory's ``bag/``, opened with
rosbags, or the one that was never closed (for ``binform bag recover``); :class:`NotABag`
naming what to pass instead."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from binform_sim.bag import recovery


class NotABag(ValueError):
    """The path holds no readable rosbag2 bag; the message says what to pass instead."""


def resolve_bag(path: str | Path) -> Path:
    """The rosbag2 directory of PATH: PATH itself (it holds metadata.yaml) or PATH/bag (a run
    directory); NotABag otherwise, naming `binform bag recover` for a bag never closed."""
    path = Path(path)
    for candidate in (path, path / "bag"):
        if recovery.unclosed_files(candidate):
            raise NotABag(recovery.unclosed_problem(candidate))
        if (candidate / "metadata.yaml").is_file():
            return candidate
    if not path.exists():
        raise NotABag(
            f"{path} does not exist; pass a run directory (binform run --out DIR) "
            f"or its bag directory DIR/bag"
        )
    raise NotABag(
        f"{path} is neither a rosbag2 directory (no metadata.yaml) nor a run "
        f"directory (no bag/metadata.yaml)"
    )


def open_reader(bag: Path) -> Any:
    """An opened rosbags Reader, or NotABag naming why the bag cannot be read."""
    try:
        reader = Reader(bag)
        reader.open()
    except (ReaderError, OSError) as exc:
        raise NotABag(f"cannot read the bag {bag}: {exc}") from None
    return reader


def unclosed_bag(path: str | Path) -> Path:
    """The rosbag2 directory of PATH (itself or PATH/bag) that was never closed."""
    path = Path(path)
    for candidate in (path, path / "bag"):
        if recovery.unclosed_files(candidate):
            return candidate
    resolve_bag(path)  # raises NotABag naming what PATH is
    raise recovery.NothingToRecover(f"{path}: the bag was closed properly; nothing to recover")
