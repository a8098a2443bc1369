"""Stack usage of the generated C, as gcc reports it (``-fstack-usage``, ``-fcallgraph-info=su``).

The PLC sources are compiled like the generated Makefile compiles them (``MAKEFILE_CFLAGS``,
double precision, for the host target) in a temporary folder, one gcc per core. Each
function's frame comes from the ``.su`` files; the call edges from the ``.ci`` files of all
sources together give the call graph, so the worst case of an entry point is the largest
sum of frames along any call chain from it. Calls that leave the folder (libm) are listed,
not counted. Without gcc the report says so and holds no figures; compose still works.

Subsystems of one kind have the same source but for their file's name (``chain_24_link_07.c``
is ``chain_24_link_01.c`` with every ``chain_24_link_01`` spelled ``chain_24_link_07``, and so
is its header): gcc compiles such a copy to the same code under other names, so it is not
compiled again; its reports are the first one's with the name spelled back
(tests/test_stack_usage.py compiles both and compares). A chain of 24 links compiles 3 kernel
files instead of 51.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

# The Makefile's CFLAGS and its per-object flags in double precision (templates/Makefile.j2
# renders MAKEFILE_CFLAGS, so the two cannot drift apart).
MAKEFILE_CFLAGS = ("-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
OBJECT_FLAGS = ("-fPIC", "-DVDC_REAL=double")
MEASURE_FLAGS = ("-fstack-usage", "-fcallgraph-info=su")
CACHE_FORMAT = "2"

METHOD = (
    "gcc -fstack-usage and -fcallgraph-info=su on every source, compiled with the Makefile's flags "
    "in double precision for the compiler's target; a function's bytes are its own frame as gcc "
    "reports it (on x86-64 including the return address); the worst case of an entry point is the "
    "largest sum of frames along a call chain from it through the call graph of all sources; "
    "calls that leave the folder (the math library) are listed and not counted; a source that is another "
    "source but for its file's name (a subsystem of the same kind) has that source's figures under its own names"
)
NO_COMPILER = ("no gcc (10 or newer) was found when this folder was composed: stack figures omitted "
               "(install gcc and compose again)")  # fmt: skip
OLDEST_GCC = 10  # -fcallgraph-info appeared in gcc 10


class StackUsageError(RuntimeError):
    """gcc rejected a generated source, or its reports could not be read."""


@dataclass(frozen=True)
class Compiler:
    path: str
    version: str  # gcc -dumpfullversion
    target: str  # gcc -dumpmachine


@dataclass(frozen=True)
class FunctionStack:
    file: str
    function: str
    bytes: int
    qualifier: str  # static, dynamic or dynamic,bounded


@dataclass(frozen=True)
class EntryPoint:
    function: str
    frame_bytes: int
    worst_case_bytes: int
    deepest_chain: tuple[str, ...]
    external_calls: tuple[str, ...]  # reachable, outside the folder, not counted
    bounded: bool  # every frame on every chain is static or bounded


@dataclass(frozen=True)
class StackReport:
    compiler: Compiler | None
    functions: tuple[FunctionStack, ...] = ()
    calls: dict[str, tuple[str, ...]] = field(default_factory=dict)  # node -> callees
    nodes: dict[str, int] = field(default_factory=dict)  # node -> index into functions

    @property
    def flags(self) -> str:
        return " ".join((*MAKEFILE_CFLAGS, *OBJECT_FLAGS))

    def entry_point(self, function: str) -> EntryPoint:
        """Frame and worst case of a global function (``<prefix>_step``)."""
        if function not in self.nodes:
            raise KeyError(f"{function}: not among the measured functions")
        return _deepest(self, function)


def find_gcc() -> str | None:
    return shutil.which("gcc")


@lru_cache(maxsize=8)
def _describe(path: str) -> Compiler:
    def ask(option: str) -> str:
        return subprocess.run([path, option], capture_output=True, text=True, check=True).stdout.strip()

    return Compiler(path, ask("-dumpfullversion"), ask("-dumpmachine"))


def compiler() -> Compiler | None:
    """The gcc that measures stack usage, or None when there is none."""
    path = find_gcc()
    if path is None:
        return None
    try:
        found = _describe(path)
    except (OSError, subprocess.CalledProcessError):
        return None
    major = found.version.split(".")[0]
    return found if major.isdigit() and int(major) >= OLDEST_GCC else None


class PendingReport:
    """Stack measurement running in the background (gcc processes); ``result()`` waits."""

    def __init__(self, sources: dict[str, str], compiled: list[str]):
        self._report: StackReport | None = None
        self._pool: ThreadPoolExecutor | None = None
        self._jobs: list[tuple[str, Future]] = []
        self._tmp: tempfile.TemporaryDirectory | None = None
        self._compiler = compiler()
        if self._compiler is None:
            self._report = StackReport(None)
            return
        self._key = _cache_key(self._compiler, sources, compiled)
        cached = _load_cached(self._key)
        if cached is not None:
            self._report = cached
            return
        self._tmp = tempfile.TemporaryDirectory(prefix="vdc-stack-")
        folder = Path(self._tmp.name)
        for name, text in sources.items():
            if name.endswith((".c", ".h")) and "/" not in name:
                (folder / name).write_text(text)
        self._compiled = sorted(compiled)
        self._copies = renamed_copies(sources, compiled)  # copy -> the source gcc compiles for it
        self._pool = ThreadPoolExecutor(max_workers=os.cpu_count() or 1)
        # largest first: the step's glue file is the longest compile
        for name in sorted(set(compiled) - set(self._copies), key=lambda n: (-len(sources[n]), n)):
            self._jobs.append((name, self._pool.submit(_compile, self._compiler.path, folder, name)))

    def result(self) -> StackReport:
        if self._report is None:
            try:
                folder = Path(self._tmp.name)
                for _, job in self._jobs:
                    job.result()
                for copy, original in self._copies.items():
                    _rename_reports(folder, original, copy)
                self._report = _read_reports(self._compiler, folder, self._compiled)
                _store_cached(self._key, self._report)
            finally:
                self.close()
        return self._report

    def close(self) -> None:
        """Stop pending compiles (running ones finish) and remove the temporary folder."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


def start(sources: dict[str, str], compiled: list[str]) -> PendingReport:
    """Start measuring; ``sources`` are the folder's files by name, ``compiled`` the .c files."""
    return PendingReport(sources, compiled)


def measure(sources: dict[str, str], compiled: list[str]) -> StackReport:
    return start(sources, compiled).result()


def renamed_copies(sources: dict[str, str], compiled: list[str]) -> dict[str, str]:
    """Compiled source -> an earlier one it equals with its stem spelled as that one's, in the
    .c and in its own .h (the other files it includes are shared). Only when neither stem
    appears in the other's text, so that spelling the names back is exact."""
    first: dict[tuple[str, str], str] = {}
    copies = {}
    for name in sorted(compiled):
        stem = name[: -len(".c")]
        header = sources.get(f"{stem}.h", "")
        key = (sources[name].replace(stem, "\0"), header.replace(stem, "\0"))
        original = first.setdefault(key, name)
        if original == name:
            continue
        other = original[: -len(".c")]
        texts = (sources[name], header, sources[original], sources.get(f"{other}.h", ""))
        if other in texts[0] or other in texts[1] or stem in texts[2] or stem in texts[3]:
            continue
        included = set(_INCLUDE.findall(texts[0] + texts[1])) - {f"{stem}.h"}
        if any(stem in file for file in included):
            continue  # a file of its own besides its header: not the same translation unit
        copies[name] = original
    return copies


def _rename_reports(folder: Path, original: str, copy: str) -> None:
    """Write the copy's .su and .ci: the original's, with the original's stem spelled as the copy's."""
    old, new = original[: -len(".c")], copy[: -len(".c")]
    for suffix in (".su", ".ci"):
        report = folder / f"{old}{suffix}"
        if not report.is_file():
            raise StackUsageError(f"gcc wrote no stack-usage report for {original}")
        text = report.read_text().replace(f"{folder}/", "\0")  # the folder's name is not renamed
        (folder / f"{new}{suffix}").write_text(text.replace(old, new).replace("\0", f"{folder}/"))


_INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)


def _compile(gcc: str, folder: Path, name: str) -> None:
    stem = name[: -len(".c")]
    cmd = [gcc, *MAKEFILE_CFLAGS, *OBJECT_FLAGS, *MEASURE_FLAGS, "-c", name, "-o", f"{stem}.o"]
    result = subprocess.run(cmd, cwd=folder, capture_output=True, text=True)
    if result.returncode != 0:
        raise StackUsageError(f"gcc rejected {name} ({' '.join(cmd[1:])}):\n{result.stderr.strip()}")


# gcc 12: "file.c:LINE:COL:name<TAB>bytes<TAB>qualifier"
_SU_LINE = re.compile(r"^(?P<file>[^:]+):\d+:\d+:(?P<name>[^\t]+)\t(?P<bytes>\d+)\t(?P<qual>[a-z,]+)$")
_CI_NODE = re.compile(r'^node: \{ title: "(?P<title>[^"]+)" label: "(?P<label>[^"]*)"')
_CI_EDGE = re.compile(r'^edge: \{ sourcename: "(?P<src>[^"]+)" targetname: "(?P<dst>[^"]+)"')


def _node(title: str, folder: Path) -> str:
    """Call-graph node name: ``name`` for globals, ``file.c:name`` for static functions."""
    prefix = f"{folder}/"
    return title[len(prefix) :] if title.startswith(prefix) else title


def _read_reports(gcc: Compiler, folder: Path, compiled: list[str]) -> StackReport:
    functions: list[FunctionStack] = []
    nodes: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    for name in compiled:
        stem = name[: -len(".c")]
        su, ci = folder / f"{stem}.su", folder / f"{stem}.ci"
        if not su.is_file() or not ci.is_file():
            raise StackUsageError(f"gcc wrote no stack-usage report for {name}")
        by_name: dict[str, int] = {}
        for line in su.read_text().splitlines():
            match = _SU_LINE.match(line)
            if not match:
                raise StackUsageError(f"{su.name}: unexpected line {line!r}")
            by_name[match["name"]] = len(functions)
            functions.append(FunctionStack(Path(match["file"]).name, match["name"], int(match["bytes"]),
                                           match["qual"]))  # fmt: skip
        for line in ci.read_text().splitlines():
            node = _CI_NODE.match(line)
            if node and " bytes (" in node["label"]:  # defined here (declarations have no size)
                title = _node(node["title"], folder)
                function = node["label"].split("\\n", 1)[0]
                if function not in by_name:
                    raise StackUsageError(f"{ci.name}: {function} has a size but no .su line")
                nodes[title] = by_name[function]
                continue
            edge = _CI_EDGE.match(line)
            if edge:
                calls.setdefault(_node(edge["src"], folder), set()).add(_node(edge["dst"], folder))
    return StackReport(gcc, tuple(functions), {k: tuple(sorted(v)) for k, v in sorted(calls.items())}, nodes)


def _deepest(report: StackReport, root: str) -> EntryPoint:
    memo: dict[str, tuple[int, tuple[str, ...]]] = {}
    externals: set[str] = set()
    bounded = [True]
    on_path: set[str] = set()

    def visit(node: str) -> tuple[int, tuple[str, ...]]:
        if node in memo:
            return memo[node]
        if node in on_path:
            raise StackUsageError(f"recursion through {node}: the stack is not bounded")
        function = report.functions[report.nodes[node]]
        bounded[0] &= function.qualifier in ("static", "dynamic,bounded")
        on_path.add(node)
        best: tuple[int, tuple[str, ...]] = (0, ())
        for callee in report.calls.get(node, ()):
            if callee not in report.nodes:
                externals.add(callee.split(":")[-1])
                continue
            below = visit(callee)
            if below[0] > best[0]:
                best = below
        on_path.discard(node)
        memo[node] = (function.bytes + best[0], (function.function, *best[1]))
        return memo[node]

    total, chain = visit(root)
    frame = report.functions[report.nodes[root]].bytes
    return EntryPoint(root, frame, total, chain, tuple(sorted(externals)), bounded[0])


# -- cache: the same sources with the same gcc give the same report -----------------------
def _cache_key(gcc: Compiler, sources: dict[str, str], compiled: list[str]) -> str:
    digest = hashlib.sha256()
    for part in (CACHE_FORMAT, gcc.version, gcc.target, " ".join((*MAKEFILE_CFLAGS, *OBJECT_FLAGS, *MEASURE_FLAGS))):
        digest.update(part.encode() + b"\0")
    for name in sorted(n for n in sources if n.endswith((".c", ".h")) and "/" not in n):
        digest.update(name.encode() + b"\0" + sources[name].encode() + b"\0")
    digest.update(" ".join(sorted(compiled)).encode())
    return digest.hexdigest()[:32]


def _cache_file(key: str) -> Path:
    from vdc_compose.runtime.build import cache_dir

    return cache_dir() / "stack-usage" / f"{key}.json"


def _load_cached(key: str) -> StackReport | None:
    try:
        data = json.loads(_cache_file(key).read_text())
        return StackReport(
            Compiler(**data["compiler"]),
            tuple(FunctionStack(**f) for f in data["functions"]),
            {k: tuple(v) for k, v in data["calls"].items()},
            dict(data["nodes"]),
        )
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _store_cached(key: str, report: StackReport) -> None:
    data = {
        "compiler": report.compiler.__dict__,
        "functions": [f.__dict__ for f in report.functions],
        "calls": {k: list(v) for k, v in report.calls.items()},
        "nodes": report.nodes,
    }
    target = _cache_file(key)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, suffix=".tmp")
        with os.fdopen(fd, "w") as handle:
            json.dump(data, handle)
        os.replace(tmp, target)
    except OSError:
        pass  # a cache that cannot be written only costs time
