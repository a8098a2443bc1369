"""Output folders on disk: never over the user's files, crash-safe swap, verified "up to date",
and errors of the machine (full disk, broken install) named with their path (exit 1)."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import textwrap
import time

import pytest
from conftest import REPO, VARIANTS
from typer.testing import CliRunner

from vdc_compose import pipeline
from vdc_compose.codegen import writer

SMALL = VARIANTS / "hsea_1dof.yaml"  # the quickest shipped variant to compose (~2 s)


def tree(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def run_python(script: str, *args, timeout=120):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(script), *map(str, args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


def users_folder(tmp_path):
    folder = tmp_path / "out"
    (folder / "thesis").mkdir(parents=True)
    (folder / "notes.txt").write_text("my notes")
    (folder / "thesis" / "chapter1.tex").write_text("\\chapter{VDC}")
    return folder


def orphans(parent):
    return sorted(p.name for p in parent.iterdir() if ".new-" in p.name or ".old-" in p.name)


# -- item 7: never delete what the tool did not write --------------------------------------
def test_a_folder_of_the_users_is_refused_and_survives(tmp_path):
    folder = users_folder(tmp_path)
    with pytest.raises(writer.OutputFolderError, match="never deletes files it did not write"):
        writer.write_folder_atomically(folder, {"summary.json": b"{}\n"}, command="simulate")
    assert (folder / "notes.txt").read_text() == "my notes"
    assert (folder / "thesis" / "chapter1.tex").is_file()
    assert sorted(p.name for p in folder.iterdir()) == ["notes.txt", "thesis"]


def test_cli_simulate_refuses_a_folder_of_the_users_before_simulating(tmp_path):
    folder = users_folder(tmp_path)
    run = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(SMALL), "--scenario",
                          "hsea_soft_contact", "-o", str(folder)], cwd=REPO, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=300)  # fmt: skip
    assert run.returncode == 2, run.stderr
    assert str(folder) in run.stderr and "notes.txt" in run.stderr and "Traceback" not in run.stderr
    assert (folder / "notes.txt").read_text() == "my notes" and (folder / "thesis" / "chapter1.tex").is_file()


def test_cli_compose_refuses_a_variant_folder_of_the_users(tmp_path):
    (tmp_path / "hsea_1dof").mkdir()
    (tmp_path / "hsea_1dof" / "notes.txt").write_text("mine")
    result = CliRunner().invoke(_app(), ["compose", str(SMALL), "-o", str(tmp_path)])
    assert result.exit_code == 2 and isinstance(result.exception, SystemExit), result.output
    assert "hsea_1dof" in result.output and "notes.txt" in result.output
    assert [p.name for p in (tmp_path / "hsea_1dof").iterdir()] == ["notes.txt"]


def test_a_previous_output_is_replaced_and_the_users_files_are_kept(tmp_path):
    folder = tmp_path / "sim"
    writer.write_folder_atomically(folder, {"summary.json": b"1", "old_plot.png": b"png"}, command="simulate")
    (folder / "notes.txt").write_text("my notes")
    (folder / "thesis").mkdir()
    (folder / "thesis" / "chapter1.tex").write_text("text")
    writer.write_folder_atomically(folder, {"summary.json": b"2", "trace.csv": b"t"}, command="simulate")
    assert tree(folder) == {"summary.json": b"2", "trace.csv": b"t", "notes.txt": b"my notes",
                            "thesis/chapter1.tex": b"text", writer.MARKER: tree(folder)[writer.MARKER]}  # fmt: skip
    assert json.loads(tree(folder)[writer.MARKER])["files"].keys() == {"summary.json", "trace.csv"}
    assert writer.verify(folder, "simulate")


def test_an_unlisted_file_that_would_be_overwritten_is_refused(tmp_path):
    folder = tmp_path / "sim"
    writer.write_folder_atomically(folder, {"summary.json": b"1"}, command="simulate")
    (folder / "trace.csv").write_text("the user's trace")
    with pytest.raises(writer.OutputFolderError, match="trace.csv"):
        writer.write_folder_atomically(folder, {"summary.json": b"2", "trace.csv": b"ours"}, command="simulate")
    assert (folder / "trace.csv").read_text() == "the user's trace"


def test_the_output_of_another_command_is_refused(tmp_path):
    folder = tmp_path / "x"
    writer.write_folder_atomically(folder, {"manifest.json": b"{}"}, command="compose")
    with pytest.raises(writer.OutputFolderError, match="compose"):
        writer.write_folder_atomically(folder, {"summary.json": b"{}"}, command="simulate")
    assert (folder / "manifest.json").is_file()


def test_an_output_written_before_markers_is_adopted(tmp_path):
    folder = tmp_path / "hsea_1dof"
    folder.mkdir()
    (folder / "manifest.json").write_text('{"input_hash": "old"}')
    (folder / "hsea_1dof.c").write_text("old")
    (folder / "notes.txt").write_text("mine")
    writer.write_folder_atomically(folder, {"manifest.json": b"{}", "hsea_1dof.c": b"new"})
    assert (folder / "hsea_1dof.c").read_text() == "new" and (folder / "notes.txt").read_text() == "mine"


# -- item 8: atomic, crash-safe swap; "up to date" verifies every file -----------------------
def test_exchange_swaps_two_folders(tmp_path):
    from vdc_compose.codegen.exchange import exchange

    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "x").write_text("a")
    (tmp_path / "b" / "x").write_text("b")
    if not exchange(tmp_path / "a", tmp_path / "b"):
        pytest.skip("no renameat2(RENAME_EXCHANGE) on this OS or file system")
    assert (tmp_path / "a" / "x").read_text() == "b" and (tmp_path / "b" / "x").read_text() == "a"


KILLED_BETWEEN_RENAMES = """
    import os, sys
    from vdc_compose.codegen import writer
    writer.exchange = lambda a, b: False  # the fallback: two renames
    real_rename, calls = os.rename, []
    def rename(a, b):
        calls.append((a, b))
        if len(calls) == 2:
            os._exit(9)  # killed: no finally, no except
        real_rename(a, b)
    os.rename = rename
    from vdc_compose import pipeline
    pipeline.compose(sys.argv[1], sys.argv[2], force=True)
"""


def test_compose_killed_between_the_renames_is_recovered_by_the_next_run(tmp_path):
    target = pipeline.compose(SMALL, tmp_path).target
    before = tree(target)
    killed = run_python(KILLED_BETWEEN_RENAMES, SMALL, tmp_path)
    assert killed.returncode == 9, killed.stderr
    assert not target.exists() and len(orphans(tmp_path)) == 2  # the half swap of the issue
    again = pipeline.compose(SMALL, tmp_path)
    assert not again.written  # the complete new copy was restored: up to date
    assert tree(target) == before and writer.verify(target, "compose")
    assert orphans(tmp_path) == []


KILLED_AFTER_EXCHANGE = """
    import os, sys
    from pathlib import Path
    from vdc_compose.codegen import writer
    real = writer.exchange
    def exchange(a, b):
        assert real(a, b)
        os._exit(9)
    writer.exchange = exchange
    writer.write_folder_atomically(Path(sys.argv[1]), {"a.c": b"new", "b.c": b"new"})
"""


def test_killed_after_the_exchange_leaves_the_new_folder_and_the_orphan_is_cleaned(tmp_path):
    from vdc_compose.codegen.exchange import exchange

    target = tmp_path / "v"
    writer.write_folder_atomically(target, {"a.c": b"old"})
    (tmp_path / "p1").mkdir()
    (tmp_path / "p2").mkdir()
    if not exchange(tmp_path / "p1", tmp_path / "p2"):
        pytest.skip("no renameat2(RENAME_EXCHANGE)")
    (tmp_path / "p1").rmdir()
    (tmp_path / "p2").rmdir()
    killed = run_python(KILLED_AFTER_EXCHANGE, target)
    assert killed.returncode == 9, killed.stderr
    assert (target / "a.c").read_bytes() == b"new" and len(orphans(tmp_path)) == 1
    writer.write_folder_atomically(target, {"a.c": b"newer"})
    assert (target / "a.c").read_bytes() == b"newer" and not (target / "b.c").exists()
    assert orphans(tmp_path) == []


def test_a_crash_while_staging_leaves_the_target_and_the_partial_copy_is_removed(tmp_path, monkeypatch):
    target = tmp_path / "v"
    writer.write_folder_atomically(target, {"a.c": b"old"})
    partial = tmp_path / ".v.new-crashed"
    partial.mkdir()
    (partial / "a.c").write_bytes(b"ne")  # no marker: incomplete
    os.rename(target, tmp_path / ".v.old-crashed")  # and the target itself half-swapped away
    writer.recover_swap(target)
    assert (target / "a.c").read_bytes() == b"old" and orphans(tmp_path) == []


@pytest.mark.parametrize("damage", ["truncate", "delete", "edit"])
def test_a_damaged_folder_is_recomposed_not_up_to_date(tmp_path, damage):
    target = pipeline.compose(SMALL, tmp_path).target
    before = tree(target)
    source = target / "hsea_1dof.c"
    if damage == "truncate":
        source.write_bytes(source.read_bytes()[:100])
    elif damage == "delete":
        source.unlink()
    else:
        source.write_text(source.read_text().replace("status", "stat_s", 1))
    again = pipeline.compose(SMALL, tmp_path)
    assert again.written and tree(target) == before


WRITE_LOOP = """
    import sys
    from pathlib import Path
    from vdc_compose.codegen import writer
    target, tag = Path(sys.argv[1]), sys.argv[2]
    for i in range(40):
        files = {f"k{j}.c": f"{tag} {i} {j}".encode() * 2000 for j in range(8)}
        writer.write_folder_atomically(target, {**files, "manifest.json": tag.encode()})
"""


def test_two_concurrent_writers_end_in_one_complete_folder_never_missing(tmp_path):
    target = tmp_path / "v"
    writer.write_folder_atomically(target, {"manifest.json": b"start"})
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    procs = [subprocess.Popen([sys.executable, "-c", textwrap.dedent(WRITE_LOOP), str(target), tag], cwd=REPO,
                              env=env, stderr=subprocess.PIPE, text=True) for tag in ("a", "b")]  # fmt: skip
    missing = 0
    while any(p.poll() is None for p in procs):
        missing += not (target / "manifest.json").is_file()
        time.sleep(0.001)
    assert [p.wait() for p in procs] == [0, 0], [p.stderr.read() for p in procs]
    assert missing == 0  # the exchange: the folder is always there, old or new
    assert writer.verify(target, "compose") and orphans(tmp_path) == []
    tag = (target / "manifest.json").read_text()
    assert all((target / f"k{j}.c").read_text().startswith(f"{tag} 39 {j}") for j in range(8))


def test_two_concurrent_force_composes_end_in_one_complete_folder(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "vdc_compose", "compose", str(SMALL), "-o", str(tmp_path), "--force"]
    procs = [subprocess.Popen(cmd, cwd=REPO, env=env, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    assert [p.wait(timeout=300) for p in procs] == [0, 0], [p.stderr.read() for p in procs]
    target = tmp_path / "hsea_1dof"
    assert writer.verify(target, "compose") and orphans(tmp_path) == []
    assert not pipeline.compose(SMALL, tmp_path).written


# -- item 13: machine errors are exit 1 and name the path -------------------------------------
def _app():
    from vdc_compose.cli import app

    return app


def test_a_full_disk_names_the_file_and_exits_1(tmp_path, monkeypatch):
    def full(path, content):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(writer, "write_durably", full)
    result = CliRunner().invoke(_app(), ["compose", str(SMALL), "-o", str(tmp_path)])
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    assert "No space left on device" in result.output and str(tmp_path / "hsea_1dof" / "Makefile") in result.output
    assert list(tmp_path.iterdir()) == [tmp_path / ".hsea_1dof.lock"]  # nothing written


def test_a_full_disk_on_a_single_file_output_exits_1(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(writer.os, "fsync", full)
    result = CliRunner().invoke(_app(), ["graph", str(SMALL), "-o", str(tmp_path / "sog.dot")])
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    assert f"{tmp_path / 'sog.dot'}" in result.output and "No space left" in result.output
    assert list(tmp_path.iterdir()) == []


def test_a_broken_install_names_the_template_folder_and_exits_1(tmp_path, monkeypatch):
    from vdc_compose.codegen import emit

    empty = tmp_path / "templates"
    empty.mkdir()
    monkeypatch.setattr(emit, "TEMPLATES", empty)
    result = CliRunner().invoke(_app(), ["compose", str(SMALL), "-o", str(tmp_path / "out")])
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    assert "broken installation" in result.output and str(empty) in result.output and ".j2" in result.output
    assert not (tmp_path / "out" / "hsea_1dof").exists()


@pytest.mark.parametrize("inject", ["rename:signal=SIGKILL:when=2", "renameat2:signal=SIGKILL:when=1"],
                         ids=["second-rename", "exchange"])  # fmt: skip
def test_compose_killed_by_strace_at_a_rename_is_recovered(tmp_path, inject):
    """The issue's reproduction: SIGKILL injected at a rename of `compose --force`."""
    import shutil

    if shutil.which("strace") is None:
        pytest.skip("strace is not installed")
    target = pipeline.compose(SMALL, tmp_path).target
    before = tree(target)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = ["strace", "-f", "-qq", "-o", os.devnull, "-e", f"inject={inject}", sys.executable, "-m",
           "vdc_compose", "compose", str(SMALL), "-o", str(tmp_path), "--force"]  # fmt: skip
    run = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    if "Operation not permitted" in run.stderr or "ptrace" in run.stderr:
        pytest.skip(f"strace cannot trace here: {run.stderr.strip()[:200]}")
    # the exchange is one renameat2: there the kill lands; the second rename(2) no
    # longer exists on Linux (the fallback's is covered by the os._exit test above)
    assert run.returncode != 0 or inject.startswith("rename:"), "the injection did not kill compose"
    again = pipeline.compose(SMALL, tmp_path)
    assert writer.verify(target, "compose") and tree(target) == before
    assert orphans(tmp_path) == [] and not again.written


def test_a_symlinked_output_folder_is_written_through_and_the_link_kept(tmp_path):
    real = tmp_path / "real"
    writer.write_folder_atomically(real, {"a.c": b"1"})
    (tmp_path / "link").symlink_to(real)
    writer.write_folder_atomically(tmp_path / "link", {"a.c": b"2"})
    assert (tmp_path / "link").is_symlink() and (real / "a.c").read_bytes() == b"2"
    assert orphans(tmp_path) == []
