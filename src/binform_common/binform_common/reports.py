"""What a node's process tells the launcher (ROS-free): one JSON object per line on its
standard output, after :data:`PREFIX`, beside the log lines a user reads.

Kinds and their fields (``binform_sim.run.launcher`` reads them back):

- ``started`` (plant sim): ``steps``, once every node is ready;
- ``progress`` (plant sim): ``done`` and ``total`` samples;
- ``finished`` (plant sim): ``done`` samples in ``wall_s`` s of its loop;
- ``stall``: no progress for ``after_s`` s, waiting for ``topics``;
- ``resumed``: a stall ended after ``seconds``;
- ``not_running``: the process itself did not run for ``seconds`` (paused, starved);
- ``realtime``: each timed node's statistics (``nodes``: name -> statistics);
- ``unwritable`` (recorder): the bag ``file`` could not be written (``errno``, ``error``:
  a full disk, a removed or read-only directory);
- ``resources``: the process's ``cpu_s`` and peak resident memory ``maxrss_kb``, at its end.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

PREFIX = "report: "


def report_line(kind: str, **fields: Any) -> str:
    """The line of one report (NaN and infinities, e.g. no age yet, as null)."""
    return PREFIX + json.dumps({"kind": kind, **finite(fields)}, allow_nan=False)


def report(kind: str, **fields: Any) -> None:
    """Print one report on standard output, flushed (the launcher reads it at once)."""
    print(report_line(kind, **fields), file=sys.stdout, flush=True)


def parse_report(line: str) -> dict[str, Any] | None:
    """The report a line carries (its ``kind`` and fields), None for any other line."""
    if not line.startswith(PREFIX):
        return None
    try:
        value = json.loads(line[len(PREFIX) :])
    except ValueError:
        return None
    return value if isinstance(value, dict) and isinstance(value.get("kind"), str) else None


def finite(value: Any) -> Any:
    """``value`` with every NaN or infinity (in nested dicts) replaced by None."""
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
