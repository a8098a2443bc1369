"""JSON Schema of variant files as written: ``include:`` anywhere, partial overrides beside it.

The resolved model's schema (``Variant.model_json_schema()``) describes a variant after its
includes are merged, so an editor checking a file as written would flag every mapping that
takes its fields from an included file. Here every model appears twice: *strict* (its
required fields required) for a mapping without ``include``, and *partial* (nothing
required, but still no unknown key and the right types) for a mapping with ``include`` and
for everything below it, since the loader merges overrides into the included mapping
field by field. Unions become ``anyOf`` (an included actuator names no ``kind``), and a
field without a description takes its model's, so every field is described.
"""

from __future__ import annotations

import copy
from pathlib import Path

import yaml

from vdc_compose.variant.loader import INCLUDE_KEY, _Loader

REF = "#/$defs/"
INCLUDE = {
    "type": "string",
    "minLength": 1,
    "description": "path of a YAML file holding a mapping (relative to this file); the other keys "
    "of this mapping override its fields, mappings merged field by field, lists replaced",
}


def as_written(resolved: dict) -> dict:
    """The as-written schema from the resolved model's schema (pydantic's JSON Schema)."""
    defs = dict(resolved.get("$defs", {}))
    root = {key: value for key, value in resolved.items() if key != "$defs"}
    root_name = root.get("title", "Variant")
    defs[root_name] = root
    written: dict = {}
    for name, model in defs.items():
        written[name] = {"if": {"required": [INCLUDE_KEY]},
                         "then": {"$ref": f"{REF}{name}__partial"},
                         "else": {"$ref": f"{REF}{name}__strict"}}  # fmt: skip
        for key in ("title", "description"):
            if key in model:
                written[name][key] = model[key]
        written[f"{name}__strict"] = _retarget(model, defs, partial=False)
        written[f"{name}__partial"] = _retarget(model, defs, partial=True)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"{root_name} file as written",
        "description": f"A vdc-compose {root_name.lower()} file with include: and overrides; units are SI.",
        "$ref": f"{REF}{root_name}",
        "$defs": written,
    }


def _retarget(node, defs: dict, partial: bool):
    """A copy of a schema node whose references point at the strict or partial models."""
    if isinstance(node, list):
        return [_retarget(item, defs, partial) for item in node]
    if not isinstance(node, dict):
        return node
    out = {}
    for key, value in node.items():
        if key == "discriminator":
            continue  # an included mapping may leave the discriminating `kind` to its file
        if key == "required" and partial:
            continue
        if key == "$ref" and isinstance(value, str) and value.startswith(REF):
            out[key] = f"{value}__partial" if partial else value
        elif key == "oneOf":
            out["anyOf"] = _retarget(value, defs, partial)
        elif key == "properties":
            out[key] = {name: _described(_retarget(spec, defs, partial), spec, defs) for name, spec in value.items()}
        elif key == "default":
            out[key] = copy.deepcopy(value)
        else:
            out[key] = _retarget(value, defs, partial)
    if node.get("type") == "object" and "properties" in node:
        out["properties"][INCLUDE_KEY] = dict(INCLUDE)
    return out


def _described(spec: dict, original: dict, defs: dict) -> dict:
    """A field without a description of its own takes the description of the model it holds."""
    if "description" in spec:
        return spec
    if "const" in original:
        return {**spec, "description": f"kind tag: always `{original['const']}` for this model"}
    if original.get("type") == "array" and isinstance(original.get("items"), dict):
        return _described(spec, original["items"], defs)
    for candidate in (original, *original.get("anyOf", ()), *original.get("oneOf", ())):
        ref = candidate.get("$ref", "") if isinstance(candidate, dict) else ""
        if ref.startswith(REF) and defs.get(ref[len(REF) :], {}).get("description"):
            return {**spec, "description": defs[ref[len(REF) :]]["description"]}
    return spec


def load_as_written(path: str | Path):
    """A variant file's data as an editor sees it: YAML 1.2 scalars, includes not followed."""
    return yaml.load(Path(path).read_text(encoding="utf-8"), Loader=_Loader)  # noqa: S506 (a SafeLoader)
