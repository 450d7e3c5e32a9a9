"""Every block of the site marked runnable runs, and makes the files it promises.

A block is runnable when the line before its fence is ``<!-- runnable ... -->``
(docs/contributors/tests-and-docs.md says how to write one). The pages run in nav order in
one folder, so a page may use what an earlier page made, as a reader following the site does;
``binform run`` and ``binform reference`` lines get the block's ``set`` (a short duration).
The real runs' run.json and metrics.json are then held to docs/reference/run-files.md.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from test_site import DOCS, nav_pages

from support import ROOT

BLOCK = re.compile(
    r"^<!-- runnable(?P<attrs>[^>]*?)-->\n```(?P<lang>bash|python)\n(?P<code>.*?)^```", re.M | re.S
)
ATTR = re.compile(r'(\w+)="([^"]*)"')
BINFORM = re.compile(r"^\.venv/bin/binform (?P<command>run|reference) ")


@dataclass(frozen=True)
class Block:
    page: str
    lang: str
    code: str
    attrs: dict[str, str]


def blocks(page: str) -> list[Block]:
    return [
        Block(page, m["lang"], m["code"], dict(ATTR.findall(m["attrs"])))
        for m in BLOCK.finditer((DOCS / page).read_text())
    ]


PAGES = [page for page in nav_pages() if blocks(page)]


def adapted(line: str, block: Block) -> str:
    """A binform run/reference line with the block's --set values (and, for run, its add)."""
    match = BINFORM.match(line)
    if not match:
        return line
    for change in block.attrs.get("set", "").split():
        path = change.split("=", 1)[0]
        line = re.sub(rf"\s--set {re.escape(path)}=\S+", "", line) + f" --set {change}"
    if match["command"] == "run" and block.attrs.get("add"):
        line += " " + block.attrs["add"]
    return line


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Where a reader runs the site's commands: config/, launch/ and .venv at hand."""
    here = tmp_path_factory.mktemp("reader")
    for name in ("config", "launch"):
        (here / name).symlink_to(ROOT / name)
    (here / ".venv").symlink_to(Path(sys.prefix))
    return here


DONE: set[str] = set()


def run_page(page: str, folder: Path) -> None:
    for block in blocks(page):
        started = time.time() - 0.05  # file times are coarser than the clock
        if block.lang == "python":
            script = folder / "block.py"
            script.write_text(block.code)
            commands = [[sys.executable, str(script)]]
        else:
            lines = [line for line in block.code.splitlines() if line.strip()]
            commands = [["bash", "-e", "-c", adapted(line, block)] for line in lines]
        for command in commands:
            result = subprocess.run(
                command, cwd=folder, capture_output=True, text=True, timeout=300
            )
            assert result.returncode == 0, (
                f"{page}: {command[-1]} exited {result.returncode}:\n"
                f"{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
            )
        for name in block.attrs.get("creates", "").split():
            made = folder / name
            assert made.is_file(), f"{page}: {name} was not made"
            assert made.stat().st_mtime >= started, f"{page}: {name} was not written now"
    DONE.add(page)


def needs_ros(page: str) -> bool:
    return any(
        BINFORM.match(line) and "binform run" in line
        for block in blocks(page)
        for line in block.code.splitlines()
    )


@pytest.mark.parametrize(
    "page",
    [pytest.param(p, marks=[pytest.mark.integration] if needs_ros(p) else []) for p in PAGES],
)
def test_the_runnable_blocks_of(page: str, folder: Path) -> None:
    for earlier in PAGES[: PAGES.index(page)]:  # what this page may build on
        if earlier not in DONE:
            run_page(earlier, folder)
    run_page(page, folder)


def documented_keys(section: str) -> set[str]:
    """The keys named in the first column of a table under ``## section``."""
    text = (DOCS / "reference" / "run-files.md").read_text()
    body = text.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    keys: set[str] = set()
    for line in body.splitlines():
        if line.startswith("| `"):
            keys |= set(re.findall(r"`([^`]+)`", line.split(" | ")[0]))
    return keys


@pytest.mark.integration  # it reads the run that the first-run page makes
def test_run_and_metrics_files_have_no_undocumented_key(folder: Path) -> None:
    for page in PAGES:  # the runs the pages made
        if page not in DONE:
            run_page(page, folder)
    distributed = folder / "runs" / "a_leader_only"
    reference = folder / "runs" / "paper_a"
    run = json.loads((distributed / "run.json").read_text())
    assert set(run) - documented_keys("run.json") == set()
    metrics = [json.loads((d / "metrics.json").read_text()) for d in (distributed, reference)]
    documented = documented_keys("metrics.json")
    page = (DOCS / "reference" / "run-files.md").read_text()
    for m in metrics:
        assert set(m) - documented == set()
        for key in ("formation_error", "scenario", "thresholds", "communication"):
            for sub in m[key]:
                assert f"`{sub}`" in page, f"metrics.json {key}.{sub}"
        assert {"claim", "verdict", "met"} <= set(m["claims"][0])
