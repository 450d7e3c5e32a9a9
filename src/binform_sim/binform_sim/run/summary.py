"""What a run says of itself: ``run.json`` (``binform run``) and metrics.json's ``run``
(``binform reference``), one typed record each, written whole or not at all and read back
through the same types (docs/reference/run-files.md names every key)."""

from __future__ import annotations

import dataclasses
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from binform_common import files

# The attribute whose JSON key is a Python builtin's name.
_KEYS = {"changes": "set"}


@dataclass(kw_only=True)
class RunInfo:
    """What every run records: what ran and how fast. A reference run's whole record."""

    kind: str  # "reference", "distributed" or "distributed-realtime"
    scenario: str  # the scenario's name
    dt: float  # s; in realtime mode the plant's period
    duration: float  # simulated s
    steps: int
    changes: list[str] = field(default_factory=list)  # the --set PATH=VALUE of this run
    wall_time_s: float
    steps_per_s: float | None  # None in realtime mode
    # Keys left out of the JSON while they are None (the ones that only some runs have).
    OPTIONAL: ClassVar[frozenset[str]] = frozenset()

    def to_json(self) -> dict[str, Any]:
        """The record as JSON values, under run.json's keys."""
        return {
            _KEYS.get(f.name, f.name): getattr(self, f.name)
            for f in dataclasses.fields(self)
            if not (f.name in self.OPTIONAL and getattr(self, f.name) is None)
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RunInfo:
        """The record of ``data`` (run.json or metrics.json's ``run``): a RunSummary for a
        ``binform run``. Keys it does not know (a later binform's) are left out; ValueError
        names a key it lacks."""
        kind = RunSummary if str(data.get("kind", "")).startswith("distributed") else RunInfo
        values = {}
        for f in dataclasses.fields(kind):
            key = _KEYS.get(f.name, f.name)
            if key in data:
                values[f.name] = data[key]
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ValueError(f"no {key!r}")
        return kind(**values)


@dataclass(kw_only=True)
class RunSummary(RunInfo):
    """run.json: what a ``binform run`` did, filled by the launcher (run.launcher)."""

    domain_id: int
    namespace: str = "/"  # the ROS namespace of its nodes and topics (--namespace)
    placement: dict[str, list[str]]  # process -> the nodes it hosts
    pace: float | None = None
    exit_codes: dict[str, int | None]
    external: list[str]
    added_nodes_exit_codes: dict[str, int | None]
    interrupted: bool
    failed: list[str]
    killed_after_stop: list[str]
    teardown_hung: list[str] = field(default_factory=list)  # exit 1 from rclpy's teardown only
    departed: list[str] | None = None  # realtime mode only
    startup_s: float | None
    plant_wall_s: float | None
    steps_done: int
    steps_done_from: str = "plant progress (a lower bound)"  # or "bag"
    cpu_s: dict[str, float]
    peak_rss_mb: dict[str, float]
    removed_shm_segments: int
    stalls_s: dict[str, list[float]]
    not_running_s: dict[str, list[float]]
    stalls_waited_on: list[str]
    unwritten_logs: list[str]
    bag_recovered: bool | None = None  # set when the recorder died
    unwritable: dict[str, Any] | None = None  # the bag could not be written: file, errno, error
    view: dict[str, Any] | None = None  # --view: url, exit_code
    mode: str | None = None  # realtime mode: "realtime", its rates and timing
    rates: dict[str, float] | None = None
    achieved_real_time_factor: float | None = None
    realtime: dict[str, Any] | None = None
    analysis_s: float | None = None  # absent with --no-analysis
    OPTIONAL: ClassVar[frozenset[str]] = frozenset(
        {
            "pace",
            "departed",
            "bag_recovered",
            "unwritable",
            "view",
            "mode",
            "rates",
            "achieved_real_time_factor",
            "realtime",
            "analysis_s",
        }
    )


def read_run_info(path: Path) -> RunInfo:
    """The record in ``path`` (run.json): OSError if it cannot be read, ValueError (naming
    the file) if it is not one."""
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, dict):
            raise ValueError("not a JSON object")
        return RunInfo.from_json(data)
    except (ValueError, TypeError) as exc:  # JSONDecodeError is a ValueError
        raise ValueError(f"{path} is not a run record: {exc}") from exc


def read_summary(run_dir: Path) -> RunSummary:
    """DIR/run.json of a ``binform run``; OSError or ValueError as :func:`read_run_info`."""
    info = read_run_info(Path(run_dir) / "run.json")
    if not isinstance(info, RunSummary):
        raise ValueError(f"{run_dir}/run.json is not a binform run's (kind {info.kind!r})")
    return info


def unsaved_summary(out: Path, summary: RunInfo) -> str | None:
    """DIR/run.json written, whole or not at all; the error line if it cannot be (None if
    it is written)."""
    try:
        files.write_text(out / "run.json", json.dumps(summary.to_json(), indent=2) + "\n")
    except OSError as exc:
        return files.cannot_write(exc, out / "run.json")
    return None


def save_summary(out: Path, summary: RunInfo) -> bool:
    """DIR/run.json, whole or not at all; False (and one line) if it cannot be written."""
    if (line := unsaved_summary(out, summary)) is not None:
        print(line, file=sys.stderr)
        return False
    return True
