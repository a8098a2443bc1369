"""Hostile YAML (issue 11, item 10): alias bombs, recursive aliases, deep nesting, huge files
and floods of unknown keys are refused with exit 2, a located message, in bounded time and
memory. Each case runs ``prove`` in a child of a small wrapper process, so that the wrapper's
``RUSAGE_CHILDREN`` peak is this command's alone; an address-space limit keeps a regression
from eating the machine (it then fails with a MemoryError instead of exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import REPO

HOSTILE = REPO / "tests" / "hostile"
MAX_SECONDS = 10.0  # CPU time of the whole CLI, imports included (the refusal itself takes ms);
# CPU, not wall time: a shared machine at load 8 stretched a 3 s refusal past 10 s of wall time
MAX_RSS_MB = 400  # the CLI with CasADi and numpy imported peaks near 150 MB

_WRAPPER = textwrap.dedent(
    """
    import json, resource, subprocess, sys, time
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
    start = time.perf_counter()
    try:
        done = subprocess.run(sys.argv[1:], capture_output=True, text=True, timeout=60, preexec_fn=limit)
        code, err = done.returncode, done.stderr
    except subprocess.TimeoutExpired:
        code, err = "timeout", ""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    print(json.dumps({"code": code, "stderr": err, "wall_s": time.perf_counter() - start,
                      "seconds": usage.ru_utime + usage.ru_stime, "rss_mb": usage.ru_maxrss / 1024}))
    """
)


def run_measured(*args: str, cwd: Path = REPO) -> dict:
    """Run ``python -m vdc_compose ARGS``; exit code, stderr, CPU seconds (``seconds``), wall
    seconds and peak RSS (MB)."""
    command = [sys.executable, "-c", _WRAPPER, sys.executable, "-m", "vdc_compose", *args]
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=120)
    return json.loads(done.stdout)


def hostile_header(path: Path) -> dict[str, str]:
    """The ``# key: value`` lines at the top of a tests/hostile file."""
    header = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("# ") or ":" not in line:
            break
        key, value = line[2:].split(":", 1)
        header[key.strip()] = value.strip()
    return header


def assert_refused(result: dict, file: str, phrase: str) -> None:
    assert result["code"] == 2, result
    assert "Traceback" not in result["stderr"], result["stderr"]
    assert result["stderr"].startswith(f"error: {file}:"), result["stderr"]
    assert phrase in result["stderr"], result["stderr"]
    assert len(result["stderr"].strip().splitlines()) == 1, result["stderr"]
    assert result["seconds"] < MAX_SECONDS, result
    assert result["rss_mb"] < MAX_RSS_MB, result


@pytest.mark.parametrize(
    ("fixture", "line"),
    [
        ("alias_bomb.yaml", 10),
        ("alias_selfref.yaml", 5),
        ("deep_nesting.yaml", 5),
        ("deep_nesting_block.yaml", 36),
        ("yaml_python_tag.yaml", 5),
        ("yaml_custom_tag.yaml", 5),
        ("yaml_bad_timestamp.yaml", 5),
        ("yaml_bad_int.yaml", 5),
    ],
)
def test_hostile_yaml_is_refused_quickly_in_bounded_memory(fixture: str, line: int) -> None:
    path = HOSTILE / fixture
    header = hostile_header(path)
    assert header["expect-exit"] == "2"
    result = run_measured("prove", f"tests/hostile/{fixture}")
    assert_refused(result, f"tests/hostile/{fixture}:{line}", header["expect-message"])


def test_alias_bomb_through_compose_writes_nothing(tmp_path: Path) -> None:
    result = run_measured("compose", str(HOSTILE / "alias_bomb.yaml"), "-o", str(tmp_path / "out"))
    assert result["code"] == 2, result
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_ten_megabyte_file_is_refused_by_size(tmp_path: Path) -> None:
    lines = ["name: big", "links:", "  - name: l"] + [f"    unknown_key_{i}: {i}" for i in range(280_000)]
    (tmp_path / "big.yaml").write_text("\n".join(lines) + "\n")
    assert (tmp_path / "big.yaml").stat().st_size > 8e6
    result = run_measured("prove", "big.yaml", cwd=tmp_path)
    assert_refused(result, "big.yaml:1", "file is larger than 256 kB")


def test_many_unknown_keys_are_reported_in_linear_time(tmp_path: Path) -> None:
    """18k unknown keys (just under the size limit): the old quadratic error filter took
    ~40 s for 16k; the message lists a few and counts the rest."""
    keys = 18_000
    lines = ["name: flood", "links:", "  - name: l"] + [f"    k{i}: 1" for i in range(keys)]
    (tmp_path / "flood.yaml").write_text("\n".join(lines) + "\n")
    result = run_measured("prove", "flood.yaml", cwd=tmp_path)
    assert_refused(result, "flood.yaml:3", "links[0].parent: required field is missing")
    assert "flood.yaml:4: links[0].k0" in result["stderr"]
    assert f"and {keys + 2 - 3} more" in result["stderr"], result["stderr"]
    assert len(result["stderr"]) < 600


def test_error_filter_is_linear() -> None:
    """``_independent_errors`` on 200k errors in well under a second (quadratic: hours)."""
    import time

    from vdc_compose.variant.loader import _independent_errors

    errors = [{"type": "extra_forbidden", "loc": ("links", 0, f"k{i}")} for i in range(200_000)]
    errors.append({"type": "too_short", "loc": ("links",)})
    start = time.process_time()
    kept = _independent_errors(errors)
    assert time.process_time() - start < 2.0
    assert len(kept) == 200_000 and all(e["type"] == "extra_forbidden" for e in kept)


def test_include_bomb_is_bounded(tmp_path: Path) -> None:
    """Includes that include each other ten times per level: bounded like aliases."""
    for level in range(6):
        body = "\n".join(f"k{i}: {{include: level{level + 1}.yaml}}" for i in range(10))
        (tmp_path / f"level{level}.yaml").write_text(body + "\n")
    (tmp_path / "level6.yaml").write_text("leaf: 1\n")
    (tmp_path / "root.yaml").write_text("name: include_bomb\nbomb: {include: level0.yaml}\n")
    result = run_measured("prove", "root.yaml", cwd=tmp_path)
    assert result["code"] == 2, result
    assert "more than 1000 includes" in result["stderr"] or "more than 100000 values" in result["stderr"]
    assert result["seconds"] < MAX_SECONDS and result["rss_mb"] < MAX_RSS_MB, result


def test_latin1_variant_names_file_and_line(tmp_path: Path) -> None:
    (tmp_path / "latin.yaml").write_bytes(b"name: x\ndescription: Kran \xe4\n")
    result = run_measured("prove", "latin.yaml", cwd=tmp_path)
    assert_refused(result, "latin.yaml:2", "not UTF-8")


def test_limits_leave_the_shipped_variants_alone() -> None:
    from vdc_compose.variant import load_variant

    for path in sorted((REPO / "variants").rglob("*.yaml")):
        if "modules" not in path.parts:
            load_variant(path)
