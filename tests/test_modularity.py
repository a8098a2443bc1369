"""Modularity, measured: a subsystem a variant uses unchanged has byte-identical kernels.

For every pair of shipped variants, every subsystem whose resolved description is the
same in both (same schema object after includes and overrides) must have the same
kernel files once the variant-name prefix is normalised (manifest.json lists them).
"""

from __future__ import annotations

import itertools
import json

from conftest import SHIPPED

from vdc_compose.variant import load_variant


def normalised(path, prefix: str) -> bytes:
    return path.read_bytes().replace(prefix.encode(), b"PREFIX").replace(prefix.upper().encode(), b"PREFIX")


def descriptions(variant_path):
    v = load_variant(variant_path)
    out = {v.base.name: v.base.model_dump()}
    out.update({link.name: link.model_dump() for link in v.links})
    out.update({a.name: a.model_dump() for a in v.actuators})
    return out


def test_shared_subsystems_have_identical_kernels(composed_variants):
    compared = set()
    for a, b in itertools.combinations(SHIPPED, 2):
        da, db = descriptions(a), descriptions(b)
        ma = json.loads((composed_variants[a.stem] / "manifest.json").read_text())
        mb = json.loads((composed_variants[b.stem] / "manifest.json").read_text())
        files_a = {s["name"]: s["kernel_files"] for s in ma["subsystems"]}
        files_b = {s["name"]: s["kernel_files"] for s in mb["subsystems"]}
        for name in sorted(set(da) & set(db)):
            if da[name] != db[name]:
                continue
            for fa, fb in zip(files_a[name], files_b[name]):
                left = normalised(composed_variants[a.stem] / fa, ma["prefix"])
                right = normalised(composed_variants[b.stem] / fb, mb["prefix"])
                assert left == right, f"{name}: {fa} ({a.stem}) differs from {fb} ({b.stem})"
            compared.add(name)
    # the arm's links and actuators are among the subsystems shared unchanged
    expected = {"column", "lift_boom", "tilt_boom", "slew_actuator", "lift_cylinder", "tilt_cylinder"}
    if {"hiab033_arm", "hiab033_telescope"} <= {p.stem for p in SHIPPED}:
        assert expected <= compared


def test_normalisation_does_not_hide_a_difference(composed_variants):
    """The comparison is live: a changed parameter layout shows up after normalising."""
    folder = composed_variants["hiab033_arm"]
    text = normalised(folder / "hiab033_arm_lift_boom.c", "hiab033_arm")
    other = normalised(folder / "hiab033_arm_tilt_boom.c", "hiab033_arm")
    assert text.replace(b"lift_boom", b"X") == other.replace(b"tilt_boom", b"X")  # same kind, same code
    assert text != other  # but the names differ, so the check is not vacuous
