"""Reserved names (issue 11, item 5): the lists the loader refuses are the generated folder's.

The refusals themselves are in the hostile corpus (tests/hostile/*name*.yaml); here every
committed generated folder is read to check that variant/names.py and codegen/names.py
know every file stem, glue identifier, state member and generated subsystem name the
code generator actually writes, so the lists cannot go stale without a failing test.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from vdc_compose.codegen.names import GLUE_IDENTIFIERS, declared_names
from vdc_compose.variant import load_variant
from vdc_compose.variant.names import (
    C_KEYWORDS,
    ENVIRONMENT_SUFFIX,
    GLUE_FILE_STEMS,
    GLUE_STATE_MEMBERS,
    REFERENCES_SUBSYSTEM,
    name_fields,
)

REPO = Path(__file__).resolve().parents[1]
GENERATED = REPO / "generated"
FOLDERS = sorted(p.parent.name for p in GENERATED.glob("*/manifest.json"))
FIXED_FILES = {"Makefile", "manifest.json", "proof.md", "sog.dot", "sog.svg", "bench/bench_main.c"}


def _variant_path(name: str) -> Path:
    return next(p for p in sorted(REPO.glob("variants/**/*.yaml")) if p.stem == name)


def _folder(name: str) -> tuple[Path, dict, set[str]]:
    folder = GENERATED / name
    manifest = json.loads((folder / "manifest.json").read_text())
    return folder, manifest, {s["name"] for s in manifest["subsystems"]}


@pytest.mark.parametrize("name", FOLDERS)
def test_every_file_is_the_glue_a_subsystem_or_a_known_stem(name):
    folder, manifest, subsystems = _folder(name)
    prefix = manifest["prefix"]
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        relative = path.relative_to(folder).as_posix()
        stem = Path(relative).name.rsplit(".", 1)[0]
        if relative in FIXED_FILES or stem == prefix or Path(relative).name.startswith("testbench_"):
            continue
        assert stem.startswith(prefix + "_"), relative
        rest = stem[len(prefix) + 1 :]
        assert rest in subsystems or rest in GLUE_FILE_STEMS, f"{relative}: add '{rest}' to GLUE_FILE_STEMS"


@pytest.mark.parametrize("name", FOLDERS)
def test_every_glue_identifier_is_listed(name):
    folder, manifest, subsystems = _folder(name)
    prefix = manifest["prefix"]
    glue = "".join((folder / f).read_text() for f in (f"{prefix}.h", f"{prefix}.c", f"{prefix}_config.h"))
    for identifier in sorted(set(re.findall(rf"\b{prefix}_(\w+)", glue))):
        owned = any(identifier == s or identifier.startswith(s + "_") for s in subsystems | GLUE_FILE_STEMS)
        assert owned or identifier in GLUE_IDENTIFIERS, f"{prefix}_{identifier}: add it to GLUE_IDENTIFIERS"


@pytest.mark.parametrize("name", FOLDERS)
def test_the_state_struct_members_are_subsystems_or_reserved(name):
    folder, manifest, subsystems = _folder(name)
    prefix = manifest["prefix"]
    header = (folder / f"{prefix}.h").read_text()
    body = re.search(rf"typedef struct \{{\n((?:(?!\}} \w+;).)*?)\}} {prefix}_state_t;", header, re.S).group(1)
    members = set(re.findall(r"(\w+)(?:\[\w*\])?;", body))
    assert members - subsystems <= GLUE_STATE_MEMBERS, "add the state struct's own members to GLUE_STATE_MEMBERS"
    assert GLUE_STATE_MEMBERS <= members, "a reserved member the state struct no longer has"


@pytest.mark.parametrize("name", FOLDERS)
def test_subsystems_the_generator_names_are_reserved(name):
    _, _, subsystems = _folder(name)
    variant = load_variant(_variant_path(name))
    given = {n for _, n, what in name_fields(variant) if what == "subsystem"}
    for made in subsystems - given:
        assert made == REFERENCES_SUBSYSTEM or made.endswith(ENVIRONMENT_SUFFIX), f"'{made}' is not refused at load"


def test_kernel_headers_declare_kernels_and_their_casadi_helpers():
    folder = GENERATED / "hiab033_arm"
    names = declared_names((folder / "hiab033_arm_lift_boom.h").read_text(), "hiab033_arm")
    assert {"hiab033_arm_lift_boom_forward", "hiab033_arm_lift_boom_forward_n_in",
            "hiab033_arm_lift_boom_backward_work"} <= names  # fmt: skip
    assert all(n.startswith("hiab033_arm_lift_boom_") for n in names)


def test_c_keywords_include_c99_and_c11():
    assert {"int", "restrict", "inline", "sizeof", "while", "static_assert", "alignas", "asm", "typeof"} <= C_KEYWORDS
