"""Every generated C kernel agrees with the CasADi function it came from (1e-12).

Each subsystem's C file is compiled into a shared library and loaded back with
``casadi.external``; both are evaluated on random, physically plausible arguments.
"""

from __future__ import annotations

import json
import subprocess

import casadi as ca
import numpy as np
import pytest
from conftest import SHIPPED

from vdc_compose.runtime.build import STRICT_FLAGS, compiler

RELATIVE = 1e-12
SIGNAL_RANGES = {
    "p_a": (0.5e6, 19.5e6), "p_b": (0.5e6, 19.5e6), "p_s": (20e6, 20e6), "p_t": (0.0, 0.0),
    "primed": (1.0, 1.0), "tau_r": (-5e4, 5e4), "f_pr_previous": (-1e5, 1e5),
    "df_pr_previous": (-1e5, 1e5),
}  # fmt: skip


def argument_values(function: ca.Function, defaults: dict[str, list[float]], rng) -> list[np.ndarray]:
    values = []
    for i in range(function.n_in()):
        name, size = function.name_in(i), function.size1_in(i)
        if name in defaults:  # a run-time parameter: its default, slightly perturbed
            v = np.array(defaults[name]) * rng.uniform(0.9, 1.1, size)
        elif name in SIGNAL_RANGES:
            v = rng.uniform(*SIGNAL_RANGES[name], size)
        else:
            v = rng.uniform(-1.0, 1.0, size)
        values.append(v)
    return values


def compiled_functions(folder, subsystem: str, tmp_path, manifest) -> ca.Function:
    prefix = manifest["prefix"]
    source = folder / f"{prefix}_{subsystem}.c"
    library = tmp_path / f"{prefix}_{subsystem}.so"
    # casadi.external reads sparsity patterns as CasADi's own 64-bit integer type.
    cmd = [compiler(), "-O2", *STRICT_FLAGS, "-fPIC", "-shared", "-DVDC_REAL=double",
           "-Dcasadi_int=long long", "-I",
           str(folder), str(source), "-o", str(library), "-lm"]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True)
    return library


@pytest.fixture(scope="module")
def manifest(arm_generated):
    return json.loads((arm_generated / "manifest.json").read_text())


@pytest.mark.parametrize("variant_path", SHIPPED, ids=lambda p: p.stem)
def test_every_kernel_matches(variant_path, composed_variants, tmp_path):
    from vdc_compose.pipeline import derive_variant

    derivation = derive_variant(variant_path)
    folder = composed_variants[variant_path.stem]
    manifest = json.loads((folder / "manifest.json").read_text())
    rng = np.random.default_rng(3)
    checked = 0
    for model in derivation.subsystems:
        defaults = {p.name: list(p.default) for p in model.params}
        library = compiled_functions(folder, model.name, tmp_path, manifest)
        for kernel in model.kernels:
            reference = kernel.function
            external = ca.external(reference.name(), str(library))
            for _ in range(40):
                args = argument_values(reference, defaults, rng)
                want = reference(*args)
                got = external(*args)
                want = want if isinstance(want, tuple) else (want,)
                got = got if isinstance(got, tuple) else (got,)
                for w, g in zip(want, got):
                    w, g = np.array(w).ravel(), np.array(g).ravel()
                    assert np.all(np.abs(w - g) <= RELATIVE * np.maximum(1.0, np.abs(w))), reference.name()
            checked += 1
    assert checked == len(derivation.kernels)


def test_comparison_detects_a_changed_kernel(arm_generated, arm_derivation, manifest, tmp_path):
    """The check is live: a kernel whose C differs from its CasADi function is caught."""
    model = arm_derivation.subsystem("lift_boom")
    folder = tmp_path / "tampered"
    folder.mkdir()
    for path in arm_generated.glob("*.h"):
        (folder / path.name).write_bytes(path.read_bytes())
    source = (arm_generated / f"{manifest['prefix']}_lift_boom.c").read_text()
    assert "=arg[0][0];" in source
    tampered = source.replace("=arg[0][0];", "=1.0001*arg[0][0];", 1)
    (folder / f"{manifest['prefix']}_lift_boom.c").write_text(tampered)
    library = compiled_functions(folder, "lift_boom", tmp_path, manifest)
    forward = next(k.function for k in model.kernels if k.role == "forward")
    external = ca.external(forward.name(), str(library))
    rng = np.random.default_rng(4)
    defaults = {p.name: list(p.default) for p in model.params}
    args = argument_values(forward, defaults, rng)
    diffs = [np.abs(np.array(w) - np.array(g)).max() for w, g in zip(forward(*args), external(*args))]
    assert max(diffs) > 1e-9
