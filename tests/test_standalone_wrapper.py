"""The generated ``<variant>.py`` runs without vdc-compose: standard library and numpy only.

It is run in a subprocess whose interpreter sees nothing but the generated folder and a
folder holding numpy (``python -I -S``: no site-packages, no PYTHONPATH, no editable
install), and must step exactly like the package's ``Controller``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_replay import nominal_row

from vdc_compose import Controller

SCRIPT = """
import importlib.util, json, sys
assert importlib.util.find_spec("vdc_compose") is None, "vdc_compose is importable"
assert importlib.util.find_spec("casadi") is None, "casadi is importable"
import {prefix} as wrapper
rows, real = json.loads(sys.stdin.read()), sys.argv[1]
controller = wrapper.load(real)
controller.set_param("lift_cylinder.force_gain", 1.5 * controller.get_param("lift_cylinder.force_gain"))
controller.reset()
outputs = [controller.step(row["sensors"], row["references"]) for row in rows]
print(json.dumps({{"outputs": outputs, "library": str(controller.library_path),
                  "api": sorted(n for n in dir(controller) if not n.startswith("_"))}}))
"""


def numpy_only_path(tmp_path: Path) -> Path:
    """A folder that holds numpy (and its bundled libraries) and nothing else."""
    site = Path(np.__file__).resolve().parents[1]
    folder = tmp_path / "numpy-only"
    if folder.is_dir():
        return folder
    folder.mkdir()
    for entry in site.iterdir():
        if entry.name == "numpy" or entry.name.startswith(("numpy.libs", "numpy-")):
            (folder / entry.name).symlink_to(entry)
    return folder


def run_standalone(folder: Path, prefix: str, rows: list[dict], real: str, tmp_path: Path) -> dict:
    code = f"import sys; sys.path[:0] = {[str(folder), str(numpy_only_path(tmp_path))]!r}\n"
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    result = subprocess.run([sys.executable, "-I", "-S", "-c", code + SCRIPT.format(prefix=prefix), real],
                            input=json.dumps(rows), capture_output=True, text=True, env=env, cwd=tmp_path)  # fmt: skip
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def rows_for(controller: Controller, n: int = 20) -> list[dict]:
    rows = []
    for k in range(n):
        row = nominal_row(controller, q=(0.1 + 0.002 * k, 0.3 - 0.001 * k, -1.0))
        rows.append({"sensors": {s: row[s] for s in controller.sensor_names},
                     "references": {r: row[r] for r in controller.reference_names}})  # fmt: skip
    return rows


def package_steps(folder: Path, rows: list[dict], real: str) -> list[dict]:
    controller = Controller(folder, real=real)
    controller.set_param("lift_cylinder.force_gain", 1.5 * controller.get_param("lift_cylinder.force_gain"))
    controller.reset()
    return [controller.step(row["sensors"], row["references"]) for row in rows]


@pytest.mark.parametrize("real", ["double", "float"])
def test_standalone_wrapper_steps_like_the_package(arm_generated, tmp_path, real):
    """Outside the toolchain the wrapper compiles its own folder and matches bit for bit."""
    folder = tmp_path / "hiab033_arm"
    shutil.copytree(arm_generated, folder)
    rows = rows_for(Controller(folder))
    standalone = run_standalone(folder, "hiab033_arm", rows, real, tmp_path)
    assert standalone["outputs"] == package_steps(folder, rows, real)
    assert any(out["u.lift_cylinder"] != 0.0 for out in standalone["outputs"])
    public = {n for n in dir(Controller) if not n.startswith("_")}
    assert public <= set(standalone["api"]), "the standalone wrapper lacks part of Controller's API"


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_standalone_wrapper_loads_a_prebuilt_library_of_the_right_precision(arm_generated, tmp_path):
    """``make`` leaves lib<prefix>.so: used for double, and bypassed for float (its layout differs)."""
    folder = tmp_path / "hiab033_arm"
    shutil.copytree(arm_generated, folder)
    subprocess.run(["make", "-s", "-C", str(folder), "libhiab033_arm.so"], check=True, capture_output=True)
    rows = rows_for(Controller(folder), n=3)
    double = run_standalone(folder, "hiab033_arm", rows, "double", tmp_path)
    assert Path(double["library"]) == folder / "libhiab033_arm.so"
    assert double["outputs"] == package_steps(folder, rows, "double")
    single = run_standalone(folder, "hiab033_arm", rows, "float", tmp_path)
    assert Path(single["library"]) != folder / "libhiab033_arm.so"
    assert single["outputs"] == package_steps(folder, rows, "float")
