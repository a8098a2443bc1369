"""Packaging: the wheel's package list, the package data and the ``vdc:`` library prefix.

The wheel itself is built, installed into a fresh venv and run from outside the checkout
by ``.ci/run``; these tests keep the pieces it relies on honest.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from vdc_compose.package_data import modules_dir, templates_dir

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())


def test_pyproject_lists_every_package():
    """The explicit package list (needed for the data mapping) names every package of the tree."""
    on_disk = {".".join(init.parent.relative_to(REPO).parts) for init in (REPO / "vdc_compose").glob("**/__init__.py")}
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    assert on_disk - listed == set(), "packages missing from pyproject.toml [tool.setuptools] packages"
    mapped = PYPROJECT["tool"]["setuptools"]["package-dir"]
    assert listed - on_disk == set(mapped), "listed packages that are neither on disk nor mapped"


def test_package_data_covers_every_template_and_module():
    """Every template and every module part is matched by a package-data glob of its package."""
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    mapped = PYPROJECT["tool"]["setuptools"]["package-dir"]
    for package, folder in mapped.items():
        root = REPO / folder
        shipped = {p for pattern in data[package] for p in root.glob(pattern)}
        every = {p for p in root.glob("**/*") if p.is_file() and "__pycache__" not in p.parts}
        assert every - shipped == set(), f"{folder}: files that the wheel would not ship"


def test_checkout_resolves_to_the_source_folders():
    assert templates_dir() == REPO / "templates"
    assert modules_dir() == REPO / "variants" / "modules"


def test_library_prefix_loads_the_same_variant(tmp_path):
    """A variant outside the checkout that includes ``vdc:modules/...`` equals the shipped one."""
    from vdc_compose.variant import load_variant

    text = (REPO / "variants" / "hiab033_arm.yaml").read_text()
    assert "include: modules/" in text
    copy = tmp_path / "hiab033_arm.yaml"
    copy.write_text(text.replace("include: modules/", "include: vdc:modules/"))
    mine, shipped = load_variant(copy), load_variant(REPO / "variants" / "hiab033_arm.yaml")
    assert mine.model_dump() == shipped.model_dump()
