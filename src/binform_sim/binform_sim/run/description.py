"""A launch description: what a run starts, in the spirit of ROS 2's ``launch`` (which PyPI
does not ship). ``binform run`` builds one from its command line; a launch script builds one
in Python, changes it, and hands it to :func:`binform_sim.launch.launch`::

    from binform_sim.launch import LaunchDescription, launch

    run = LaunchDescription.from_scenario("config/paper/a_leader_only.yaml", out="runs/a")
    run.override("agent_3", timeout_s=60.0)            # one node's parameters
    run.add_node("monitor", [sys.executable, "monitor.py"], {"period_s": 1.0})
    run.external("agent_2")                            # started by hand: the run waits
    sys.exit(launch(run))

Nodes of the loop (agents, coarse sensor, plant sim, recorder) are the lockstep peers the
plant sim waits for; nodes added with :meth:`add_node` are outside the loop: started with the
run's environment before it (its first step waits until they are on the ROS graph), stopped
(SIGINT) after it, and their exit does not decide the run's. An external node is not
started: its parameters file and a script with the exact command are written, the command
is printed, and the run waits for it at start-up.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from binform_common import topics
from binform_common.parameters import Flat
from binform_sim.run.plan import (
    CONTAINER_MODULE,
    PLANT,
    RunOptions,
    class_of,
    module_of,
    node_parameters,
    processes,
)
from binform_sim.scenario.model import Scenario
from binform_sim.scenario.overrides import changes, load_changed


class DescriptionError(ValueError):
    """A launch description that cannot run; the message names the node and the fix."""


@dataclass
class NodeSpec:
    """One node of a run: how it is started and the ``ros__parameters`` it gets."""

    name: str
    parameters: Flat
    command: list[str] | None = None  # None: a binform node (python -m its module)
    external: bool = False  # started by the user, not by the launcher

    @property
    def in_loop(self) -> bool:
        """A lockstep peer of the plant sim (a binform node), not an added one."""
        return self.command is None

    def argv(self, params_file: Path, namespace: str = topics.ROOT) -> list[str]:
        """The command that starts this node alone, with its parameters file, in the run's
        namespace (``-r __ns:=``, as ROS 2 launch's PushRosNamespace gives it)."""
        ros_args = ["--ros-args", "-r", f"__node:={self.name}"]
        if namespace != topics.ROOT:
            ros_args += ["-r", f"__ns:={namespace}"]
        ros_args += ["--params-file", str(params_file)]
        if self.command is None:
            return [sys.executable, "-m", module_of(self.name), *ros_args]
        return [*self.command, *ros_args]


@dataclass
class LaunchDescription:
    """A run: the scenario, the options, and every node with its parameters."""

    scenario: Scenario
    scenario_text: str
    options: RunOptions
    nodes: dict[str, NodeSpec] = field(default_factory=dict)
    overwrite: bool = False
    tolerance: float = 0.05
    changes: tuple[str, ...] = ()  # the fields changed from the file's (PATH=VALUE)

    @classmethod
    def from_scenario(
        cls,
        scenario: str | Path,
        out: str | Path,
        set: Mapping[str, Any] | Sequence[str] = (),
        **options: Any,
    ) -> LaunchDescription:
        """The run of a scenario file as ``binform run FILE --out OUT`` would make it;
        ``set``: fields to change, ``{"time.duration": 5}`` or ``["time.duration=5"]`` (as
        ``--set``); ``options``: fields of :class:`RunOptions` (placement, record,
        timeout_s, ...) and ``overwrite``, ``tolerance``. ScenarioError for an invalid file
        or change."""
        extra = {k: options.pop(k) for k in ("overwrite", "tolerance") if k in options}
        loaded, text = load_changed(scenario, set)
        return cls.of(
            loaded, text, RunOptions(Path(out), **options), changes=tuple(changes(set)), **extra
        )

    @classmethod
    def of(
        cls, scenario: Scenario, text: str, options: RunOptions, **extra: Any
    ) -> LaunchDescription:
        """The run of a loaded scenario (its text is what the bag will hold)."""
        description = cls(scenario, text, options, **extra)
        for name, params in node_parameters(scenario, options, text).items():
            description.nodes[name] = NodeSpec(name, params)
        return description

    # -- changing it ---------------------------------------------------------------------
    def node(self, name: str) -> NodeSpec:
        if name not in self.nodes:
            raise DescriptionError(
                f"this run has no node {name!r} (its nodes: {', '.join(self.nodes)})"
            )
        return self.nodes[name]

    def override(self, name: str, **parameters: Any) -> None:
        """Change parameters of node ``name``; only parameters it has (a typo is an error)."""
        node = self.node(name)
        unknown = sorted(set(parameters) - set(node.parameters))
        if unknown and node.in_loop:
            raise DescriptionError(
                f"{name} has no parameter {', '.join(unknown)} (its parameters: "
                f"{', '.join(sorted(node.parameters))})"
            )
        node.parameters.update(parameters)

    def add_node(
        self,
        name: str,
        command: list[str],
        parameters: Flat | None = None,
        awaited: bool = True,
    ) -> NodeSpec:
        """A node of your own, outside the loop (a monitor, a logger, a bridge). Awaited: the
        plant sim's first step waits (startup_timeout_s at most) until node ``name`` is on
        the ROS graph, so that however slowly it starts it misses at most the first steps
        (its subscriptions match moments after its node is seen); False for a process that
        is not a ROS node named ``name``."""
        if name in self.nodes:
            raise DescriptionError(f"this run already has a node {name!r}")
        if not command:
            raise DescriptionError(f"add_node({name!r}): give the command that starts it")
        self.nodes[name] = NodeSpec(name, dict(parameters or {}), list(command))
        if awaited:
            plant = self.node(PLANT).parameters
            plant["observers"] = [*plant.get("observers", []), name]
        return self.nodes[name]

    def external(self, *names: str) -> None:
        """Leave these nodes to be started by hand (on a robot, in a debugger, elsewhere)."""
        for name in names:
            self.node(name).external = True

    # -- what the launcher starts --------------------------------------------------------
    def started(self) -> list[NodeSpec]:
        return [n for n in self.nodes.values() if not n.external]

    def placement(self) -> dict[str, list[str]]:
        """Process name -> hosted nodes, for the loop nodes the launcher starts (the plant
        sim's process last); external and added nodes are not placed."""
        loop = [n.name for n in self.started() if n.in_loop]
        return processes(loop, self.options.placement, self.scenario.n)

    def process_command(self, process: str, hosted: list[str], files: dict[str, Path]) -> list[str]:
        """A loop node as its own executable, or a component container hosting ``hosted``."""
        namespace = self.options.namespace
        if hosted == [process]:
            return self.nodes[process].argv(files[process], namespace)
        args = [
            arg for node in hosted for arg in ("--node", class_of(node), node, str(files[node]))
        ]
        if not self.options.in_process:
            args.append("--no-in-process")
        if namespace != topics.ROOT:
            args += ["--namespace", namespace]
        return [sys.executable, "-m", CONTAINER_MODULE, "--name", process, *args]
