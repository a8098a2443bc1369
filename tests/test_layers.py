"""Stages import only downward (DESIGN.md, Layout): no circle, no upward arrow, read from the AST.

The checker itself is tested on a small synthetic package, so that it can fail.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from layers import LAYERS, circles, import_graph, layer_of, upward_arrows

PACKAGE = Path(__file__).resolve().parents[1] / "vdc_compose"


@pytest.fixture(scope="module")
def graph():
    return import_graph(PACKAGE)


def test_no_import_circle(graph):
    assert circles(graph) == []


def test_no_upward_arrow(graph):
    assert upward_arrows(graph) == []


def test_every_module_is_in_a_layer(graph):
    for module in graph:
        layer_of(module)  # raises KeyError naming the module


def test_only_the_pipeline_imports_both_codegen_and_sim(graph):
    """Below the command line, ``pipeline`` is the one module that sees both stages."""

    def stages(module):
        return {target.split(".")[1] for target in graph[module] if target.count(".")}

    both = sorted(m for m in graph if {"codegen", "sim"} <= stages(m))
    above = {"vdc_compose.pipeline", "vdc_compose.cli"}  # and the sweep driver, which sits above the pipeline
    assert "vdc_compose.pipeline" in both or not both
    assert [m for m in both if m not in above and not m.startswith("vdc_compose.sweep")] == []


def test_codegen_imports_no_sim_and_prove_no_codegen(graph):
    for module, targets in graph.items():
        stage = module.split(".")[1] if module.count(".") else ""
        for target in targets:
            assert not (stage == "codegen" and target.startswith("vdc_compose.sim")), (module, target)
            assert not (stage == "prove" and target.startswith("vdc_compose.codegen")), (module, target)


# -- the checker on a synthetic package -------------------------------------------------------
def _package(root: Path, files: dict[str, str]) -> Path:
    package = root / "toy"
    for name, text in {"__init__.py": "", **files}.items():
        path = package / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return package


TOY_LAYERS = (("low",), ("high",), ("",))


def test_checker_finds_a_planted_upward_import(tmp_path):
    clean = _package(tmp_path / "a", {"low.py": "X = 1\n", "high.py": "from toy.low import X\n"})
    assert upward_arrows(import_graph(clean), TOY_LAYERS) == []
    planted = _package(tmp_path / "b", {"low.py": "def f():\n    from toy import high\n", "high.py": "Y = 2\n"})
    assert upward_arrows(import_graph(planted), TOY_LAYERS) == ["toy.low -> toy.high"]


def test_checker_resolves_relative_and_package_imports(tmp_path):
    files = {"low/__init__.py": "", "low/inner.py": "from .. import high\n", "high.py": "from .low.inner import *\n"}
    package = _package(tmp_path, files)
    graph = import_graph(package)
    assert graph["toy.low.inner"] == {"toy.high"}
    assert upward_arrows(graph, TOY_LAYERS) == ["toy.low.inner -> toy.high"]
    assert circles(graph) == [["toy.high", "toy.low.inner"]]


def test_checker_finds_a_circle(tmp_path):
    package = _package(tmp_path, {"high.py": "import toy.other\n", "other.py": "from toy.high import x\n"})
    assert circles(import_graph(package)) == [["toy.high", "toy.other"]]


def test_checker_refuses_a_module_outside_every_layer(tmp_path):
    package = _package(tmp_path, {"stray.py": "from toy import low\n", "low.py": ""})
    with pytest.raises(KeyError, match="toy.stray"):
        upward_arrows(import_graph(package), TOY_LAYERS)


def test_layers_name_each_stage_once():
    names = [name for layer in LAYERS for name in layer]
    assert len(names) == len(set(names))
