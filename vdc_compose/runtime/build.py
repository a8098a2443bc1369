"""Compile generated C into shared libraries, kept in an integrity-checked build cache.

Each cache entry is a ``.so`` with a ``.so.sha256`` beside it. An entry is used only after
its bytes match the hash; a missing, truncated or patched entry is rebuilt. Builds run in a
private temporary folder (a concurrent ``rm -rf`` of the cache cannot break them) and are
moved in atomically under a per-entry lock; the caller loads a private verified copy, so
clearing or evicting the cache while libraries are in use is harmless. Least recently used
entries are evicted above a size cap (docs/files-and-cache.md).
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

import platformdirs
from filelock import FileLock

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
CACHE_ENV = "VDC_COMPOSE_CACHE"
CACHE_CAP_ENV = "VDC_COMPOSE_CACHE_MAX_MB"
DEFAULT_CAP_MB = 1024.0
LIBRARY_FOLDERS = ("controllers", "plants")  # the cache folders the size cap applies to
LOCK_TIMEOUT_S = 600.0
INSTALL_ATTEMPTS = 5


class CompileError(RuntimeError):
    """The system C compiler is missing or rejected the generated sources."""


class CacheSettingError(ValueError):
    """An environment variable of the cache has a value that is not usable."""


def compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if not cc:
        raise CompileError("no C compiler found: install gcc or clang, or set CC")
    return cc


def cache_dir() -> Path:
    """The build cache: ``$VDC_COMPOSE_CACHE``, else the user cache folder of the platform."""
    root = os.environ.get(CACHE_ENV)
    if root:
        return Path(root)
    return Path(platformdirs.user_cache_dir("vdc-compose", appauthor=False))


def cache_cap_bytes() -> int:
    """The size cap of the cached libraries: ``$VDC_COMPOSE_CACHE_MAX_MB`` or 1024 MB."""
    raw = os.environ.get(CACHE_CAP_ENV, "").strip()
    if not raw:
        return int(DEFAULT_CAP_MB * 1e6)
    try:
        megabytes = float(raw)
    except ValueError:
        megabytes = -1.0
    if not megabytes >= 0:
        raise CacheSettingError(f"{CACHE_CAP_ENV}={raw!r}: expected a size in megabytes (a number >= 0)")
    return int(megabytes * 1e6)


def _sha256_of(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _hash_file(entry: Path) -> Path:
    return entry.with_name(entry.name + ".sha256")


# -- a private folder per process for the verified copies that are loaded -------------------
_PRIVATE: dict[int, Path] = {}


def _private_dir() -> Path:
    pid = os.getpid()
    if pid not in _PRIVATE:
        folder = Path(tempfile.mkdtemp(prefix="vdc-compose-libs-"))
        _PRIVATE[pid] = folder
        atexit.register(lambda: os.getpid() == pid and shutil.rmtree(folder, ignore_errors=True))
    return _PRIVATE[pid]


def _verified_copy(entry: Path) -> Path | None:
    """A private copy of ``entry`` if its bytes match its recorded hash, else None."""
    try:
        content = entry.read_bytes()
        recorded = _hash_file(entry).read_text().strip()
    except OSError:
        return None
    if hashlib.sha256(content).hexdigest() != recorded:
        return None
    return _private_copy(entry.name, content)


def _private_copy(name: str, content: bytes) -> Path:
    """``content`` as ``name`` in this process's private folder. Never rewritten in place: a
    library this process has loaded stays mapped, and changing its bytes would crash it."""
    private = _private_dir() / name
    if private.exists() and _sha256_of(private) == hashlib.sha256(content).hexdigest():
        return private
    tmp = private.with_name(f".{name}.tmp")
    tmp.write_bytes(content)
    os.replace(tmp, private)
    return private


def _install(built: Path, entry: Path) -> None:
    """Move ``built`` into the cache as ``entry``: its hash first, then the file (both atomic)."""
    digest = _sha256_of(built)
    for path, write in ((_hash_file(entry), lambda p: p.write_text(digest + "\n")),
                        (entry, lambda p: shutil.copyfile(built, p))):  # fmt: skip
        fd, tmp = tempfile.mkstemp(dir=entry.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        try:
            write(Path(tmp))
            os.replace(tmp, path)
        finally:
            Path(tmp).unlink(missing_ok=True)


def _build_privately(build: Callable[[Path], None], out: Path) -> Path:
    try:
        build(out)
    except FileNotFoundError as exc:  # not the cache's: the compiler or a source is missing
        raise CompileError(f"{exc.filename}: {exc.strerror}") from None
    return out


def cached_library(folder: str, name: str, build: Callable[[Path], None]) -> tuple[Path, bool]:
    """A verified private copy of the cache entry ``<cache>/<folder>/<name>`` to load, built by
    ``build(output_path)`` if it is missing or corrupt; and whether it was built now."""
    with tempfile.TemporaryDirectory(prefix="vdc-compose-build-") as scratch:
        built = None
        for _ in range(INSTALL_ATTEMPTS):  # a concurrent clear of the cache: try again
            entry = cache_dir() / folder / name
            try:
                entry.parent.mkdir(parents=True, exist_ok=True)
                with FileLock(str(entry) + ".lock", timeout=LOCK_TIMEOUT_S):
                    private = _verified_copy(entry)
                    if private is not None:
                        os.utime(entry)  # least recently used = oldest mtime
                        return private, built is not None
                    if built is None:
                        built = _build_privately(build, Path(scratch) / name)
                    _install(built, entry)
                    private = _verified_copy(entry)
                if private is not None:
                    evict(keep=entry)
                    return private, True
            except (FileNotFoundError, FileExistsError):  # a folder removed as we made it
                continue
        if built is None:
            raise CompileError(f"{cache_dir()}: the build cache cannot be written")
        # the cache keeps vanishing under us: load the private build itself
        return _private_copy(name, built.read_bytes()), True


def evict(keep: Path | None = None) -> list[Path]:
    """Remove the least recently used libraries until the cache is within its cap; returns them."""
    cap = cache_cap_bytes()
    entries = []
    for folder in LIBRARY_FOLDERS:
        for path in (cache_dir() / folder).glob("*.so"):
            try:
                info = path.stat()
            except OSError:
                continue
            entries.append((info.st_mtime, info.st_size, path))
    total = sum(size for _, size, _ in entries)
    removed = []
    for _, size, path in sorted(entries):
        if total <= cap:
            break
        if path == keep:
            continue
        for stale in (path, _hash_file(path)):
            stale.unlink(missing_ok=True)
        total -= size
        removed.append(path)
    return removed


def build_shared_library(
    folder: Path,
    sources: list[str],
    real: str = "double",
    extra_flags: tuple[str, ...] = (),
    extra_sources: tuple[Path, ...] = (),
) -> Path:
    """Compile ``sources`` of ``folder`` (cached by their hash) and return a .so to load.

    The files are read once: the key is the hash of those bytes and the compiler reads a
    private copy of the same bytes, so a folder rewritten meanwhile (another process composing
    into it) cannot put a library of other sources under this key.
    """
    if real not in ("double", "float"):
        raise ValueError("real must be 'double' or 'float'")
    cc = compiler()
    precision = ("-DVDC_FLOAT_MATH",) if real == "float" else ()
    flags = ("-O2", *STRICT_FLAGS, "-fPIC", "-shared", f"-DVDC_REAL={real}", *precision, *extra_flags)
    digest = hashlib.sha256()
    digest.update(cc.encode())
    digest.update(" ".join(flags).encode())
    headers = sorted(folder.glob("*.h"))
    snapshot: list[tuple[str, bytes]] = []  # (name in the snapshot, bytes), in hashing order
    for path in [*headers, *(folder / s for s in sources), *extra_sources]:
        data = path.read_bytes()
        digest.update(path.name.encode())
        digest.update(data)
        snapshot.append((path.name, data))
    key = digest.hexdigest()[:24]
    compiled = [*(Path(s).name for s in sources), *(p.name for p in extra_sources)]

    def build(out: Path) -> None:
        with tempfile.TemporaryDirectory(prefix="vdc-compose-src-") as private:
            # headers and sources of the folder keep their names, so #include "..." finds them;
            # extra sources are copied beside them (their own includes come from the folder too)
            for name, data in snapshot:
                (Path(private) / name).write_bytes(data)
            includes = [f"-I{d}" for d in dict.fromkeys([private, *(str(p.parent) for p in extra_sources)])]
            cmd = [cc, *flags, *includes, *[str(Path(private) / name) for name in compiled], "-o", str(out), "-lm"]
            result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            message = result.stderr.strip().replace(private, str(folder))  # name the user's folder
            raise CompileError(f"compiling {folder} failed:\n{message}")

    return cached_library("controllers", f"{folder.name}-{real}-{key}.so", build)[0]
