"""External tools some tests need (cross compilers, qemu-user, clang with libFuzzer).

Locally a missing tool skips the test that needs it. Under CI (``CI=true``, as ``.ci/run``
is run) it fails instead: ``.ci/run`` installs these tools, so a missing one there means
the install step broke, and a silent skip would hide that those checks did not run.
"""

from __future__ import annotations

import os
import shutil

import pytest


def running_in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def missing(what: str, hint: str) -> None:
    """Skip locally, fail under CI, naming what is missing and where it comes from."""
    message = f"{what} not available ({hint})"
    if running_in_ci():
        pytest.fail(f"{message}: CI=true, so this check must run; .ci/run should have installed it")
    pytest.skip(f"{message}: this check was not run")


def require_tool(name: str, package: str) -> str:
    """Absolute path of ``name`` on PATH; skip (locally) or fail (CI) when it is absent."""
    path = shutil.which(name)
    if path is None:
        missing(name, f"Debian package {package}")
    return path
