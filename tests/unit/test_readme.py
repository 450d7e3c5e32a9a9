"""The README's commands are exactly what CI runs."""

import re

from support import ROOT


def _readme_commands() -> list[str]:
    blocks = re.findall(r"```bash\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    return [b.strip() for b in blocks[:3]]


def test_ci_runs_the_readme_commands():
    setup, test, core = _readme_commands()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert setup in ci and test.startswith(".venv/bin/python -m pytest")
    assert any(line.startswith(test) for line in ci)
    assert "python3 -m venv .venv" in setup and "pip install" in setup
    assert core in ci and "requirements-core.txt" in core and core.endswith("tests/unit")
