"""The kind registry: one entry per kind, and no kind named outside the kinds (issue 12)."""

from __future__ import annotations

import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import vdc_compose.kinds
from vdc_compose.kinds.protocol import ROLES, Kind
from vdc_compose.kinds.registry import BY_NAME, KINDS

PACKAGE = Path(vdc_compose.kinds.__file__).resolve().parent.parent
# The generic stages: they walk the SOG and ask the registry, never name a kind.
GENERIC = ["derive.py", "prove.py", "prove", "sog", "variant/loader.py", "sim/plant.py", "sim/compiled_plant.py"]


def kind_mentions(text: str, kinds=KINDS) -> list[str]:
    """Every registered kind name (as a word) and ``kind:`` tag (as a quoted string) in ``text``."""
    found = []
    for kind in kinds:
        if re.search(rf"\b{re.escape(kind.name)}\b", text):
            found.append(kind.name)
        if kind.tag and re.search(rf"[\"']{re.escape(kind.tag)}[\"']", text):
            found.append(f'"{kind.tag}"')
    return found


def _generic_files() -> list[Path]:
    files = []
    for entry in GENERIC:
        path = PACKAGE / entry
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path] if path.exists() else []
    return files


@pytest.mark.parametrize("path", _generic_files(), ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_generic_stages_name_no_kind(path):
    assert kind_mentions(path.read_text()) == []


def test_kind_grep_finds_a_planted_name():
    planted = 'if actuator.kind == "rack_and_pinion":\n    series_elastic_cylinder.build()\n'
    assert set(kind_mentions(planted)) == {"rack_and_pinion", '"rack_and_pinion"', "series_elastic_cylinder"}
    assert kind_mentions("floating_base_waves, a scenario name") == []


def test_every_kind_module_is_registered_once():
    registered = [kind.name for kind in KINDS]
    assert len(registered) == len(set(registered))
    for info in pkgutil.iter_modules(vdc_compose.kinds.__path__):
        module = importlib.import_module(f"vdc_compose.kinds.{info.name}")
        for value in vars(module).values():
            if isinstance(value, Kind):
                assert BY_NAME.get(value.name) is value, f"{info.name}: {value.name} is not in registry.py"


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_kind_supplies_what_the_pipeline_needs(kind):
    assert kind.role in ROLES and kind.doc and callable(kind.build)
    assert kind.ledger is not None or kind.uncertified, "a VDC kind states its ledger"
    if kind.role in ("base", "link", "tool", "actuator", "reference"):
        assert kind.schema is not None
    if kind.role == "actuator":
        assert kind.check is not None, "an actuator checks its transmission over the joint range"


def test_schema_unions_are_the_registry():
    """Every ``kind:`` tag the variant format accepts belongs to a registered kind, and back."""
    from vdc_compose.variant.loader import _tags

    assert _tags() == {kind.tag for kind in KINDS if kind.tag and kind.role != "controller"}


def test_every_kind_has_its_docs_line():
    text = (PACKAGE.parent / "docs" / "kinds.md").read_text()
    for kind in KINDS:
        assert f"| `{kind.name}` |" in text, f"docs/kinds.md: no line for {kind.name}"


def test_each_kind_schema_lives_in_its_kind_module():
    """A kind's schema model is defined under ``kinds/``, not in the shared variant parts."""
    for kind in KINDS:
        if kind.schema is not None:
            assert kind.schema.__module__.startswith("vdc_compose.kinds."), (kind.name, kind.schema.__module__)


def test_variant_schema_holds_only_kind_independent_models():
    from pydantic import BaseModel

    from vdc_compose.variant import schema

    models = [value for value in vars(schema).values() if isinstance(value, type) and issubclass(value, BaseModel)]
    defined = [model for model in models if model.__module__ == schema.__name__]
    assert defined, "variant/schema.py defines the shared parts"
    for model in defined:
        assert "kind" not in model.model_fields, f"{model.__name__} is a kind's model (it has a kind: tag)"
        assert model not in {kind.schema for kind in KINDS}, f"{model.__name__} is a kind's schema"


def test_variant_schema_names_no_kind_model():
    """The kinds' schema models are reached only through their kind modules: variant/schema.py
    neither defines nor re-exports one (the transitional lazy re-export is gone)."""
    from vdc_compose.variant import schema

    for kind in KINDS:
        if kind.schema is not None:
            assert not hasattr(schema, kind.schema.__name__), f"variant/schema.py still offers {kind.schema.__name__}"
    assert not hasattr(schema, "MOVED_TO_KINDS")


def test_subsystem_models_are_frozen():
    """A kind's model cannot be changed after its build: other stages make new ones (``replace``)."""
    import dataclasses

    from vdc_compose.kinds.model import ModelBuilder, Param, SubsystemModel

    builder = ModelBuilder("a", "rigid_link")
    builder.params.append(Param("p", (1.0,), "1", "a parameter"))
    model = builder.freeze()
    assert isinstance(model, SubsystemModel) and isinstance(model.params, tuple) and isinstance(model.kernels, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.params = ()
    with pytest.raises(AttributeError):
        model.params.append(Param("q", (1.0,), "1", "another"))
    renamed = model.replace(name="b")
    assert (renamed.name, model.name, renamed.params) == ("b", "a", model.params)
