"""The generated CMakeLists.txt: a static library in double and float, with the strict flags."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

# cmake comes with the test extra (fmpy depends on it); under CI=true a missing one fails
pytestmark = pytest.mark.skipif(shutil.which("cmake") is None and os.environ.get("CI") != "true", reason="needs cmake")


def cmake_build(folder: Path, build: Path, *options: str) -> subprocess.CompletedProcess:
    configure = subprocess.run(["cmake", "-S", str(folder), "-B", str(build), "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON",
                                *options], capture_output=True, text=True)  # fmt: skip
    assert configure.returncode == 0, configure.stderr
    return subprocess.run(["cmake", "--build", str(build), "-j", "2"], capture_output=True, text=True)


@pytest.mark.parametrize("real", ["double", "float"])
def test_cmake_builds_the_static_library(arm_generated, tmp_path, real):
    folder = tmp_path / "src"
    shutil.copytree(arm_generated, folder)
    result = cmake_build(folder, tmp_path / "build", f"-DVDC_REAL={real}")
    assert result.returncode == 0, result.stdout + result.stderr
    archive = tmp_path / "build" / "libhiab033_arm.a"
    members = subprocess.run(["ar", "t", str(archive)], capture_output=True, text=True, check=True).stdout.split()
    sources = json.loads((folder / "manifest.json").read_text())["sources"]
    assert sorted(m.removesuffix(".o").removesuffix(".c") for m in members) == sorted(s[:-2] for s in sources)
    commands = json.loads((tmp_path / "build" / "compile_commands.json").read_text())
    assert len(commands) == len(sources)
    for entry in commands:
        flags = entry["command"].split()
        assert {"-Wall", "-Wextra", "-Werror", "-pedantic", f"-DVDC_REAL={real}"} <= set(flags)
        assert "-std=c99" in flags
        assert ("-DVDC_FLOAT_MATH" in flags) == (real == "float")


def test_cmake_build_fails_on_a_warning(arm_generated, tmp_path):
    """-Werror is in force: a source with an unused variable does not build."""
    folder = tmp_path / "src"
    shutil.copytree(arm_generated, folder)
    glue = folder / "hiab033_arm.c"
    glue.write_text(glue.read_text() + "\nstatic int vdc_unused_for_test(void) { int x; return 0; }\n")
    result = cmake_build(folder, tmp_path / "build")
    assert result.returncode != 0
    assert "unused" in result.stdout + result.stderr


def test_cmake_refuses_an_unknown_precision(arm_generated, tmp_path):
    configure = subprocess.run(["cmake", "-S", str(arm_generated), "-B", str(tmp_path / "b"), "-DVDC_REAL=half"],
                               capture_output=True, text=True)  # fmt: skip
    assert configure.returncode != 0 and "VDC_REAL must be double or float" in configure.stderr
