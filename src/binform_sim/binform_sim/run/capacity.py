"""Whether a run fits the machine's memory, before anything is started (ROS-free).

Peak resident memory measured with ``binform run`` (run.json peak_rss_mb, this machine,
rclpy + Fast DDS from PyPI): a process hosting one node ~70-74 MB; a component container
~84 MB plus ~2.3 MB per hosted node (20 agents: 130 MB, 50 agents: 199 MB); the recorder
~1 MB more per agent (its subscriptions and chunk buffer). The estimate rounds these up.
"""

from __future__ import annotations

from pathlib import Path

from binform_sim.run.plan import RECORDER

PROCESS_MB = 75.0  # one process with one node
HOSTED_NODE_MB = 2.5  # each further node in a container
RECORDER_PER_AGENT_MB = 1.0
USABLE_FRACTION = 0.8  # of MemAvailable: leave room for the page cache and the user's work


def memory_estimate_mb(placement: dict[str, list[str]], agents: int) -> float:
    """Peak resident memory of a run's processes (``placement``: process -> its nodes)."""
    total = 0.0
    for hosted in placement.values():
        total += PROCESS_MB + HOSTED_NODE_MB * (len(hosted) - 1)
        if RECORDER in hosted:
            total += RECORDER_PER_AGENT_MB * agents
    return total


def available_mb(meminfo: Path = Path("/proc/meminfo")) -> float | None:
    """MemAvailable of this machine, or None where /proc/meminfo does not say."""
    try:
        for line in meminfo.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) / 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def memory_problem(
    placement: dict[str, list[str]], agents: int, single: dict[str, list[str]], free_mb: float
) -> str | None:
    """Why the run does not fit in ``free_mb`` (None if it does); ``single`` is the same run
    in one container, offered as the way out when it fits."""
    need = memory_estimate_mb(placement, agents)
    if need <= USABLE_FRACTION * free_mb:
        return None
    alternative = memory_estimate_mb(single, agents)
    way_out = (
        f"--placement single needs about {alternative / 1024:.1f} GB"
        if alternative <= USABLE_FRACTION * free_mb and len(single) < len(placement)
        else "use fewer agents or a machine with more memory"
    )
    return (
        f"N = {agents} agents in {len(placement)} processes need about {need / 1024:.1f} GB "
        f"(~{PROCESS_MB:.0f} MB per process, measured), more than {USABLE_FRACTION:.0%} of the "
        f"{free_mb / 1024:.1f} GB available here; {way_out}"
    )
