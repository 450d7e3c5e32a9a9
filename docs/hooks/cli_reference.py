"""MkDocs hooks: the CLI reference page, generated from binform's own argparse parser.

``reference/cli.md`` holds a marker line; at build time it is replaced by one section per
command (usage, description, every argument with its default and choices, the example), all
read from ``binform_sim.cli.build_parser()``, so the page cannot drift from the code. On the
Python API page, the docstrings' Sphinx roles are shown as plain code spans.
"""

from __future__ import annotations

import argparse
import re
from typing import Any

MARKER = "<!-- generated from binform_sim.cli.build_parser() -->"
PAGE = "reference/cli.md"


def _cell(text: str) -> str:
    """One line of table text; outside `code` spans, what Markdown would read as markup
    (a link, emphasis, an HTML tag, a table cell's end) is escaped."""
    parts = re.split(r"(`[^`]*`)", " ".join(text.split()))
    for i in range(0, len(parts), 2):
        for char in "\\[]*":
            parts[i] = parts[i].replace(char, "\\" + char)
        parts[i] = parts[i].replace("<", "&lt;").replace(">", "&gt;").replace("|", "\\|")
    return "".join(parts)  # a | inside a code span is no cell end to Python-Markdown


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _argument(action: argparse.Action, formatter: argparse.HelpFormatter) -> tuple[str, str]:
    if action.option_strings:
        name = ", ".join(action.option_strings)
        if action.nargs != 0:
            metavar = formatter._format_args(action, action.dest.upper())
            name += f" {metavar}"
    else:
        name = formatter._format_args(action, action.dest)
    help_text = formatter._expand_help(action) if action.help else ""
    extra = []
    if action.choices is not None and not isinstance(action, argparse._SubParsersAction):
        extra.append("choices: " + ", ".join(f"`{c}`" for c in action.choices))
    if action.required and action.option_strings:
        extra.append("required")
    text = _cell(help_text)
    if extra:
        text += f" ({'; '.join(extra)})"
    return "`" + " ".join(name.split()) + "`", text  # a code span: nothing to escape


def _section(path: list[str], parser: argparse.ArgumentParser, level: int) -> list[str]:
    title = " ".join(path)
    lines = [f"{'#' * level} `{title}`", ""]
    if parser.description:
        lines += [_cell(parser.description), ""]
    usage = " ".join(parser.format_usage().removeprefix("usage: ").split())
    lines += ["```text", usage, "```", ""]
    formatter = parser._get_formatter()
    rows = [
        _argument(a, formatter)
        for a in parser._actions
        if a.help != argparse.SUPPRESS
        and not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))
    ]
    if rows:
        lines += ["| argument | meaning |", "| --- | --- |"]
        lines += [f"| {name} | {text} |" for name, text in rows]
        lines.append("")
    if parser.epilog:
        lines += ["```text", parser.epilog.strip(), "```", ""]
    for name, child in _subcommands(parser).items():
        lines += _section([*path, name], child, min(level + 1, 3))
    return lines


def render() -> str:
    """The whole command reference as Markdown."""
    from binform_sim.cli import build_parser  # noqa: PLC0415 (the installed package)

    parser = build_parser()
    lines: list[str] = []
    for name, child in _subcommands(parser).items():
        lines += _section(["binform", name], child, 2)
    return "\n".join(lines)


def on_page_markdown(markdown: str, page: Any, **_: Any) -> str:
    if page.file.src_uri != PAGE:
        return markdown
    if MARKER not in markdown:
        raise ValueError(f"{PAGE} lost its marker line {MARKER!r}")
    return markdown.replace(MARKER, render())


API_PAGE = "reference/python-api.md"
_ROLE = re.compile(r":(?:func|class|mod|meth|attr|data|exc):(<code>)")


def on_page_content(html: str, page: Any, **_: Any) -> str:
    """The docstrings' Sphinx roles (``:class:`Scenario```), which mkdocstrings leaves as
    text before the code span, shown as the code span alone."""
    if page.file.src_uri != API_PAGE:
        return html
    return _ROLE.sub(r"\1", html)
