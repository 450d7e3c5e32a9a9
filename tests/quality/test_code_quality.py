"""The habits that keep the code as it is: lint, format, types and the architecture contracts.

Each check runs the tool the repository configures once (ruff.toml, mypy.ini, .importlinter),
exactly as a developer runs it, and fails with the tool's own report."""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("binform_common", "binform_agent", "binform_sensor", "binform_sim")
BIN = Path(sys.executable).parent


def run(*command: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=600)


def test_ruff_lint() -> None:
    result = run(str(BIN / "ruff"), "check", ".")
    assert result.returncode == 0, result.stdout + result.stderr


def test_ruff_format() -> None:
    result = run(str(BIN / "ruff"), "format", "--check", ".")
    assert result.returncode == 0, "run `ruff format .`:\n" + result.stdout


def test_mypy_strict_on_the_core() -> None:
    result = run(str(BIN / "mypy"))
    assert result.returncode == 0, result.stdout + result.stderr


def test_import_contracts() -> None:
    result = run(str(BIN / "lint-imports"), "--no-cache")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


def cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        for other in graph.find_modules_directly_imported_by(module):
            if other not in index:
                visit(other)
                low[module] = min(low[module], low[other])
            elif other in stack:
                low[module] = min(low[module], index[other])
        if low[module] == index[module]:
            component = []
            while True:
                top = stack.pop()
                component.append(top)
                if top == module:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return found


def test_no_import_cycles() -> None:
    assert cycles(grimp.build_graph(*PACKAGES)) == []


# The contracts must be able to fail: the same checks on a copy of the sources with one
# upward import or one cycle injected.
PROBE = textwrap.dedent("""
    import sys
    # Only the copy's packages: drop the editable installs' finders of the real ones.
    sys.meta_path[:] = [f for f in sys.meta_path if "__editable__" not in type(f).__module__
                        and "__editable__" not in getattr(f, "__module__", "")]
    sys.path[:0] = sys.argv[3:]
    sys.path.append(sys.argv[2])  # this test module, for cycles()
    sys.path.append(sys.argv[2].rsplit("/tests/", 1)[0])  # the ROS-free contract's module
    import grimp
    from importlinter.cli import lint_imports
    from test_code_quality import PACKAGES, cycles
    code = lint_imports(config_filename=sys.argv[1], no_cache=True)
    print("CYCLES", cycles(grimp.build_graph(*PACKAGES)))
    sys.exit(code)
""")


def probe(tmp_path: Path, module: str, line: str) -> subprocess.CompletedProcess[str]:
    src = tmp_path / "src"
    shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("*.egg-info", "__pycache__"))
    target = src / "binform_sim" / module
    target.write_text(target.read_text() + f"\n{line}\n")
    script = tmp_path / "probe.py"
    script.write_text(PROBE)
    return run(
        sys.executable,
        str(script),
        str(ROOT / ".importlinter"),
        str(Path(__file__).parent),
        *(str(src / p) for p in PACKAGES),
        cwd=tmp_path,
    )


@pytest.mark.parametrize(
    ("module", "line", "broken"),
    [
        (
            "binform_sim/scenario/model.py",
            "import binform_sim.analysis.report",
            "binform_sim rooms follow the data flow",
        ),
        (
            "binform_sim/plant/dynamics.py",
            "import binform_agent.controller",
            "The plant simulator knows nothing",
        ),
        ("binform_sim/scenario/graph.py", "import rclpy", "The ROS-free core imports no ROS"),
    ],
)
def test_contracts_fail_on_an_upward_or_forbidden_import(
    tmp_path: Path, module: str, line: str, broken: str
) -> None:
    result = probe(tmp_path, module, line)
    assert result.returncode != 0, result.stdout
    assert f"{broken}" in result.stdout and "BROKEN" in result.stdout, result.stdout


def test_a_cycle_is_found(tmp_path: Path) -> None:
    result = probe(tmp_path, "binform_sim/scenario/graph.py", "import binform_sim.scenario.model")
    cycle = "['binform_sim.scenario.graph', 'binform_sim.scenario.model']"
    assert f"CYCLES [{cycle}]" in result.stdout, result.stdout + result.stderr
    assert "The scenario room" in result.stdout and "BROKEN" in result.stdout, result.stdout


def test_every_test_module_has_a_name_of_its_own() -> None:
    """The test folders are not packages, so pytest imports each module by its file name:
    two modules of one name (tests/unit/x.py, tests/integration/x.py) fail the whole suite's
    collection, though each folder passes alone."""
    names: dict[str, list[str]] = {}
    for path in (ROOT / "tests").rglob("*.py"):
        if path.name in ("conftest.py", "__init__.py"):  # pytest's own per folder
            continue
        names.setdefault(path.name, []).append(str(path.relative_to(ROOT)))
    twice = {name: paths for name, paths in names.items() if len(paths) > 1}
    assert twice == {}, twice
