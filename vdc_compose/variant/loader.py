"""Load a variant YAML file: includes with overrides, line tracking, located errors.

Any mapping may hold ``include: relative/path.yaml``; the included mapping is loaded and
the other keys of the including mapping are merged over it (mappings merge key by key,
everything else replaces). Every value remembers the file and line it came from, so an
error names ``file:line``, the field path and what was expected.
"""

from __future__ import annotations

import functools
import re
import typing
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydantic import BaseModel, ValidationError

from vdc_compose.variant.format import Variant

INCLUDE_KEY = "include"


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats: ``20.0e6`` and ``1e-16`` are numbers
    (YAML 1.1 reads them as strings because the exponent has no sign)."""


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)
_SCALARS = _Loader("")  # constructs scalar values from composed nodes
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


class _Builder:
    """Turns YAML nodes into plain Python values while recording locations."""

    def __init__(self, source: SourceMap):
        self.source = source

    def load_file(self, file: Path, at: FieldPath, stack: tuple[Path, ...], origin: Location):
        file = file.resolve()
        if file in stack:
            chain = " -> ".join(_display(f) for f in (*stack, file))
            raise VariantError(origin, format_path(at), f"include cycle: {chain}")
        if not file.is_file():
            raise VariantError(
                origin, format_path(at), f"referenced file '{_display(file)}' does not exist"
            )
        try:
            text = file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise VariantError(origin, format_path(at), f"cannot read '{file}': {exc}") from None
        try:
            node = yaml.compose(text, Loader=_Loader)
        except yaml.YAMLError as exc:
            raise VariantError(*_syntax_error(file, exc)) from None
        if node is None:
            raise VariantError(Location(file, 1), format_path(at), "file is empty; expected a mapping")
        return self.value(node, file, at, (*stack, file))

    def value(self, node: yaml.Node, file: Path, at: FieldPath, stack: tuple[Path, ...]):
        loc = Location(file, node.start_mark.line + 1)
        self.source.locations[at] = loc
        if isinstance(node, yaml.MappingNode):
            return self.mapping(node, file, at, stack, loc)
        if isinstance(node, yaml.SequenceNode):
            return [self.value(item, file, (*at, i), stack) for i, item in enumerate(node.value)]
        return _SCALARS.construct_object(node, deep=True)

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
            included = self.load_file(file.parent / include_node.value, at, stack, inc_loc)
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


def _describe_pydantic_error(err: dict) -> str:
    kind = err["type"]
    msg = err["msg"]
    if kind == "extra_forbidden":
        return "unknown key; check the spelling against `vdc-compose schema`"
    if kind == "missing":
        return "required field is missing"
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    given = err.get("input")
    if kind not in ("missing",) and not isinstance(given, dict | list) and given is not None:
        msg += f" (got {given!r})"
    return msg


def _independent_errors(errors: list[dict]) -> list[dict]:
    """Drop follow-on errors: a list reported too short because one of its items failed."""
    failed = [_clean_loc(e["loc"]) for e in errors]
    kept = []
    for err, loc in zip(errors, failed):
        inner = any(other[: len(loc)] == loc and len(other) > len(loc) for other in failed)
        if err["type"] == "too_short" and inner:
            continue
        kept.append(err)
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


def load_variant(path: str | Path) -> Variant:
    """Load, merge and validate a variant; raise VariantError naming file, line and field."""
    file = Path(path)
    source = SourceMap(root_file=file)
    builder = _Builder(source)
    data = builder.load_file(file, (), (), Location(file, 1))
    if not isinstance(data, dict):
        raise VariantError(source.locate(()), "", "a variant file must hold a mapping at top level")
    try:
        variant = Variant.model_validate(data)
    except ValidationError as exc:
        errors = _independent_errors(exc.errors())
        first = errors[0]
        loc = _clean_loc(first["loc"])
        if first["type"] in ("union_tag_invalid", "union_tag_not_found"):
            loc = (*loc, "kind")  # the discriminator field itself is what is wrong
        text = _describe_pydantic_error(first)
        more = f" ({len(errors) - 1} more problem(s) after this one)" if len(errors) > 1 else ""
        raise VariantError(source.locate(loc), format_path(loc), text + more) from None
    variant._source = source
    return variant


def variant_error(variant: Variant, path: FieldPath, message: str) -> VariantError:
    """A VariantError located at ``path`` of a loaded variant (used by later stages)."""
    source: SourceMap | None = variant.source
    if source is None:
        return VariantError(Location(Path("<memory>"), 1), format_path(path), message)
    return VariantError(source.locate(path), format_path(path), message)
