"""The packages build with colcon as a ROS 2 workspace does (ros2_ws), and the install tree
holds what a user of ``ros2 run`` needs: every node and tool as an executable of its package,
the scenarios, the Foxglove layout and the launch scripts in share/binform_sim, and a
package.xml per package that declares every package its code imports."""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from support import ROOT

pytestmark = pytest.mark.integration
PACKAGES = ("binform_common", "binform_agent", "binform_sensor", "binform_sim")
KEYS = {  # a third-party import -> its package.xml key (rosdep's, where it has one)
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "tqdm": "python3-tqdm",
    "matplotlib": "python3-matplotlib",
    "rosbags": "python3-rosbags",
    "argcomplete": "python3-argcomplete",
    "lz4": "python3-lz4",
    "mcap": "python3-mcap",
    "dask": "python3-dask",
    "distributed": "python3-distributed",
    "websockets": "python3-websockets",
    "pandas": "python3-pandas",
    "pyarrow": "python3-pyarrow",
}
PIP_ONLY = {"foxglove", "backports", "mcap_ros2"}  # named in a comment of package.xml


def imports(package: Path) -> set[str]:
    """Top-level names the package's modules import (absolute imports only)."""
    found: set[str] = set()
    for path in package.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module.split(".")[0])
    return found


@pytest.fixture(scope="module")
def install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A colcon build of the git-tracked sources (as a clean clone has them)."""
    work = tmp_path_factory.mktemp("colcon")
    tracked = subprocess.run(
        ["git", "ls-files", "src", "config", "launch"], cwd=ROOT, capture_output=True,
        text=True, check=True,
    ).stdout.split()  # fmt: skip
    for name in tracked:
        (work / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, work / name)
    colcon = Path(sys.executable).with_name("colcon")
    result = subprocess.run(
        [str(colcon), "build", "--base-paths", "src"], cwd=work, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return work / "install"


def test_every_node_and_tool_is_an_executable_of_its_package(install: Path) -> None:
    for package in PACKAGES:
        setup = (ROOT / "src" / package / "setup.py").read_text()
        scripts = set(re.findall(r'"(\w+) = [\w.]+:main"', setup))
        installed = {p.name for p in (install / package / "lib" / package).iterdir()}
        assert scripts and scripts <= installed, (package, scripts, installed)
    executables = {p.name for pkg in PACKAGES for p in (install / pkg / "lib" / pkg).iterdir()}
    assert {"binform", "plant_sim", "recorder", "agent_node", "sensor_node", "view_node",
            "component_container"} <= executables  # fmt: skip


def test_scenarios_layout_and_launch_scripts_are_installed(install: Path) -> None:
    """Every tracked file of config/ and launch/, at the same place under share/binform_sim."""
    share = install / "binform_sim" / "share" / "binform_sim"
    tracked = subprocess.run(
        ["git", "ls-files", "config", "launch"], cwd=ROOT, capture_output=True, text=True,
        check=True,
    ).stdout.split()  # fmt: skip
    assert len(tracked) > 20 and "config/foxglove/binform_layout.json" in tracked
    missing = [name for name in tracked if not (share / name).is_file()]
    assert missing == [], f"not installed: {missing}"


def test_each_package_xml_declares_what_its_code_imports(install: Path) -> None:
    for package in PACKAGES:
        xml = (install / package / "share" / package / "package.xml").read_text()
        declared = set(re.findall(r"<exec_depend(?: [^>]*)?>([^<]+)</exec_depend>", xml))
        used = imports(ROOT / "src" / package / package) - set(sys.stdlib_module_names)
        missing = sorted(
            name for name in used - {package} - PIP_ONLY if (KEYS.get(name) or name) not in declared
        )
        assert missing == [], f"{package}/package.xml lacks exec_depend for {missing}"
        if used & PIP_ONLY:
            named = re.search(r"<!--(.*?)-->", xml, re.S)
            assert named is not None, f"{package}: say where {used & PIP_ONLY} come from"


ANALYSIS = {"matplotlib", "pandas", "pyarrow", "dask", "distributed"}  # no node imports them
NODES = (  # every module a node's process runs (a container hosts any of them)
    "binform_agent.node",
    "binform_sensor.node",
    "binform_sim.plant.node",
    "binform_sim.bag.recorder",
    "binform_sim.view.node",
    "binform_common.ros.container",
)


def unconditional_depends() -> set[str]:
    """What every binform package's package.xml makes rosdep install whatever the
    environment: its exec_depends without a condition."""
    xml = "".join((ROOT / "src" / p / "package.xml").read_text() for p in PACKAGES)
    return set(re.findall(r"<exec_depend>([^<]+)</exec_depend>", xml))


def test_a_node_deployment_installs_what_the_nodes_import_and_not_the_analysis() -> None:
    """Every node's module, imported in one process (as a container hosting them all
    starts): every third-party package of binform's own imports that they load is an
    unconditional exec_depend (or comes from PyPI), and none of them is the analysis's, whose
    exec_depends are conditional (BINFORM_ANALYSIS=1)."""
    binform_imports = set().union(*(imports(ROOT / "src" / p / p) for p in PACKAGES))
    loaded = subprocess.run(
        [sys.executable, "-c", f"import sys, {', '.join(NODES)}; print(*sorted(sys.modules))"],
        capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    needs = {name.split(".")[0] for name in loaded} & binform_imports
    needs -= set(sys.stdlib_module_names) | set(PACKAGES) | PIP_ONLY
    assert needs & ANALYSIS == set(), f"the nodes import the analysis's {needs & ANALYSIS}"
    always = unconditional_depends()
    undeclared = sorted(n for n in needs if (KEYS.get(n) or n) not in always)
    assert undeclared == [], f"the nodes need {undeclared}: not unconditional exec_depends"
    assert {"numpy", "rclpy", "rosbags", "yaml"} <= needs  # what they import, seen
    assert {KEYS[name] for name in ANALYSIS} & always == set()  # only with BINFORM_ANALYSIS=1
