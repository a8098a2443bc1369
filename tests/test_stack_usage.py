"""The stack measurement compiles one source per group of renamed copies (codegen/stack_usage.py):
the figures it gives a copy are the ones gcc gives when it compiles the copy itself."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from vdc_compose.codegen import stack_usage

REPO = Path(__file__).resolve().parents[1]
needs_gcc = pytest.mark.skipif(stack_usage.compiler() is None, reason="gcc 10 or newer is not installed")


def _folder_sources(name: str) -> tuple[dict[str, str], list[str]]:
    folder = REPO / "generated" / name
    sources = {p.name: p.read_text() for p in folder.iterdir() if p.suffix in (".c", ".h")}
    return sources, json.loads((folder / "manifest.json").read_text())["sources"]


def test_links_and_cylinders_of_one_kind_are_renamed_copies():
    sources, compiled = _folder_sources("chain_06")
    copies = stack_usage.renamed_copies(sources, compiled)
    assert copies == {**{f"chain_06_link_0{i}.c": "chain_06_link_01.c" for i in range(2, 7)},
                      **{f"chain_06_cylinder_0{i}.c": "chain_06_cylinder_01.c" for i in range(2, 7)}}  # fmt: skip


def test_only_a_rename_that_spells_back_exactly_is_a_copy():
    body, other = "int {s}_f(void) {{ return 1; }}\n", "int {s}_g(void) {{ return 3; }}\n"
    sources = {"x_a.c": body.format(s="x_a"), "x_b.c": body.format(s="x_b"),
               "x_c.c": body.format(s="x_c").replace("1", "2"),  # other code
               "x_l_1.c": other.format(s="x_l_1"), "x_l_10.c": other.format(s="x_l_10"),  # one stem in the other
               "x_d.c": '#include "x_d_table.h"\n' + body.format(s="x_d"),  # a file of its own
               "x_e.c": '#include "x_e_table.h"\n' + body.format(s="x_e"),
               "x_f.c": body.format(s="x_f") + "/* x_g */\n",
               "x_g.c": body.format(s="x_g") + "/* x_g */\n"}  # fmt: skip
    copies = stack_usage.renamed_copies(sources, sorted(sources))
    assert copies == {"x_b.c": "x_a.c"}  # x_g spelled back as x_f would turn its comment into x_f


@needs_gcc
def test_a_copy_gets_the_report_gcc_gives_it(monkeypatch):
    sources, compiled = _folder_sources("chain_06")
    monkeypatch.setattr(stack_usage, "_load_cached", lambda key: None)
    monkeypatch.setattr(stack_usage, "_store_cached", lambda key, report: None)
    renamed = stack_usage.measure(sources, compiled)
    monkeypatch.setattr(stack_usage, "renamed_copies", lambda sources, compiled: {})
    every_file = stack_usage.measure(sources, compiled)
    assert renamed.functions == every_file.functions
    assert renamed.calls == every_file.calls and renamed.nodes == every_file.nodes
    assert {f.file for f in renamed.functions} == set(compiled)


def test_a_copy_whose_text_differs_is_compiled():
    """The check is live: a link whose source differs by one constant is not a copy."""
    sources, compiled = _folder_sources("chain_06")
    text = sources["chain_06_link_04.c"]
    assert "=arg[0][0];" in text
    sources["chain_06_link_04.c"] = text.replace("=arg[0][0];", "=1.0001*arg[0][0];", 1)
    copies = stack_usage.renamed_copies(sources, compiled)
    assert "chain_06_link_04.c" not in copies and copies["chain_06_link_05.c"] == "chain_06_link_01.c"
