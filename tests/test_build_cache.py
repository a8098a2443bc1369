"""The build cache: entries verified by hash before load, rebuilt when damaged, safe under a
concurrent clear, located by platformdirs or VDC_COMPOSE_CACHE, and capped with LRU eviction.

Each test here uses a private cache (the session's shared one stays warm for the others)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import textwrap
import time

import pytest
from conftest import REPO

from vdc_compose.runtime import build

FOLDER = REPO / "generated" / "hsea_1dof"  # the smallest shipped controller (~1 s to compile)

# a Controller built, initialised and stepped in a fresh process: SIGBUS or a traceback there
# fails the test instead of killing the test run
STEP_ONCE = """
    import sys
    from vdc_compose import Controller
    c = Controller(sys.argv[1])
    assert c.reset() == 0
    out = c.step({n: 0.0 for n in c.sensor_names}, {n: 0.0 for n in c.reference_names})
    print(len(out))
"""


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("VDC_COMPOSE_CACHE", str(cache))
    return cache


def step_in_subprocess(cache, script=STEP_ONCE, timeout=300):
    env = {**os.environ, "PYTHONPATH": str(REPO), "VDC_COMPOSE_CACHE": str(cache)}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(script), str(FOLDER)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


def only_entry(cache):
    entries = sorted(cache.rglob("*.so"))
    assert len(entries) == 1, entries
    return entries[0]


def test_a_truncated_library_is_rebuilt_not_loaded(private_cache):
    assert step_in_subprocess(private_cache).returncode == 0
    entry = only_entry(private_cache)
    good = entry.read_bytes()
    with open(entry, "r+b") as handle:
        handle.truncate(1000)
    again = step_in_subprocess(private_cache)
    assert again.returncode == 0, (again.returncode, again.stderr[-2000:])
    assert entry.read_bytes() == good  # rebuilt in place of the truncated one


def test_patched_bytes_are_rebuilt_not_executed(private_cache):
    assert step_in_subprocess(private_cache).returncode == 0
    entry = only_entry(private_cache)
    good = entry.read_bytes()
    patched = bytearray(good)
    middle = len(patched) // 2
    patched[middle : middle + 16] = b"\xcc" * 16  # int3 over whatever was there
    entry.write_bytes(bytes(patched))
    again = step_in_subprocess(private_cache)
    assert again.returncode == 0, again.stderr[-2000:]
    assert entry.read_bytes() == good


def test_the_loaded_library_is_the_verified_copy(private_cache):
    from vdc_compose import Controller

    controller = Controller(FOLDER)
    entry = only_entry(private_cache)
    recorded = entry.with_name(entry.name + ".sha256").read_text().strip()
    assert hashlib.sha256(controller.library_path.read_bytes()).hexdigest() == recorded
    assert controller.library_path != entry  # a clear or eviction cannot pull it away


CLEAR_LOOP = """
    import shutil, sys, time
    from pathlib import Path
    cache, stop = Path(sys.argv[1]), Path(sys.argv[2])
    clears = 0
    while not stop.exists():
        shutil.rmtree(cache, ignore_errors=True)
        clears += 1
        time.sleep(0.002)
    print(clears)
"""

USE_LOOP = """
    import sys
    from vdc_compose import Controller
    for i in range(4):
        c = Controller(sys.argv[1], real="double" if i % 2 == 0 else "float")
        assert c.reset() == 0
        c.step({n: 0.0 for n in c.sensor_names}, {n: 0.0 for n in c.reference_names})
    print("ok")
"""


def test_using_the_cache_while_another_process_clears_it(private_cache, tmp_path):
    stop = tmp_path / "stop"
    env = {**os.environ, "PYTHONPATH": str(REPO), "VDC_COMPOSE_CACHE": str(private_cache)}
    clearer = subprocess.Popen([sys.executable, "-c", textwrap.dedent(CLEAR_LOOP), str(private_cache), str(stop)],
                               env=env, stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        user = step_in_subprocess(private_cache, USE_LOOP)
    finally:
        stop.touch()
        clears = int(clearer.communicate(timeout=60)[0])
    assert clearer.returncode == 0
    assert user.returncode == 0, user.stderr[-2000:]
    assert user.stdout.strip() == "ok" and clears > 10


def _fake_entry(cache, name, size, age_s):
    path = cache / "controllers" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"\0" * size)
    path.with_name(name + ".sha256").write_text(hashlib.sha256(path.read_bytes()).hexdigest())
    stamp = time.time() - age_s
    os.utime(path, (stamp, stamp))
    return path


def test_the_size_cap_evicts_the_least_recently_used(private_cache, monkeypatch):
    monkeypatch.setenv(build.CACHE_CAP_ENV, "0.25")  # 250 kB
    oldest = _fake_entry(private_cache, "a.so", 100_000, 300)
    middle = _fake_entry(private_cache, "b.so", 100_000, 200)
    newest = _fake_entry(private_cache, "c.so", 100_000, 100)
    assert build.evict() == [oldest]
    assert not oldest.exists() and not oldest.with_name("a.so.sha256").exists()
    assert middle.exists() and newest.exists()


def test_a_cache_hit_refreshes_the_entry_for_eviction(private_cache, monkeypatch):
    from vdc_compose import Controller

    Controller(FOLDER)
    entry = only_entry(private_cache)
    size = entry.stat().st_size
    os.utime(entry, (time.time() - 1000, time.time() - 1000))
    other = _fake_entry(private_cache, "other.so", size, 500)
    Controller(FOLDER)  # a hit: now the most recently used
    monkeypatch.setenv(build.CACHE_CAP_ENV, str(1.5 * size / 1e6))
    assert build.evict() == [other] and entry.exists()


def test_building_beyond_the_cap_evicts_older_entries(private_cache, monkeypatch):
    from vdc_compose import Controller

    Controller(FOLDER, real="double")
    first = only_entry(private_cache)
    monkeypatch.setenv(build.CACHE_CAP_ENV, str(first.stat().st_size * 1.5 / 1e6))
    Controller(FOLDER, real="float")
    assert not first.exists() and len(list(private_cache.rglob("*.so"))) == 1


def test_cache_location(monkeypatch, tmp_path):
    monkeypatch.delenv("VDC_COMPOSE_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert build.cache_dir() == tmp_path / "vdc-compose"
    monkeypatch.setenv("VDC_COMPOSE_CACHE", str(tmp_path / "mine"))
    assert build.cache_dir() == tmp_path / "mine"


@pytest.mark.parametrize("value", ["lots", "-1", "nan"])
def test_a_bad_cap_is_named(monkeypatch, value):
    monkeypatch.setenv(build.CACHE_CAP_ENV, value)
    with pytest.raises(build.CacheSettingError, match=build.CACHE_CAP_ENV):
        build.cache_cap_bytes()


def test_a_loaded_private_copy_is_replaced_never_rewritten_in_place(private_cache):
    from vdc_compose import Controller

    controller = Controller(FOLDER)
    path = controller.library_path
    inode = path.stat().st_ino
    build._private_copy(path.name, b"other bytes")  # e.g. the fallback after a rebuild
    assert path.stat().st_ino != inode
    assert controller.reset() == 0  # the mapped library is intact
    controller.step({n: 0.0 for n in controller.sensor_names}, {n: 0.0 for n in controller.reference_names})


def test_a_folder_rewritten_while_it_compiles_cannot_put_other_sources_under_its_key(private_cache, tmp_path,
                                                                                       monkeypatch):  # fmt: skip
    """Another process composing into the same folder between the hash and the compile (seen with
    the shared compose cache of simulate) must not store a library of the new sources under the
    old sources' key: the compiler reads the bytes that were hashed."""
    import ctypes

    folder = tmp_path / "folder"
    folder.mkdir()
    (folder / "which.h").write_text("int which(void);\n")
    (folder / "which.c").write_text('#include "which.h"\nint which(void) { return 1; }\n')
    original = build.cached_library

    def rewritten_meanwhile(kind, name, make):
        (folder / "which.c").write_text('#include "which.h"\nint which(void) { return 2; }\n')
        return original(kind, name, make)

    monkeypatch.setattr(build, "cached_library", rewritten_meanwhile)
    first = ctypes.CDLL(str(build.build_shared_library(folder, ["which.c"])))
    assert first.which() == 1
    monkeypatch.setattr(build, "cached_library", original)
    second = ctypes.CDLL(str(build.build_shared_library(folder, ["which.c"])))  # the new bytes, a new key
    assert second.which() == 2


def test_a_compile_error_names_the_users_folder(private_cache, tmp_path):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "bad.c").write_text("int f(void) { return }\n")
    with pytest.raises(build.CompileError) as error:
        build.build_shared_library(folder, ["bad.c"])
    assert str(folder / "bad.c") in str(error.value) and "vdc-compose-src-" not in str(error.value)


def test_two_versions_of_one_variant_never_share_a_compose_folder(private_cache, tmp_path, monkeypatch):
    """simulate composes into the build cache one folder per input hash: a second version of a
    variant of the same name (another checkout, an edit) leaves the first folder intact, and
    only the newest KEPT_VERSIONS stay."""
    from vdc_compose import pipeline

    text = (REPO / "variants" / "hsea_1dof.yaml").read_text()
    first_file, second_file = tmp_path / "a" / "hsea_1dof.yaml", tmp_path / "b" / "hsea_1dof.yaml"
    for path, body in ((first_file, text), (second_file, text.replace("description: 1-DOF", "description: 1 DOF"))):
        path.parent.mkdir()
        path.write_text(body)
    for name in ("modules",):  # the variant's module references resolve beside it
        for parent in (first_file.parent, second_file.parent):
            if (REPO / "variants" / name).exists():
                (parent / name).symlink_to(REPO / "variants" / name)
    first = pipeline.compose_cached(first_file)
    manifest = (first / "manifest.json").read_bytes()
    second = pipeline.compose_cached(second_file)
    assert first != second and first.parent == second.parent
    assert (first / "manifest.json").read_bytes() == manifest  # untouched by the second version
    assert pipeline.compose_cached(first_file) == first  # a cache hit, same folder
    monkeypatch.setattr(pipeline, "KEPT_VERSIONS", 1)
    os.utime(first, (1, 1))
    assert pipeline.compose_cached(second_file) == second and not first.exists()
