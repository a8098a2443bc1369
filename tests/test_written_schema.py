"""The JSON Schema of variant files as written: shipped files validate with no false error,
real mistakes are still caught, and every field is described."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from jsonschema import Draft202012Validator

from vdc_compose.variant.format import Variant
from vdc_compose.variant.written_schema import as_written, load_as_written

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p for p in (REPO / "variants").rglob("*.yaml") if "modules" not in p.parts)


@pytest.fixture(scope="module")
def validator():
    schema = as_written(Variant.model_json_schema())
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


def _errors(validator, data) -> list[str]:
    return sorted(error.message for error in validator.iter_errors(data))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_variant_validates_as_written(validator, path):
    assert _errors(validator, load_as_written(path)) == []


def _flagship():
    return load_as_written(REPO / "variants" / "hiab033_arm.yaml")


def test_an_unknown_key_beside_an_include_is_an_error(validator):
    data = _flagship()
    data["links"][1]["masss"] = 300.0
    assert any("'masss' was unexpected" in e for e in _errors(validator, data))


def test_a_wrong_type_in_an_override_is_an_error(validator):
    data = _flagship()
    data["links"][1]["inertial"] = {"mass": "heavy"}
    assert any("'heavy' is not of type 'number'" in e for e in _errors(validator, data))


def test_a_missing_required_field_without_include_is_an_error(validator):
    data = _flagship()
    del data["links"]
    assert "'links' is a required property" in _errors(validator, data)
    data = _flagship()
    data["links"][0] = {"name": "column", "parent": "base"}  # no include: joint and inertial are needed
    assert any("'joint' is a required property" in e for e in _errors(validator, data))


def test_an_unknown_actuator_kind_is_an_error(validator):
    data = _flagship()
    data["actuators"][0] = {"kind": "warp_drive", "name": "x", "joint": "slew"}
    assert _errors(validator, data)


def test_every_field_is_described():
    schema = as_written(Variant.model_json_schema())
    missing = [f"{model}.{field}" for model, spec in schema["$defs"].items() if model.endswith("__strict")
               for field, prop in spec.get("properties", {}).items() if not prop.get("description")]  # fmt: skip
    # fields the resolved model leaves undescribed and that hold no model of their own
    assert missing == [], missing


def test_cli_prints_the_as_written_schema():
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "schema"], capture_output=True, text=True)
    assert result.returncode == 0
    assert json.loads(result.stdout)["title"] == "Variant file as written"
