"""Malformed variants: the CLI refuses each with one located paragraph and exit code 2.

Every fixture under ``tests/malformed/`` holds exactly one mistake (stated in its first
comment line). For each, ``vdc-compose compose`` is run as a real subprocess and must

* exit with code 2 and write nothing,
* print a single short paragraph on stderr, no traceback, of the form
  ``error: <file>:<line>: <field.path>: <reason>``,
* name the right file (the fixture, or the included / missing file for include problems),
  the exact line of the offending field in that file, the field path and the reason.

Helper files that are included by the fixtures (and are not variants themselves) live in
``tests/malformed/parts/``.
"""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MALFORMED = REPO / "tests" / "malformed"
PARTS = MALFORMED / "parts"
MODULES = "variants/modules"

# error: <file>:<line>: [<field.path>: ]<reason>
MESSAGE = re.compile(
    r"^error: (?P<file>[^\s:]+):(?P<line>\d+): (?:(?P<path>[A-Za-z_][\w.\[\]]*): )?(?P<reason>.+)$",
    re.DOTALL,
)


@dataclass(frozen=True)
class Case:
    fixture: str  # file name under tests/malformed/
    line: int  # expected line of the offending field in ``file``
    path: str | None  # expected field path; None when the message has none (whole file)
    reasons: tuple[str, ...]  # phrases that must all appear in the reason
    file: str | None = None  # repo-relative file the message must name; default the fixture
    xfail: str | None = None  # reason, when the package currently gets this case wrong
    also: tuple[str, ...] = field(default=())  # further phrases anywhere in the message

    @property
    def source(self) -> Path:
        return MALFORMED / self.fixture

    @property
    def named_file(self) -> str:
        return self.file or f"tests/malformed/{self.fixture}"


CASES = [
    # --- YAML level -------------------------------------------------------------------
    Case("yaml_syntax_error.yaml", 3, None, ("YAML syntax error", "mapping values are not allowed")),
    Case(
        "yaml_unclosed_bracket.yaml",
        6,
        None,
        ("YAML syntax error", "expected ',' or ']'"),
    ),
    Case("duplicate_key.yaml", 8, "links[0].inertial.mass", ("duplicate key",)),
    Case("empty_file.yaml", 1, None, ("file is empty", "expected a mapping")),
    Case(
        "top_level_list.yaml",
        2,
        None,
        ("must hold a mapping at top level",),
    ),
    # --- includes ---------------------------------------------------------------------
    Case(
        "unknown_library_part.yaml",
        5,
        "links[1].include",
        ("not in the shipped module library",),
        also=("'vdc:modules/links/hiab033_no_such_boom.yaml'", "its links are hiab033_column.yaml, "),
    ),
    Case(
        "library_path_outside_modules.yaml",
        4,
        "links[0].include",
        ("unknown library path 'vdc:variants/hiab033_arm.yaml'", "vdc:modules/<group>/<part>.yaml"),
    ),
    Case(
        "missing_include.yaml",
        5,
        "links[1]",
        ("does not exist",),
        also=(f"'{MODULES}/links/hiab033_no_such_boom.yaml'",),
    ),
    Case(
        "missing_nested_include.yaml",
        3,
        "actuators[0].valve",
        ("does not exist",),
        file="tests/malformed/parts/actuator_missing_valve_file.yaml",
        also=(f"'{MODULES}/valves/ng6_99lpm.yaml'",),
    ),
    Case(
        "include_cycle.yaml",
        2,
        "links[0]",
        ("include cycle",),
        file="tests/malformed/parts/cycle_b.yaml",
        also=(
            "tests/malformed/include_cycle.yaml -> tests/malformed/parts/cycle_a.yaml -> "
            "tests/malformed/parts/cycle_b.yaml -> tests/malformed/parts/cycle_a.yaml",
        ),
    ),
    Case(
        "empty_include.yaml",
        1,
        "links[0]",
        ("file is empty",),
        file="tests/malformed/parts/empty_link.yaml",
    ),
    # --- schema: keys and types -------------------------------------------------------
    Case("unknown_key.yaml", 5, "links[0].colour", ("unknown key",)),
    Case("wrong_type.yaml", 6, "links[0].inertial.mass", ("valid number", "'heavy'")),
    Case("quoted_number.yaml", 6, "links[0].inertial.mass", ("valid number", "'180'")),
    Case(
        "bool_as_number.yaml",
        6,
        "links[0].inertial.mass",
        ("valid number",),
    ),
    Case(
        "unknown_actuator_kind.yaml",
        9,
        "actuators[1].kind",
        ("triangle_cylindre", "triangle_cylinder"),
    ),
    # --- schema: physics --------------------------------------------------------------
    Case("negative_mass.yaml", 6, "links[0].inertial.mass", ("greater than 0", "-180.0")),
    Case("inertia_not_positive_definite.yaml", 6, "links[0].inertial.inertia", ("positive definite",)),
    Case("joint_limits_inverted.yaml", 6, "links[0].joint.limits", ("must be below upper",)),
    Case("non_unit_axis.yaml", 6, "links[0].joint.axis", ("unit vector",)),
    Case("stroke_not_positive.yaml", 9, "actuators[1].cylinder.stroke", ("greater than 0",)),
    Case("rod_thicker_than_bore.yaml", 9, "actuators[1].cylinder", ("must be thinner than the bore",)),
    Case(
        "cylinder_without_valve.yaml",
        8,
        "actuators[1].valve",
        ("required field is missing",),
    ),  # the field is absent, so the location is the actuator entry ('- name: lift_cylinder')
    # --- graph (SOG) and transmissions ------------------------------------------------
    Case(
        "triangle_cannot_close.yaml",
        10,
        "actuators[1].mount",
        ("triangle cannot close over the joint range",),
        also=("[0.15, 0.75] m",),
    ),
    Case("link_loop.yaml", 10, "links[2].parent", ("loop", "arm_a -> arm_b -> arm_a")),
    Case("link_self_parent.yaml", 6, "links[1].parent", ("loop", "lift_boom -> lift_boom")),
    Case("parent_does_not_exist.yaml", 6, "links[1].parent", ("'mast'", "neither the base nor a link")),
    Case("joint_two_actuators.yaml", 9, "actuators[1].joint", ("already driven", "'slew_actuator'")),
    Case("undefined_joint.yaml", 9, "actuators[1].joint", ("'luft'", "is not a joint of this variant")),
    Case("tcp_link_unknown.yaml", 13, "reference.tcp_link", ("'jib'", "is not a link")),
    Case("tcp_weight_off_path.yaml", 14, "reference.weights.telescope", ("'telescope'", "base and the TCP")),
    Case("tcp_too_few_joints.yaml", 11, "reference.tcp_link", ("at least 3 actuated joints",)),
    Case("backlash_bounds_inverted.yaml", 9, "actuators[0].backlash", ("bounds inverted for c_r",)),
    Case("floating_base_without_signals.yaml", 5, "base.signals", ("needs its pose estimate signals",)),
    Case("spring_negative_stiffness.yaml", 9, "actuators[0].spring.k_outer", ("greater than 0",)),
    Case("spring_pretension_inverted.yaml", 8, "actuators[0].spring", ("pretension zone inverted",)),
    Case("linear_controller_without_hsea.yaml", 7, "controller", ("series_elastic_cylinder",)),
    # The two below blame a field that the fixture takes unchanged from a module, so the
    # message names that module file and line (where the field was set). For a block
    # mapping such as the lift boom's 'joint:' (line 5) the loader locates the value, i.e.
    # its first key ('name: lift', line 6).
    Case(
        "joint_without_actuator.yaml",
        6,
        "links[1].joint",
        ("joint 'lift' has no actuator",),
        file=f"{MODULES}/links/hiab033_lift_boom.yaml",
    ),
    Case(
        "passive_joint_actuated.yaml",
        4,
        "actuators[0].joint",
        ("declared passive",),
        file=f"{MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml",
    ),
    # Helical rotary actuator and spherical wrist (P-IV).
    Case("helical_range_beyond_stroke.yaml", 10, "actuators[1].gear_ratio", ("piston", "outside the stroke")),
    Case("helical_gear_ratio_negative.yaml", 10, "actuators[1].gear_ratio", ("greater than 0",)),
    Case("wrist_two_grippers.yaml", 11, "tool", ("one tool object",)),
    Case(
        "helical_on_prismatic_joint.yaml",
        4,
        "actuators[1].kind",
        ("helical_rotary actuator drives a revolute joint", "'wrist_pitch' is prismatic"),
        file=f"{MODULES}/actuators/hiab033_wrist_pitch_helical.yaml",
    ),
]


def _params():
    for case in CASES:
        marks = [pytest.mark.xfail(strict=True, reason=case.xfail)] if case.xfail else []
        yield pytest.param(case, id=case.fixture.removesuffix(".yaml"), marks=marks)


def _compose(path: Path, out: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "vdc_compose", "compose", str(path), "-o", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )


def _assert_nothing_written(out: Path) -> None:
    assert not out.exists() or not any(out.iterdir()), f"files were written: {list(out.rglob('*'))}"


@pytest.mark.parametrize("case", list(_params()))
def test_cli_refuses_malformed_variant(case: Case, tmp_path: Path) -> None:
    assert case.source.is_file(), case.source
    out = tmp_path / "out"
    result = _compose(case.source, out)
    stderr = result.stderr

    assert result.returncode == 2, f"exit {result.returncode}\nstdout: {result.stdout}\nstderr: {stderr}"
    _assert_nothing_written(out)
    assert "wrote" not in result.stdout

    # one short paragraph, no traceback
    assert "Traceback" not in stderr, stderr
    assert stderr.strip(), "nothing on stderr"
    lines = stderr.strip().splitlines()
    assert len(lines) < 6, stderr
    assert "" not in (line.strip() for line in lines), f"more than one paragraph:\n{stderr}"

    match = MESSAGE.match(stderr.strip())
    assert match, f"not 'error: <file>:<line>: ...':\n{stderr}"
    assert match["file"] == case.named_file, stderr
    assert int(match["line"]) == case.line, stderr
    if case.path is None:
        assert match["path"] is None, stderr
    else:
        assert match["path"] == case.path, stderr
    for phrase in case.reasons:
        assert phrase in match["reason"], f"{phrase!r} not in the reason:\n{stderr}"
    for phrase in case.also:
        assert phrase in stderr, f"{phrase!r} not in the message:\n{stderr}"


def test_every_fixture_has_a_case_and_a_comment() -> None:
    covered = {case.fixture for case in CASES}
    fixtures = {p.name for p in MALFORMED.glob("*.yaml")}
    assert fixtures == covered, f"uncovered: {fixtures - covered}, missing: {covered - fixtures}"
    for path in [*MALFORMED.glob("*.yaml"), *PARTS.glob("*.yaml")]:
        first = path.read_text(encoding="utf-8").splitlines()[0]
        assert first.startswith("# "), f"{path.name} must start with a comment stating its mistake"


# --- control: the skeleton the fixtures are built from is valid -------------------------


def test_baseline_skeleton_loads_and_decomposes() -> None:
    from vdc_compose.sog import build_sog
    from vdc_compose.variant import load_variant

    sog = build_sog(load_variant(PARTS / "baseline_ok.yaml"))
    assert {n.name for n in sog.nodes} >= {"base", "column", "lift_boom", "slew_actuator", "lift_cylinder"}


def test_baseline_skeleton_composes_through_the_cli(tmp_path: Path) -> None:
    result = _compose(PARTS / "baseline_ok.yaml", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out" / "baseline_ok").is_dir()


# --- library level ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fixture", "file", "line", "field_path", "phrase"),
    [
        ("negative_mass.yaml", "negative_mass.yaml", 6, "links[0].inertial.mass", "greater than 0"),
        ("duplicate_key.yaml", "duplicate_key.yaml", 8, "links[0].inertial.mass", "duplicate key"),
        ("stroke_not_positive.yaml", "stroke_not_positive.yaml", 9, "actuators[1].cylinder.stroke", "greater than 0"),
        ("missing_include.yaml", "missing_include.yaml", 5, "links[1]", "does not exist"),
        (
            "missing_nested_include.yaml",
            "parts/actuator_missing_valve_file.yaml",
            3,
            "actuators[0].valve",
            "does not exist",
        ),
        ("yaml_syntax_error.yaml", "yaml_syntax_error.yaml", 3, "", "YAML syntax error"),
    ],
)
def test_load_variant_raises_located_error(fixture, file, line, field_path, phrase) -> None:
    from vdc_compose.variant import VariantError, load_variant

    with pytest.raises(VariantError) as info:
        load_variant(MALFORMED / fixture)
    err = info.value
    assert err.location.line == line
    assert Path(err.location.file).resolve() == (MALFORMED / file).resolve()
    assert err.field_path == field_path
    assert phrase in err.message
    assert f":{line}: " in str(err)


@pytest.mark.parametrize(
    ("fixture", "line", "field_path", "phrase"),
    [
        ("link_loop.yaml", 10, "links[2].parent", "loop"),
        ("joint_two_actuators.yaml", 9, "actuators[1].joint", "already driven"),
        ("triangle_cannot_close.yaml", 10, "actuators[1].mount", "cannot close"),
    ],
)
def test_build_sog_raises_located_error(fixture, line, field_path, phrase) -> None:
    """These load fine and are refused when the SOG is built."""
    from vdc_compose.sog import build_sog
    from vdc_compose.variant import VariantError, load_variant

    variant = load_variant(MALFORMED / fixture)
    with pytest.raises(VariantError) as info:
        build_sog(variant)
    err = info.value
    assert err.location.line == line
    assert Path(err.location.file).resolve() == (MALFORMED / fixture).resolve()
    assert err.field_path == field_path
    assert phrase in err.message


def test_single_mistake_does_not_announce_more_problems() -> None:
    from vdc_compose.variant import VariantError, load_variant

    with pytest.raises(VariantError) as info:
        load_variant(MALFORMED / "negative_mass.yaml")
    assert "more problem" not in str(info.value), str(info.value)
