"""The documentation names only commands and options the program has."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import typer

from vdc_compose.cli import app

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
# `vdc-compose <command>` up to the end of the inline code span, table cell or line
USAGE = re.compile(r"vdc-compose[ \t]+([a-z][a-z-]*)([^`|\n]*)")
OPTION = re.compile(r"(?<![\w-])(--?[a-zA-Z][\w-]*)")


def _commands() -> dict[str, set[str]]:
    group = typer.main.get_command(app)
    context = group.make_context("vdc-compose", [], resilient_parsing=True)
    options = {}
    for name in group.list_commands(context):
        command = group.get_command(context, name)
        options[name] = {opt for param in command.params for opt in [*param.opts, *param.secondary_opts]}
        options[name] |= {"--help"}
    return options


def code_fragments(text: str) -> list[str]:
    """Inline code spans, fenced-block lines and indented (4-space) code lines of Markdown."""
    fragments, fenced = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
        elif fenced or line.startswith("    "):
            fragments.append(line)
        else:
            fragments += re.findall(r"`([^`]+)`", line)
    return fragments


def usages(text: str) -> list[tuple[str, list[str]]]:
    """Every command line the text shows as code: the command and the options it passes."""
    return [
        (m.group(1), OPTION.findall(m.group(2))) for fragment in code_fragments(text) for m in USAGE.finditer(fragment)
    ]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_command_and_option_in_the_docs_exists(page):
    commands = _commands()
    problems = []
    for command, options in usages(page.read_text()):
        if command not in commands:
            problems.append(f"unknown command 'vdc-compose {command}'")
            continue
        problems += [f"'vdc-compose {command}' has no option {opt}" for opt in options if opt not in commands[command]]
    assert not problems, f"{page.name}: " + "; ".join(sorted(set(problems)))


def test_the_check_refuses_a_made_up_option():
    commands = _commands()
    found = usages("run `vdc-compose compose x.yaml --no-such-flag` and `vdc-compose frobnicate`")
    assert found == [("compose", ["--no-such-flag"]), ("frobnicate", [])]
    assert "--no-such-flag" not in commands["compose"] and "frobnicate" not in commands
