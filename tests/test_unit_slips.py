"""Unit slips (issue 11, item 11): a value that makes a derived quantity impossible is exit 2
naming the field; a value outside its plausible range (variant/plausible.py) is a warning
naming the field and the likely unit, and an error with ``--strict``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO
from test_input_limits import hostile_header

HOSTILE = REPO / "tests" / "hostile"
UNIT_SLIPS = sorted(HOSTILE.glob("unit_*.yaml"))


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "vdc_compose", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=300)  # fmt: skip


@pytest.mark.parametrize("path", UNIT_SLIPS, ids=[p.stem for p in UNIT_SLIPS])
def test_unit_slip_is_refused_naming_the_field(path: Path) -> None:
    header = hostile_header(path)
    result = run("prove", f"tests/hostile/{path.name}", *header.get("args", "").split())
    assert result.returncode == int(header["expect-exit"]) == 2, result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    error = result.stderr.strip().splitlines()[-1]
    assert error.startswith(f"error: tests/hostile/{path.name}:"), result.stderr
    assert header["expect-message"] in error, result.stderr


def test_compose_strict_writes_nothing(tmp_path: Path) -> None:
    result = run("compose", "tests/hostile/unit_mass_in_grams.yaml", "--strict", "-o", str(tmp_path / "out"))
    assert result.returncode == 2, result.stderr
    assert "reads like grams" in result.stderr and "(--strict)" in result.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.parametrize(
    ("fixture", "line", "field", "phrase"),
    [
        ("unit_mass_in_grams.yaml", 9, "links[1].inertial.mass", "reads like grams (307300 g = 307.3 kg)"),
        ("unit_boom_length_in_mm.yaml", 9, "links[1].joint.origin.xyz", "reads like millimetres"),
    ],
)
def test_without_strict_an_implausible_value_is_a_warning(fixture, line, field, phrase) -> None:
    result = run("prove", f"tests/hostile/{fixture}")
    assert result.returncode == 0, result.stderr
    warnings = [w for w in result.stderr.splitlines() if w.startswith("warning: ")]
    assert len(warnings) == 1, result.stderr
    assert warnings[0].startswith(f"warning: tests/hostile/{fixture}:{line}: {field}: "), warnings
    assert phrase in warnings[0]


def test_shipped_variants_are_plausible() -> None:
    from vdc_compose.variant import load_variant
    from vdc_compose.variant.plausible import plausibility_warnings

    for path in sorted((REPO / "variants").rglob("*.yaml")):
        if "modules" not in path.parts:
            variant = load_variant(path, strict=True)
            assert plausibility_warnings(variant) == [], path


def test_strict_load_raises_at_the_field() -> None:
    from vdc_compose.variant import VariantError, load_variant

    with pytest.raises(VariantError) as info:
        load_variant(HOSTILE / "unit_flow_in_lpm.yaml", strict=True)
    assert info.value.field_path == "actuators[1].valve.nominal_flow"
    assert info.value.location.line == 12


def test_table_hints_only_name_a_unit_that_makes_the_value_plausible() -> None:
    from vdc_compose.variant.plausible import check_value, range_for
    from vdc_compose.variant.schema import Cylinder, Hydraulics, Inertial

    supply = range_for(Hydraulics, "supply_pressure")
    assert check_value(supply, 20e6) is None
    assert "reads like bar (200 bar = 2e+07 Pa)" in check_value(supply, 200.0)
    assert "MPa" not in check_value(supply, 200.0)  # 200 MPa is implausible too
    assert "or MPa (20 MPa = 2e+07 Pa)" in check_value(supply, 20.0)
    bore = range_for(Cylinder, "bore")
    assert "millimetres" in check_value(bore, 80.0) and "centimetres" not in check_value(bore, 80.0)
    assert check_value(bore, 1e4).endswith("machine class")  # no unit fits: no guess
    mass = range_for(Inertial, "mass")
    assert "0.05 kg is below the plausible 0.1 kg" in check_value(mass, 0.05)
    assert "reads like tonnes (0.05 t = 50 kg)" in check_value(mass, 0.05)


def test_valve_capacity_check_leaves_a_sane_bore_alone() -> None:
    """A bore of 0.2 m (2.5x the shipped one) is plausible and composes; the capacity check
    fires only far below the joint's velocity limit."""
    from vdc_compose.sog import build_sog
    from vdc_compose.variant import load_variant

    text = (HOSTILE / "unit_bore_in_mm.yaml").read_text().replace("bore: 80.0, rod: 60.0", "bore: 0.2, rod: 0.06")
    path = HOSTILE / "_sane_bore.yaml"
    try:
        path.write_text(text)
        build_sog(load_variant(path, strict=True))
    finally:
        path.unlink()


def _models_reachable(root: type) -> set[type]:
    """Every pydantic model a variant can contain: through fields, unions, tuples and Annotated."""
    from typing import get_args

    from pydantic import BaseModel

    seen: set[type] = set()
    todo: list = [root]
    while todo:
        item = todo.pop()
        if isinstance(item, type) and issubclass(item, BaseModel):
            if item in seen:
                continue
            seen.add(item)
            todo.extend(f.annotation for f in item.model_fields.values())
        else:
            todo.extend(get_args(item))
    return seen


def test_every_declared_range_is_in_the_docs_table_and_kinds_declare_their_own() -> None:
    """Ranges live on the fields of the model that declares them (a kind's module carries its
    own, no table names a model); docs/input-files.md lists every declared field."""
    import re

    from vdc_compose.kinds.rack_and_pinion import RackAndPinionActuator
    from vdc_compose.variant.format import Variant
    from vdc_compose.variant.plausible import declared_ranges, range_for

    assert range_for(RackAndPinionActuator, "gear_ratio").unit == "m/rad"
    with pytest.raises(KeyError):
        range_for(RackAndPinionActuator, "kind")
    text = (Path(__file__).resolve().parents[1] / "docs" / "input-files.md").read_text()
    table = text[text.index("## Plausible ranges") : text.index("## Replay CSV rules")]
    documented = set(re.findall(r"([a-z_]+)`", table))
    models = _models_reachable(Variant)
    declared = {(m.__name__, field) for m in models for field, _ in declared_ranges(m)}
    assert ("RackAndPinionActuator", "gear_ratio") in declared and ("Cylinder", "bore") in declared
    missing = sorted(f"{m}.{f}" for m, f in declared if f not in documented)
    assert not missing, f"ranges the docs table omits: {missing}"
