"""Output folders: written atomically and crash-safely, and never over files we did not write.

Every folder a command writes holds a marker, ``.vdc-compose-output.json``, naming the command
and the sha256 of every file it wrote (docs/files-and-cache.md). A folder is replaced only if
it is empty or a previous output of the same command; files in it that the marker does not
list are the user's and are carried over into the new folder, never deleted. The files are
written and fsynced in a hidden sibling folder, which is swapped in with one exchange rename
under a lock; a swap cut short by a crash is completed by the next write (``recover``).
"""

from __future__ import annotations

import errno
import glob
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path

from filelock import FileLock

from vdc_compose.codegen.exchange import exchange, fsync_path, write_durably

MARKER = ".vdc-compose-output.json"
LOCK_TIMEOUT_S = 600.0
# The file that identifies an output of each command written before markers existed
# (such a folder is adopted: the names the command writes are replaced, the rest kept).
LEGACY_SIGNATURE = {"compose": ("manifest.json", "input_hash"), "simulate": ("summary.json", "metrics"),
                    "golden": ("summary.json", "metrics")}  # fmt: skip
SHOWN_AS = {"golden": "simulate --update-golden"}  # marker command -> the command line that writes it


class OutputFolderError(ValueError):
    """The output folder holds files vdc-compose did not write (the user's): refused."""


class DiskWriteError(RuntimeError):
    """Writing an output failed for a reason of the machine (full disk, read-only, I/O)."""

    def __init__(self, path: Path, error: OSError):
        self.path, self.errno = Path(path), error.errno
        super().__init__(f"cannot write {path}: {error.strerror or error}")


def sha256(content: bytes) -> str:
    return hashlib.sha256(content).hexdigest()


def marker_bytes(command: str, files: dict[str, bytes]) -> bytes:
    """The marker of an output of ``command`` holding ``files`` (deterministic)."""
    table = {name: sha256(content) for name, content in sorted(files.items())}
    marker = {"written_by": "vdc-compose", "command": command, "files": table}
    return (json.dumps(marker, indent=2, sort_keys=True) + "\n").encode()


def read_marker(folder: Path) -> dict | None:
    """The folder's marker, or None if it has none (or an unreadable one)."""
    try:
        marker = json.loads((Path(folder) / MARKER).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(marker, dict) or not isinstance(marker.get("files"), dict):
        return None
    return marker


def verify(folder: Path, command: str | None = None) -> bool:
    """True if ``folder`` has a marker (of ``command``, if given) and every file it lists is
    present with its recorded sha256."""
    marker = read_marker(folder)
    if marker is None or (command is not None and marker.get("command") != command):
        return False
    for name, digest in marker["files"].items():
        try:
            if sha256((Path(folder) / name).read_bytes()) != digest:
                return False
        except OSError:
            return False
    return True


def _tree(folder: Path) -> list[str]:
    """Every file and symlink under ``folder``, as relative POSIX paths (symlinks not followed)."""
    found = []
    for root, dirs, names in os.walk(folder):
        base = Path(root)
        links = [d for d in dirs if (base / d).is_symlink()]
        for name in (*names, *links):
            found.append((base / name).relative_to(folder).as_posix())
        # empty folders are the user's too: keep them
        if not names and not dirs and base != Path(folder):
            found.append(base.relative_to(folder).as_posix() + "/")
    return sorted(found)


def _legacy_output(folder: Path, command: str) -> bool:
    signature, key = LEGACY_SIGNATURE.get(command, (None, None))
    if signature is None:
        return False
    try:
        return key in json.loads((folder / signature).read_text())
    except (OSError, ValueError, TypeError):
        return False


def _shown(command) -> str:
    return SHOWN_AS.get(command, str(command))


def user_files(target: Path, command: str, new_names: Iterable[str] | None = None) -> list[str]:
    """The files in ``target`` that the tool did not write (kept on replacing it); raises
    ``OutputFolderError`` if ``target`` is not empty and not a previous output of ``command``."""
    target = Path(target)
    if not target.exists() and not target.is_symlink():
        return []
    if not target.is_dir():
        raise OutputFolderError(f"{target} exists and is not a folder; remove it or choose another output path")
    present = _tree(target)
    if not present:
        return []
    marker = read_marker(target)
    if marker is not None and marker.get("command") == command:
        ours = set(marker["files"]) | {MARKER}
    elif marker is not None:
        raise OutputFolderError(
            f"{target} holds the output of `vdc-compose {_shown(marker.get('command'))}`, not of "
            f"`{_shown(command)}`; "
            "choose another output folder"
        )
    elif _legacy_output(target, command) and new_names is not None:
        ours = set(new_names)
    elif _legacy_output(target, command):
        return []
    else:
        shown = ", ".join(present[:5]) + (", ..." if len(present) > 5 else "")
        raise OutputFolderError(
            f"{target} is not empty ({shown}) and is not an output of `vdc-compose {_shown(command)}` "
            f"(no {MARKER}); vdc-compose never deletes files it did not write: choose a new or "
            "empty folder, or move these files away"
        )
    kept = [name for name in present if name not in ours]
    clashes = sorted(set(kept) & set(new_names or ()))
    if clashes:
        raise OutputFolderError(f"{target}: {', '.join(clashes)} would be overwritten but was not written "
                                "by vdc-compose; move it away or choose another output folder")  # fmt: skip
    return kept


def _siblings(target: Path, kind: str) -> list[Path]:
    return sorted(target.parent.glob(f".{glob.escape(target.name)}.{kind}-*"))


def recover(target: Path) -> Path | None:
    """Finish a swap cut short by a crash: if ``target`` is missing, restore the complete
    staged or old copy (new preferred, verified against its marker); remove the other orphans.
    Returns the folder restored, if any. Call with the folder's lock held."""
    target = Path(target)
    restored = None
    candidates = _siblings(target, "new") + _siblings(target, "old")
    if not target.exists():
        for candidate in candidates:
            if candidate.is_dir() and not candidate.is_symlink() and verify(candidate):
                os.rename(candidate, target)
                fsync_path(target.parent)
                restored = candidate
                break
    for orphan in candidates:
        if orphan != restored:
            _remove(orphan)
    return restored


def _remove(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


def recover_swap(target: Path) -> None:
    """``recover`` under the folder's lock (a no-op without orphans or a parent folder)."""
    target = Path(target)
    if target.parent.is_dir() and (_siblings(target, "new") or _siblings(target, "old")):
        with lock_for(target):
            recover(target)


def lock_for(target: Path) -> FileLock:
    """The lock that serialises writers of ``target`` (a hidden sibling file)."""
    return FileLock(str(Path(target).parent / f".{Path(target).name}.lock"), timeout=LOCK_TIMEOUT_S)


def _carry_over(source: Path, staging: Path, names: list[str]) -> None:
    for name in names:
        src, dst = source / name, staging / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        if name.endswith("/"):
            dst.mkdir(exist_ok=True)
        elif src.is_symlink():
            os.symlink(os.readlink(src), dst)
        elif src.is_dir():
            shutil.copytree(src, dst, symlinks=True)
        else:
            try:
                os.link(src, dst)  # the same inode: the user's file, not a copy of it
            except OSError:
                shutil.copy2(src, dst)


def _swap(staging: Path, target: Path) -> None:
    """Put ``staging`` at ``target``; afterwards ``staging`` holds the old folder, if any."""
    if not target.exists():
        os.rename(staging, target)
    elif not exchange(staging, target):
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
        old.rmdir()
        os.rename(target, old)
        try:
            os.rename(staging, target)
        except BaseException:
            os.rename(old, target)
            raise
        os.rename(old, staging)
    fsync_path(target.parent)


def _stage(staging: Path, files: dict[str, bytes], command: str, target: Path) -> None:
    """Write and fsync ``files`` into ``staging``; errors name the file's place in ``target``."""
    folders = {staging}
    for relative, content in sorted(files.items()):
        path = staging / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        folders.add(path.parent)
        try:
            write_durably(path, content)
        except OSError as exc:
            raise DiskWriteError(target / relative, exc) from None
    # the marker last: a folder with a valid marker is complete
    try:
        write_durably(staging / MARKER, marker_bytes(command, files))
        for folder in sorted(folders, reverse=True):
            fsync_path(folder)
    except OSError as exc:
        raise DiskWriteError(target / MARKER, exc) from None


def write_folder_atomically(target: Path, files: dict[str, bytes], command: str = "compose") -> None:
    """Replace ``target`` by a folder holding ``files`` (plus the marker of ``command``), all
    or nothing, keeping the user's files that were in it; see the module docstring."""
    target = Path(target)
    if target.is_symlink() and target.is_dir():
        target = target.resolve()  # write where the link points; the link stays
    if MARKER in files:
        raise ValueError(f"{MARKER} is written by the writer itself")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DiskWriteError(target.parent, exc) from None
    with lock_for(target):
        recover(target)
        kept = user_files(target, command, files)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.new-", dir=target.parent))
        try:
            _stage(staging, files, command, target)
            _carry_over(target, staging, kept)
            os.chmod(staging, 0o755)
            _swap(staging, target)
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO):
                raise DiskWriteError(Path(exc.filename or target), exc) from None
            raise
        finally:
            _remove(staging)


def write_file_atomically(path: Path, content: bytes) -> None:
    """Replace the single file ``path`` with ``content`` (temp file, fsync, rename)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise DiskWriteError(path, exc) from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(content)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        raise DiskWriteError(path, exc) from None
    finally:
        Path(tmp).unlink(missing_ok=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
