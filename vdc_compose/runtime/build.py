"""Compile a generated folder into a shared library, cached by the hash of its sources."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
CACHE_ENV = "VDC_COMPOSE_CACHE"


class CompileError(RuntimeError):
    """The system C compiler is missing or rejected the generated sources."""


def compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if not cc:
        raise CompileError("no C compiler found: install gcc or clang, or set CC")
    return cc


def cache_dir() -> Path:
    root = os.environ.get(CACHE_ENV)
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "vdc-compose"


def build_shared_library(folder: Path, sources: list[str], real: str = "double",
                         extra_flags: tuple[str, ...] = (), extra_sources: tuple[Path, ...] = ()
                         ) -> Path:
    """Compile ``sources`` of ``folder`` into a cached .so and return its path."""
    if real not in ("double", "float"):
        raise ValueError("real must be 'double' or 'float'")
    cc = compiler()
    precision = ("-DVDC_FLOAT_MATH",) if real == "float" else ()
    flags = ("-O2", *STRICT_FLAGS, "-fPIC", "-shared", f"-DVDC_REAL={real}", *precision, *extra_flags)
    digest = hashlib.sha256()
    digest.update(cc.encode())
    digest.update(" ".join(flags).encode())
    files = sorted(folder.glob("*.h")) + [folder / s for s in sources] + list(extra_sources)
    for path in files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    key = digest.hexdigest()[:24]
    target = cache_dir() / f"{folder.name}-{real}-{key}.so"
    if target.exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        out = Path(tmp) / target.name
        cmd = [cc, *flags, "-I", str(folder), *[str(folder / s) for s in sources],
               *[str(s) for s in extra_sources], "-o", str(out), "-lm"]  # fmt: skip
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            raise CompileError(f"compiling {folder} failed:\n{result.stderr.strip()}")
        os.replace(out, target)  # atomic: concurrent builders agree on the result
    return target
