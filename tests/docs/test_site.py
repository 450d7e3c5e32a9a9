"""The docs site: built once with ``mkdocs build --strict``, every page of it checked, and its
reference pages held to the code (the scenario reader, the tree of modules, the README)."""

from __future__ import annotations

import argparse
import copy
import dataclasses
import html
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from binform_sim.cli import COMMANDS, build_parser
from binform_sim.scenario import ScenarioError, parse_scenario
from support import PAPER, ROOT

DOCS = ROOT / "docs"
PROBE = "__probe__"


class _Loader(yaml.SafeLoader):
    """mkdocs.yml as data: its ``!!python/name:`` tags become None."""


_Loader.add_multi_constructor("tag:yaml.org,2002:python/", lambda *_: None)


def nav_pages() -> list[str]:
    """Every page of mkdocs.yml's nav, in order."""
    config = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=_Loader)

    def walk(items: Any) -> list[str]:
        pages: list[str] = []
        for item in items:
            value = next(iter(item.values())) if isinstance(item, dict) else item
            pages += walk(value) if isinstance(value, list) else [value]
        return pages

    return walk(config["nav"])


def built(site: Path, page: str) -> Path:
    """Where ``mkdocs build`` puts a page (directory URLs)."""
    stem = page.removesuffix(".md")
    return site / ("index.html" if stem == "index" else f"{stem}/index.html")


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert result.returncode == 0, f"mkdocs build --strict failed:\n{result.stderr}"
    return out


def test_every_page_is_in_the_nav_and_built_with_a_title(site: Path) -> None:
    pages = nav_pages()
    on_disk = sorted(
        p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md") if "hooks" not in p.parts
    )
    assert sorted(pages) == on_disk
    for page in pages:
        text = built(site, page).read_text()
        assert re.search(r"<h1[ >]", text), f"{page}: no title"
        assert 'class="md-nav' in text, f"{page}: no navigation"


def test_diagrams_are_mermaid_blocks_and_mermaid_is_served_locally(site: Path) -> None:
    with_diagram = [p for p in nav_pages() if "```mermaid" in (DOCS / p).read_text()]
    assert len(with_diagram) >= 3, with_diagram  # the lockstep step, the data flow, the rooms
    for page in with_diagram:
        text = built(site, page).read_text()
        assert '<pre class="mermaid"><code>' in text, page
        assert "assets/javascripts/mermaid.min.js" in text, page
    script = site / "assets" / "javascripts" / "mermaid.min.js"
    assert script.stat().st_size > 1_000_000  # the real bundle, not a stub
    assert "sequenceDiagram" in (DOCS / "concepts" / "lockstep.md").read_text()


def test_the_cli_page_is_generated_from_the_parser(site: Path) -> None:
    source = (DOCS / "reference" / "cli.md").read_text()
    assert "<!-- generated from binform_sim.cli.build_parser() -->" in source
    text = html.unescape(built(site, "reference/cli.md").read_text())
    for command in COMMANDS:
        anchor = "-".join(("binform", *command))
        assert f'id="{anchor}"><code>binform {" ".join(command)}</code>' in text, command
    run = next(a.choices["run"] for a in build_parser()._actions if getattr(a, "choices", None))
    for action in run._actions:
        if isinstance(action, argparse._HelpAction):  # -h is on every command: not listed
            continue
        for option in action.option_strings:
            assert f"<code>{option}" in text, option
    assert "seconds a node may wait for a peer before the run fails (default 30)" in text


def _field_rows(page: str) -> list[tuple[list[str], str]]:
    """(paths, default cell) of every table row whose first cell names fields."""
    rows = []
    for line in (DOCS / page).read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if line.startswith("| `") and len(cells) >= 3:
            rows.append((re.findall(r"`([^`]+)`", cells[0]), cells[2]))
    return rows


def _scenario_field(path: str) -> str:
    return path.replace("<model>", "sensing.default")


def _base(name: str) -> dict[str, Any]:
    """A paper run with every optional section present, so that each field can be probed."""
    doc = yaml.safe_load((PAPER / name).read_text())
    doc["realtime"] = {}
    doc["validation"] = {"require_guarantee": True}
    doc["sensing"] = {
        "default": {
            "band": {"epsilon": 0.01},
            "delay": {"min": 1, "max": 2},
            "event_triggered": {"heartbeat": 5},
        },
        "per_edge": {1: {}},
    }
    doc["plant"]["per_agent"] = {1: {}}
    return doc


BASES = [_base("a_leader_only.yaml"), _base("b_case1_constant_disturbance.yaml")]
BASES[1]["disturbance"]["per_agent"][1] = dict(BASES[1]["disturbance"]["per_agent"][1])


def _at(doc: dict[str, Any], path: str) -> Any:
    for key in path.split(".") if path else []:
        if not isinstance(doc, dict) or (int(key) if key.isdigit() else key) not in doc:
            return None
        doc = doc[int(key) if key.isdigit() else key]
    return doc


def _accepted(section: str) -> set[str]:
    """The fields the reader accepts in a section, as its refusal of an unknown one lists."""
    for base in BASES:
        doc = copy.deepcopy(base)
        target = _at(doc, section)
        if isinstance(target, dict):
            target[PROBE] = 1
            break
    else:
        raise AssertionError(f"no base scenario has a section {section!r}")
    with pytest.raises(ScenarioError) as refused:
        parse_scenario(doc)
    where = f"{section or 'scenario'}.{PROBE}"
    (problem,) = [p for p in refused.value.problems if p.field == where]
    return set(problem.fix.removeprefix("use one of: ").split(", "))


def _same(a: Any, b: Any) -> bool:
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(
            _same(getattr(a, f.name), getattr(b, f.name))
            for f in dataclasses.fields(a)
            if f.compare
        )
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return bool(a == b)


def test_the_scenario_page_lists_exactly_the_fields_the_reader_accepts() -> None:
    documented: dict[str, set[str]] = {}
    for paths, _ in _field_rows("reference/scenario.md"):
        for path in map(_scenario_field, paths):
            section, _, key = path.rpartition(".")
            documented.setdefault(section, set()).add(key)
    for section, keys in documented.items():
        assert keys == _accepted(section), section
    # the per-agent and per-edge entries take the fields of their section
    assert _accepted("plant.per_agent.1") == documented["plant"] - {"per_agent"}
    assert _accepted("disturbance.per_agent.1") == documented["disturbance"] - {"per_agent"}
    assert _accepted("sensing.per_edge.1") == documented["sensing.default"]


def test_each_documented_default_is_the_one_the_reader_takes() -> None:
    checked = []
    for paths, default in _field_rows("reference/scenario.md"):
        literal = re.fullmatch(r"`([^`]+)`", default)
        if not literal:
            continue
        value = yaml.safe_load(literal.group(1))
        for path in map(_scenario_field, paths):
            section, _, key = path.rpartition(".")
            for base in BASES:
                given = copy.deepcopy(base)
                if isinstance(_at(given, section), dict):
                    break
            _at(given, section)[key] = value
            absent = copy.deepcopy(given)
            del _at(absent, section)[key]
            assert _same(parse_scenario(given), parse_scenario(absent)), path
            checked.append(path)
    assert len(checked) >= 20, checked


def test_the_layout_page_lists_every_module_of_the_tree() -> None:
    page = (DOCS / "contributors" / "layout.md").read_text()
    listed = set(re.findall(r"^\| `([a-z_]+/[a-z_/]+\.py)` \|", page, re.M))
    tree = {
        f.relative_to(f.parents[len(f.relative_to(ROOT / "src").parts) - 2]).as_posix()
        for f in (ROOT / "src").glob("*/*/**/*.py")
        if f.name not in ("__init__.py", "setup.py")
    }
    assert listed - tree == set(), "listed but not in the tree"
    assert tree - listed == set(), "in the tree but not listed"
    packages = {
        f.parent.relative_to(ROOT / "src" / f.relative_to(ROOT / "src").parts[0]).as_posix()
        for f in (ROOT / "src").glob("*/*/**/__init__.py")
    }
    headings = set(re.findall(r"^## `([a-z_/]+)/`$", page, re.M))
    assert headings == packages


def test_the_layout_page_names_every_benchmark() -> None:
    page = (DOCS / "contributors" / "layout.md").read_text()
    (row,) = [line for line in page.splitlines() if line.startswith("| `benchmarks/` |")]
    named = set(re.findall(r"`([a-z_]+\.py)`", row))
    assert named == {p.name for p in (ROOT / "benchmarks").glob("*.py")}


ARCHITECTURE = DOCS / "contributors" / "architecture.md"
IDENTIFIER = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(\.[A-Za-z_][A-Za-z0-9_]*)?(\(.*\))?")


def _path_exists(name: str) -> bool:
    """A file or folder the page names: from the repository, a package's source folder, a
    room of binform_sim or binform_common's ros/."""
    name = name.rstrip("/")
    bases = [ROOT, *(ROOT / "src").glob("*"), *(ROOT / "src").glob("*/*")]
    bases += [ROOT / "src" / "binform_common" / "binform_common" / "ros"]
    return any((base / name).exists() for base in bases)


def _defined(name: str, source: str) -> bool:
    """``name`` is defined in ``source``: a def, a class, an assignment, a field or an
    attribute set in a method."""
    pattern = rf"^\s*(def |class |self\.)?{re.escape(name)}\b\s*[(:=]"
    return bool(re.search(pattern, source, re.M))


def _definitions(name: str) -> list[Path]:
    """The modules of the tree that define ``name`` (or class ``A`` and its ``b`` for
    ``A.b``)."""
    owner, _, member = name.partition(".")
    found = []
    for path in (ROOT / "src").glob("*/*/**/*.py"):
        source = path.read_text()
        if _defined(owner, source) and (not member or _defined(member, source)):
            found.append(path)
    return found


def test_the_architecture_page_names_modules_and_functions_of_the_tree() -> None:
    """Every path architecture.md names exists, every function, class or method it names is
    defined (where it says where: there), and its contract table is .importlinter's."""
    page = re.sub(r"^```.*?^```$", "", ARCHITECTURE.read_text(), flags=re.M | re.S)
    missing_paths, undefined = [], []
    for match in re.finditer(r"`([^`]+)`(?: \(`([^`]+\.py)`\))?", page):
        span, where = match.group(1), match.group(2)
        if span.endswith((".py", "/")) and not span.startswith(".."):
            if not _path_exists(span):
                missing_paths.append(span)
            continue
        code = IDENTIFIER.fullmatch(span)
        if code is None or span.startswith("binform"):  # a package, a command, a glob
            continue
        name = code.group(1) + (code.group(2) or "")
        if "_" not in name and name.islower():  # a plain word (mode, layout, ...)
            continue
        if _path_exists(f"{name}.py") or any((ROOT / "src").glob(f"*/*/**/{name}.py")):
            continue  # a module (the contract table's layers)
        homes = _definitions(name)
        if where is not None:
            homes = [h for h in homes if h.as_posix().endswith(where)]
        if not homes:
            undefined.append(f"{name} ({where})" if where else name)
    assert missing_paths == [], "architecture.md names paths that do not exist"
    assert undefined == [], f"architecture.md names what the tree does not define: {undefined}"


def _importlinter_layers() -> dict[str, list[set[str]]]:
    """Each layers contract of .importlinter: its layers, top first, as sets of modules."""
    import configparser

    config = configparser.ConfigParser()
    config.read(ROOT / ".importlinter")
    out = {}
    for section in config.sections():
        if section.startswith("importlinter:contract:") and config[section]["type"] == "layers":
            lines = [ln.strip() for ln in config[section]["layers"].splitlines() if ln.strip()]
            out[section.split(":")[-1]] = [{n.strip() for n in ln.split("|")} for ln in lines]
    return out


def test_the_architecture_page_states_the_contracts_that_are_checked() -> None:
    rows = dict(re.findall(r"^\| (\w[\w-]*) \| (.+) \|$", ARCHITECTURE.read_text(), re.M))
    for name, layers in _importlinter_layers().items():
        assert name in rows, f"the contract table has no row for contract {name}"
        text = rows[name].split(":")[1 if "layers inside" in rows[name] else 0]
        text = text.removeprefix("layers ")
        stated = [set(re.findall(r"`([\w.]+)`", level)) for level in text.split(" > ")]
        assert stated == layers, f"contract {name}: the page says {stated}, the check {layers}"


def test_the_readme_fits_two_screens_and_its_links_resolve() -> None:
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 150
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", readme)
    into_docs = [link for link in links if link.startswith("docs/")]
    assert len(into_docs) >= 20
    pages = set(nav_pages())
    for link in links:
        assert (ROOT / link).is_file(), link
        if link.endswith(".md") and link.startswith("docs/"):
            assert link.removeprefix("docs/") in pages, link
