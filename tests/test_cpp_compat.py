"""The generated PLC sources are also valid C++ (TwinCAT C++ modules may compile them as C++)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FOLDERS = sorted(
    p.parent for p in (REPO / "generated").glob("*/manifest.json") if not p.parent.name.startswith("chain_")
)


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
def test_sources_compile_as_cpp(folder):
    gxx = shutil.which("g++")
    if gxx is None:
        pytest.skip("g++ not installed")
    import json

    sources = json.loads((folder / "manifest.json").read_text())["sources"]
    result = subprocess.run([gxx, "-x", "c++", "-std=c++17", "-Wall", "-Wextra", "-Werror", "-pedantic",
                             "-fsyntax-only", "-I", str(folder), *[str(folder / s) for s in sources]],
                            capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
