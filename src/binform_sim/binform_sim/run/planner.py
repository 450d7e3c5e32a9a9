"""What a run writes and starts, planned before anything starts (binform_sim.run.launcher
runs it): DIR/params and DIR/logs, the DDS profile, Foxglove's layout, every node's
parameters file; then the loop's processes (one node each, or component containers), the
added nodes' processes, and the live view, each with its command and log."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import yaml

from binform_common.parameters import parameters_file
from binform_common.topics import namespaced, parameters_key
from binform_sim.run.dds_profile import write_profiles
from binform_sim.run.description import LaunchDescription
from binform_sim.run.node_process import NodeProcess
from binform_sim.run.plan import step_topics
from binform_sim.view.config import view_parameters
from binform_sim.view.layout import LAYOUT_FILE, foxglove_layout
from binform_sim.view.process import ViewProcess


@dataclass
class RunFiles:
    """The files a run starts from: the DDS profile, and each node's parameters file."""

    profiles: Path
    parameters: dict[str, Path]


def write_run_files(description: LaunchDescription) -> RunFiles:
    """DIR/params (the DDS profile, one ``ros__parameters`` file per node), DIR/logs, and
    Foxglove's layout of this run (its team, its namespace: docs/tutorials/foxglove.md)."""
    out, namespace = description.options.out, description.options.namespace
    (out / "params").mkdir(parents=True, exist_ok=True)
    (out / "logs").mkdir(parents=True, exist_ok=True)
    profiles = write_profiles(out / "params" / "fastdds_profiles.xml")
    layout = foxglove_layout(description.scenario.n, namespace)
    (out / LAYOUT_FILE).write_text(json.dumps(layout, indent=2) + "\n")
    files: dict[str, Path] = {}
    for name, spec in description.nodes.items():
        files[name] = out / "params" / f"{name}.yaml"
        params = parameters_file(parameters_key(namespace, name), spec.parameters)
        files[name].write_text(yaml.safe_dump(params, sort_keys=False))
    return RunFiles(profiles, files)


def loop_processes(
    description: LaunchDescription, placement: dict[str, list[str]], files: dict[str, Path]
) -> list[NodeProcess]:
    """The loop's processes as placed (the plant sim's last), each with its ``--prefix``."""
    options = description.options
    return [
        NodeProcess(
            name,
            hosted,
            options.prefixes.get(name, []) + description.process_command(name, hosted, files),
            options.out / "logs" / f"{name}.log",
        )
        for name, hosted in placement.items()
    ]


def added_processes(description: LaunchDescription, files: dict[str, Path]) -> list[NodeProcess]:
    """The nodes added to the run (outside the loop) that the launcher starts."""
    options = description.options
    return [
        NodeProcess(
            spec.name,
            [spec.name],
            options.prefixes.get(spec.name, []) + spec.argv(files[spec.name], options.namespace),
            options.out / "logs" / f"{spec.name}.log",
        )
        for spec in description.started()
        if not spec.in_loop
    ]


def view_process(description: LaunchDescription) -> ViewProcess | None:
    """The live view (``--view``), if asked for: outside the lockstep (no peer of the plant
    sim, nobody waits for it), subscribing to nothing until every node is ready."""
    options = description.options
    if options.view_port is None:
        return None
    watched = [
        (namespaced(options.namespace, t), kind) for t, kind in step_topics(description.scenario)
    ]
    params = view_parameters(
        description.scenario,
        watched,
        port=options.view_port,
        wait_for_start=True,
        namespace=options.namespace,
    )
    return ViewProcess(
        params, options.out / "params" / "view.yaml", options.out / "logs" / "view.log"
    )
