"""Load a variant YAML file: includes with overrides, line tracking, located errors.

Any mapping may hold ``include: relative/path.yaml`` (or ``include: vdc:modules/...``, a part
of the module library shipped with the package); the included mapping is loaded and
the other keys of the including mapping are merged over it (mappings merge key by key,
everything else replaces). Every value remembers the file and line it came from, so an
error names ``file:line``, the field path and what was expected.

Hostile input is bounded (docs/input-files.md): file size, nesting depth, alias uses, the
number of values after alias and include expansion, and the number of errors reported.
"""

from __future__ import annotations

import difflib
import functools
import logging
import re
import typing
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydantic import BaseModel, ValidationError

from vdc_compose.kinds.protocol import EntryError
from vdc_compose.package_data import PACKAGE_PREFIX, modules_dir
from vdc_compose.variant.format import Variant
from vdc_compose.variant.names import check_names
from vdc_compose.variant.plausible import plausibility_warnings

log = logging.getLogger("vdc_compose.input")

INCLUDE_KEY = "include"

MAX_FILE_BYTES = 256_000  # per file; the shipped variants and modules are below 6 kB
MAX_TOTAL_BYTES = 1_000_000  # all distinct files of one variant (each is read and parsed once)
MAX_DEPTH = 32  # nesting of mappings and sequences (the schema needs 7)
MAX_ALIASES = 1_000  # alias uses (*name) per file
MAX_VALUES = 100_000  # values after alias and include expansion, whole variant
MAX_INCLUDES = 1_000  # include loads, whole variant
MAX_REPORTED_ERRORS = 3  # further problems listed after the first one


class _LimitExceeded(yaml.YAMLError):
    """A bound on the input was hit while composing: refused before anything is expanded."""

    def __init__(self, mark: yaml.Mark | None, message: str):
        self.mark = mark
        self.message = message
        super().__init__(message)


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats: ``20.0e6`` and ``1e-16`` are numbers
    (YAML 1.1 reads them as strings because the exponent has no sign), and bounded
    composition: nesting depth, alias uses, no alias to a node that contains it, and the
    size of every node after alias expansion (computed once per node, so a bomb is
    refused in time linear in the file)."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0
        self._open_anchors: set[str] = set()
        self._expanded: dict[int, tuple[int, int]] = {}  # id(node) -> (values, depth) expanded

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            self._aliases += 1
            if event.anchor in self._open_anchors:
                raise _LimitExceeded(event.start_mark, f"alias '*{event.anchor}' refers to a node that "
                                     "contains it (a recursive structure); expected a tree of values")  # fmt: skip
            if self._aliases > MAX_ALIASES:
                raise _LimitExceeded(event.start_mark, f"more than {MAX_ALIASES} alias uses (*name) in one file")
            return super().compose_node(parent, index)
        event = self.peek_event()
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _LimitExceeded(event.start_mark, f"values nested deeper than {MAX_DEPTH} levels")
        if event.anchor is not None:
            self._open_anchors.add(event.anchor)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open_anchors.discard(event.anchor)
        self._check_expansion(node)
        return node

    def _check_expansion(self, node: yaml.Node) -> None:
        """Values and depth of ``node`` once aliases are expanded, from its children's."""
        if isinstance(node, yaml.ScalarNode):
            values, depth = 1, 1
        else:
            children = node.value if isinstance(node, yaml.SequenceNode) else [v for kv in node.value for v in kv]
            sizes = [self._expanded.get(id(child), (1, 1)) for child in children]
            values = 1 + sum(v for v, _ in sizes)
            depth = 1 + max((d for _, d in sizes), default=0)
        self._expanded[id(node)] = (values, depth)
        if values > MAX_VALUES:
            raise _LimitExceeded(node.start_mark, f"this value expands to more than {MAX_VALUES} values "
                                 "(aliases repeated inside aliases?)")  # fmt: skip
        if depth > MAX_DEPTH:
            raise _LimitExceeded(node.start_mark, f"this value expands to a nesting deeper than {MAX_DEPTH} "
                                 "levels (aliases inside aliases?)")  # fmt: skip


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)
_SCALARS = _Loader("")  # constructs scalar values from composed nodes
# Scalars may carry only the tags the resolver gives plain values (no !!binary, !!python/...,
# !custom); an explicit standard tag such as !!str is accepted.
_PLAIN_TAGS = frozenset(f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null", "timestamp"))
FieldPath = tuple[str | int, ...]


@dataclass(frozen=True)
class Location:
    file: Path
    line: int  # 1-based

    def __str__(self) -> str:
        return f"{_display(self.file)}:{self.line}"


def _display(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


@dataclass
class SourceMap:
    """Field path -> location of the YAML node that set it."""

    root_file: Path
    locations: dict[FieldPath, Location] = field(default_factory=dict)

    def locate(self, path: Iterable[str | int]) -> Location:
        """The location of ``path``, or of its nearest ancestor that has one."""
        path = tuple(path)
        while path:
            if path in self.locations:
                return self.locations[path]
            path = path[:-1]
        return self.locations.get((), Location(self.root_file, 1))


class VariantError(Exception):
    """A user mistake in a variant: carries the location, the field path and the reason."""

    def __init__(self, location: Location, field_path: str, message: str):
        self.location = location
        self.field_path = field_path
        self.message = message
        where = f"{location}: {field_path}: " if field_path else f"{location}: "
        super().__init__(where + message)


def format_path(path: Iterable[str | int]) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _include_target(file: Path, name: str, origin: Location, field_path: str) -> Path:
    """The file an ``include:`` names: relative to the including file, or in the library."""
    if not name.startswith(PACKAGE_PREFIX):
        return file.parent / name
    library_path = name[len(PACKAGE_PREFIX) :]
    parts = Path(library_path).parts
    if len(parts) < 2 or parts[0] != "modules" or ".." in parts:
        raise VariantError(
            origin, field_path, f"unknown library path '{name}': expected '{PACKAGE_PREFIX}modules/<group>/<part>.yaml'"
        )
    target = modules_dir().joinpath(*parts[1:])
    if not target.is_file():
        group = modules_dir() / parts[1]
        shipped = sorted(p.name for p in group.glob("*.yaml")) if len(parts) > 2 else []
        groups = sorted(p.name for p in modules_dir().iterdir() if p.is_dir())
        hint = f"its {parts[1]} are {', '.join(shipped)}" if shipped else f"its groups are {', '.join(groups)}"
        raise VariantError(origin, field_path, f"'{name}' is not in the shipped module library; {hint}")
    return target


class _Builder:
    """Turns YAML nodes into plain Python values while recording locations."""

    def __init__(self, source: SourceMap):
        self.source = source
        self.values = 0  # expanded values so far, over all files (MAX_VALUES)
        self.includes = 0
        self.bytes_read = 0
        self.composed: dict[Path, yaml.Node | None] = {}  # a file included twice is parsed once

    def load_file(self, file: Path, at: FieldPath, stack: tuple[Path, ...], origin: Location):
        file = file.resolve()
        if file in stack:
            chain = " -> ".join(_display(f) for f in (*stack, file))
            raise VariantError(origin, format_path(at), f"include cycle: {chain}")
        if not file.is_file():
            raise VariantError(origin, format_path(at), f"referenced file '{_display(file)}' does not exist")
        if stack:
            self.includes += 1
            if self.includes > MAX_INCLUDES:
                raise VariantError(origin, format_path(at), f"more than {MAX_INCLUDES} includes in one variant")
        if file not in self.composed:
            self.composed[file] = self._compose(file, origin, at)
        node = self.composed[file]
        if node is None:
            raise VariantError(Location(file, 1), format_path(at), "file is empty; expected a mapping")
        return self.value(node, file, at, (*stack, file))

    def _compose(self, file: Path, origin: Location, at: FieldPath) -> yaml.Node | None:
        text = _read_text(file, origin, at)
        self.bytes_read += len(text)
        if self.bytes_read > MAX_TOTAL_BYTES:
            raise VariantError(origin, format_path(at), f"the variant's files hold more than "
                               f"{MAX_TOTAL_BYTES // 1000} kB together")  # fmt: skip
        try:
            return yaml.compose(text, Loader=_Loader)
        except _LimitExceeded as exc:
            line = exc.mark.line + 1 if exc.mark is not None else 1
            raise VariantError(Location(file, line), "", exc.message) from None
        except yaml.YAMLError as exc:
            raise VariantError(*_syntax_error(file, exc)) from None

    def value(self, node: yaml.Node, file: Path, at: FieldPath, stack: tuple[Path, ...]):
        loc = Location(file, node.start_mark.line + 1)
        self.values += 1
        if self.values > MAX_VALUES:
            raise VariantError(loc, format_path(at), f"the variant expands to more than {MAX_VALUES} values "
                               "(includes or aliases repeated inside each other?)")  # fmt: skip
        if len(at) > MAX_DEPTH:
            raise VariantError(loc, format_path(at[:MAX_DEPTH]) + "...",
                               f"values nested deeper than {MAX_DEPTH} levels (through includes)")  # fmt: skip
        self.source.locations[at] = loc
        if isinstance(node, yaml.MappingNode):
            return self.mapping(node, file, at, stack, loc)
        if isinstance(node, yaml.SequenceNode):
            return [self.value(item, file, (*at, i), stack) for i, item in enumerate(node.value)]
        if node.tag not in _PLAIN_TAGS:
            raise VariantError(loc, format_path(at), f"unsupported YAML tag '{node.tag}'; expected a plain "
                               "number, string, true/false or null")  # fmt: skip
        try:
            return _SCALARS.construct_object(node, deep=True)
        except (yaml.YAMLError, ValueError, TypeError, OverflowError) as exc:
            problem = getattr(exc, "problem", None) or exc
            raise VariantError(loc, format_path(at), f"cannot read this value ({problem})") from None

    def mapping(self, node, file, at, stack, loc):
        own: dict = {}
        include_node = None
        for key_node, value_node in node.value:
            key = key_node.value
            if not isinstance(key_node, yaml.ScalarNode) or not isinstance(key, str):
                raise VariantError(loc, format_path(at), "mapping keys must be plain names")
            if key in own or (key == INCLUDE_KEY and include_node is not None):
                raise VariantError(
                    Location(file, key_node.start_mark.line + 1),
                    format_path((*at, key)),
                    "duplicate key",
                )
            if key == INCLUDE_KEY:
                include_node = value_node
                continue
            own[key] = value_node
        base: dict = {}
        if include_node is not None:
            inc_loc = Location(file, include_node.start_mark.line + 1)
            if not isinstance(include_node, yaml.ScalarNode) or not include_node.value:
                raise VariantError(inc_loc, format_path((*at, INCLUDE_KEY)), "expected a file path")
            target = _include_target(file, include_node.value, inc_loc, format_path((*at, INCLUDE_KEY)))
            included = self.load_file(target, at, stack, inc_loc)
            if not isinstance(included, dict):
                raise VariantError(
                    inc_loc, format_path(at), f"included file '{include_node.value}' must hold a mapping"
                )
            base = included
            self.source.locations[at] = loc
        for key, value_node in own.items():
            value = self.value(value_node, file, (*at, key), stack)
            base[key] = _merge(base.get(key), value)
        return base


def _read_text(file: Path, origin: Location, at: FieldPath) -> str:
    """The file's text, refused when larger than MAX_FILE_BYTES (read no further than that)."""
    try:
        with file.open("rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise VariantError(origin, format_path(at), f"cannot read '{_display(file)}': {exc.strerror}") from None
    if len(data) > MAX_FILE_BYTES:
        raise VariantError(Location(file, 1), "", f"file is larger than {MAX_FILE_BYTES // 1000} kB; "
                           "a variant or module file is a few kB (is this the right file?)")  # fmt: skip
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise VariantError(Location(file, line), "", f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                           f"{exc.start}); save the file as UTF-8") from None  # fmt: skip


def _syntax_error(file: Path, exc: yaml.YAMLError) -> tuple[Location, str, str]:
    """Locate a YAML syntax error where the broken construct opens, if the parser says."""
    problem_mark = getattr(exc, "problem_mark", None)
    context_mark = getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    mark = context_mark or problem_mark
    line = mark.line + 1 if mark is not None else 1
    text = f"YAML syntax error: {problem}"
    if context and context_mark is not None and problem_mark is not None:
        text = (f"YAML syntax error {context} opened on line {context_mark.line + 1}: {problem} "
                f"(noticed on line {problem_mark.line + 1})")  # fmt: skip
    return Location(file, line), "", text + "; expected valid YAML"


def _merge(base, override):
    if isinstance(base, dict) and isinstance(override, dict):
        merged = dict(base)
        for key, value in override.items():
            merged[key] = _merge(merged.get(key), value)
        return merged
    return override


def close_keys(schema: dict, loc: tuple) -> list[str]:
    """The allowed keys at ``loc[:-1]`` of a JSON Schema that read most like ``loc[-1]``."""
    defs = schema.get("$defs", {})

    def resolve(node: dict) -> list[dict]:
        if "$ref" in node:
            return resolve(defs.get(node["$ref"].rsplit("/", 1)[-1], {}))
        branches = node.get("anyOf", []) + node.get("oneOf", [])
        return [leaf for b in branches for leaf in resolve(b)] if branches else [node]

    nodes = [schema]
    for part in loc[:-1]:
        nodes = [leaf for node in nodes for leaf in resolve(node)]
        if isinstance(part, int):
            nodes = [n["items"] for n in nodes if isinstance(n.get("items"), dict)]
        else:
            nodes = [n["properties"][part] for n in nodes if part in n.get("properties", {})]
    allowed = {key for node in nodes for leaf in resolve(node) for key in leaf.get("properties", {})}
    return difflib.get_close_matches(str(loc[-1]), sorted(allowed), n=3, cutoff=0.6)


def _describe_pydantic_error(err: dict, schema: dict | None = None, loc: tuple = ()) -> str:
    kind = err["type"]
    msg = err["msg"]
    if kind == "extra_forbidden":
        close = close_keys(schema, loc) if schema and loc else []
        hint = f"did you mean {' or '.join(repr(k) for k in close)}? " if close else ""
        return f"unknown key; {hint}check the spelling against `vdc-compose schema`"
    if kind == "missing":
        return "required field is missing"
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    given = err.get("input")
    if kind not in ("missing",) and not isinstance(given, dict | list) and given is not None:
        msg += f" (got {given!r})"
    return msg


def _independent_errors(errors: list[dict]) -> list[dict]:
    """Drop follow-on errors: a list reported too short because one of its items failed.
    Linear in the total length of the error locations (one set of proper prefixes)."""
    failed = [_clean_loc(e["loc"]) for e in errors]
    has_inner = {loc[:n] for loc in failed for n in range(len(loc))}
    kept = [err for err, loc in zip(errors, failed) if not (err["type"] == "too_short" and loc in has_inner)]
    return kept or errors


def _union_tags(model: type[BaseModel], seen: set | None = None) -> set[str]:
    """Every ``kind:`` tag of the discriminated unions reachable from ``model`` (the schema builds
    its unions from the kind registry; the loader reads them back from the schema)."""
    seen = set() if seen is None else seen
    if model in seen:
        return set()
    seen.add(model)
    kind = model.model_fields.get("kind")
    tags: set[str] = set(typing.get_args(kind.annotation)) if kind is not None else set()
    for info in model.model_fields.values():
        for member in _model_types(info.annotation):
            tags |= _union_tags(member, seen)
    return tags


def _model_types(annotation) -> list[type[BaseModel]]:
    """The pydantic models inside a field's annotation (through unions, tuples, Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _model_types(arg)]


def _clean_loc(loc: tuple) -> tuple:
    """Drop pydantic's union-tag entries (a member's ``kind:`` value) from a location."""
    tags = _tags()
    return tuple(part for part in loc if not (isinstance(part, str) and part in tags))


@functools.cache
def _tags() -> frozenset[str]:
    return frozenset(_union_tags(Variant))


def read_located(path: str | Path, what: str, error: type[VariantError] = VariantError) -> tuple[dict, SourceMap]:
    """A YAML file (variant, scenario, sweep) as the variant loader reads it: includes followed,
    every value located; its top-level mapping and source map. A mistake raises ``error``
    naming file, line and field (``what`` names the file in the message)."""
    file = Path(path)
    source = SourceMap(root_file=file)
    try:
        data = _Builder(source).load_file(file, (), (), Location(file, 1))
    except VariantError as exc:
        if type(exc) is error:
            raise
        raise error(exc.location, exc.field_path, exc.message) from None
    if not isinstance(data, dict):
        raise error(source.locate(()), "", f"a {what} file must hold a mapping at top level")
    return data, source


def first_problem(exc: ValidationError) -> tuple[dict, list[dict]]:
    """The first of pydantic's independent errors, and the others (for "N more problem(s)")."""
    errors = _independent_errors(exc.errors())
    return errors[0], errors[1:]


def load_variant(path: str | Path, strict: bool = False) -> Variant:
    """Load, merge and validate a variant; raise VariantError naming file, line and field.
    Values outside their plausible range are logged as warnings (errors when ``strict``)."""
    data, source = read_located(path, "variant")
    try:
        variant = Variant.model_validate(data)
    except ValidationError as exc:
        first, others = first_problem(exc)
        loc = _clean_loc(first["loc"])
        if first["type"] in ("union_tag_invalid", "union_tag_not_found"):
            loc = (*loc, "kind")  # the discriminator field itself is what is wrong
        text = _describe_pydantic_error(first, Variant.model_json_schema(), loc)
        raise VariantError(source.locate(loc), format_path(loc), text + _more(others, source)) from None
    variant._source = source
    try:
        check_names(variant)
    except EntryError as exc:
        raise variant_error(variant, exc.path, exc.message) from None
    _report_implausible(variant, source, strict)
    return variant


def _report_implausible(variant: Variant, source: SourceMap, strict: bool) -> None:
    """Log each implausible value as ``file:line: field: reason``; with ``strict``, raise."""
    warnings = [VariantError(source.locate(w.path), format_path(w.path), w.reason)
                for w in plausibility_warnings(variant)]  # fmt: skip
    if strict and warnings:
        first = warnings[0]
        more = f" ({len(warnings) - 1} more implausible value(s))" if len(warnings) > 1 else ""
        raise VariantError(first.location, first.field_path, f"{first.message} (--strict){more}")
    for warning in warnings:
        log.warning("%s", warning)


def _more(errors: list[dict], source: SourceMap) -> str:
    """`` (N more problem(s) after this one: line L: path, ...; and M more)``, bounded."""
    if not errors:
        return ""
    listed = []
    for err in errors[:MAX_REPORTED_ERRORS]:
        loc = _clean_loc(err["loc"])
        listed.append(f"{source.locate(loc)}: {format_path(loc)}")
    rest = len(errors) - len(listed)
    tail = f"; and {rest} more" if rest else ""
    return f" ({len(errors)} more problem(s) after this one: {', '.join(listed)}{tail})"


def variant_error(variant: Variant, path: FieldPath, message: str) -> VariantError:
    """A VariantError located at ``path`` of a loaded variant (used by later stages)."""
    source: SourceMap | None = variant.source
    if source is None:
        return VariantError(Location(Path("<memory>"), 1), format_path(path), message)
    return VariantError(source.locate(path), format_path(path), message)
