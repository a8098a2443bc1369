"""Compose every hostile variant in this folder and check that it ends as its header says.

Each ``*.yaml`` here starts with comment lines that state the expected outcome::

    # expect-exit: 2
    # expect-message: <substring that must appear in stderr>
    # args: --strict        (optional extra compose arguments)

followed by the YAML body. For each file this runs
``python -m vdc_compose compose FILE -o <fresh tmp dir> [args]`` from the repository root
and checks the exit code, that the message appears (in stderr; for exit 0 in stdout or
stderr), that stderr holds no Python traceback, and, unless the expected exit is 0, that
the output folder is still empty (nothing written, not even a hidden staging folder).

    python tests/hostile/check.py [FILE.yaml ...] [-j JOBS]

prints one line per mismatch and "N passed, M failed"; exits 1 on any mismatch. CI runs
it after the test suite (.ci/run); tests/test_hostile.py runs the same check per file.
"""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
TIMEOUT_S = 600


@dataclass(frozen=True)
class Expectation:
    exit_code: int
    message: str
    args: tuple[str, ...] = ()


@dataclass
class Outcome:
    file: Path
    problems: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.problems


def read_expectation(path: Path) -> Expectation:
    """The ``# expect-exit``, ``# expect-message`` and ``# args`` header of a hostile file."""
    values: dict[str, str] = {}
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        if not line.startswith("#"):
            break
        key, sep, value = line[1:].strip().partition(":")
        if sep and key.strip() in ("expect-exit", "expect-message", "args"):
            values[key.strip()] = value.strip()
    if "expect-exit" not in values or "expect-message" not in values:
        raise ValueError(f"{path.name}: the header needs '# expect-exit:' and '# expect-message:' lines")
    return Expectation(int(values["expect-exit"]), values["expect-message"], tuple(shlex.split(values.get("args", ""))))


def check_file(path: Path) -> Outcome:
    """Compose ``path`` into a fresh folder and compare with its header."""
    outcome = Outcome(path)
    try:
        expected = read_expectation(path)
    except ValueError as exc:
        outcome.problems.append(str(exc))
        return outcome
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    with tempfile.TemporaryDirectory(prefix="vdc-hostile-") as scratch:
        out = Path(scratch) / "out"
        out.mkdir()
        cmd = [sys.executable, "-m", "vdc_compose", "compose", str(path), "-o", str(out), *expected.args]
        try:
            result = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=TIMEOUT_S,
                                    errors="replace")  # fmt: skip
        except subprocess.TimeoutExpired:
            outcome.problems.append(f"no answer within {TIMEOUT_S} s")
            return outcome
        said = result.stderr if expected.exit_code != 0 else result.stdout + result.stderr
        if result.returncode != expected.exit_code:
            outcome.problems.append(f"exit {result.returncode}, expected {expected.exit_code}")
        if expected.message not in said:
            outcome.problems.append(f"message {expected.message!r} not in the output")
        if "Traceback (most recent call last)" in result.stderr:
            outcome.problems.append("a Python traceback in stderr")
        left = sorted(p.relative_to(out).as_posix() for p in out.rglob("*"))
        if expected.exit_code != 0 and left:
            outcome.problems.append(f"wrote {len(left)} path(s): {', '.join(left[:5])}")
        if outcome.problems:
            tail = (result.stderr.strip() or result.stdout.strip()).splitlines()[-3:]
            outcome.problems.append("stderr ends: " + " | ".join(tail))
    return outcome


def hostile_files() -> list[Path]:
    return sorted(HERE.glob("*.yaml"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="*", type=Path, help="hostile files (default: every *.yaml here)")
    parser.add_argument("-j", "--jobs", type=int, default=2, help="composes run at once (default 2)")
    args = parser.parse_args(argv)
    files = [p.resolve() for p in args.files] or hostile_files()
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        outcomes = list(pool.map(check_file, files))
    failed = [o for o in outcomes if not o.passed]
    for outcome in failed:
        print(f"FAIL {outcome.file.name}:")
        for problem in outcome.problems:
            print(f"  - {problem}")
    print(f"{len(outcomes) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
