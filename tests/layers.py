"""The package's import graph from its source (AST, nothing imported): circles and upward arrows.

Used by tests/test_layers.py; a module's layer is the entry of ``LAYERS`` that names the longest
prefix of its dotted path below the package (``variant.parts`` before ``variant``).
"""

from __future__ import annotations

import ast
from pathlib import Path

# Lowest first: a module may import its own layer and the layers below it (DESIGN.md, Layout).
# The kinds sit on the variant format's parts (schema.py) and below the format itself (its
# unions), the loader and the SOG, which build their unions, nodes and checks from the registry.
# runtime sits below codegen because codegen's stack measurement shares the build cache folder.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("symbolic", "proof_terms"),
    ("variant.schema", "variant.plausible", "escaping", "exact", "package_data"),
    ("kinds",),
    ("variant", "urdf", "urdf_import", "scenario"),
    ("sog",),
    ("derive",),
    ("prove",),
    ("runtime",),
    ("codegen",),
    ("sim",),
    ("pipeline",),
    ("sweep",),  # many variants x scenarios on Dask: runs the pipeline, so above it
    ("cli", "__main__", ""),
)


def modules(package: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under ``package`` (a package's own
    ``__init__`` is named after the package)."""
    found = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def import_graph(package: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (anywhere in the file: lazy imports count).
    An import of a name from an enclosing package's ``__init__`` (the facade) is not an edge."""
    mods = modules(package)
    name = package.name

    def resolve(target: str) -> str | None:
        while target and target not in mods:
            target = target.rpartition(".")[0]
        return target or None

    graph: dict[str, set[str]] = {m: set() for m in mods}
    for module, path in mods.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    here = module.split(".") if is_package else module.split(".")[:-1]
                    base = ".".join(here[: len(here) - node.level + 1] + ([base] if base else []))
                targets = [base, *(f"{base}.{alias.name}" for alias in node.names)]
            else:
                continue
            for target in targets:
                if target != name and not target.startswith(name + "."):
                    continue
                found = resolve(target)
                facade = found is not None and mods[found].name == "__init__.py" and module.startswith(found + ".")
                if found and found != module and not facade:
                    graph[module].add(found)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def layer_of(module: str, layers=LAYERS) -> int:
    """Index in ``layers`` of the longest entry that is a prefix of ``module`` (below the package)."""
    inner = module.partition(".")[2]
    best, rank = -1, None
    for i, names in enumerate(layers):
        for entry in names:
            matches = inner == entry or inner.startswith(entry + ".") if entry else inner == ""
            if matches and len(entry) > best:
                best, rank = len(entry), i
    if rank is None:
        raise KeyError(f"{module} is in no layer; add it to tests/layers.py LAYERS")
    return rank


def upward_arrows(graph: dict[str, set[str]], layers=LAYERS) -> list[str]:
    """Every import of a module in a higher layer than the importer's."""
    return sorted(f"{a} -> {b}" for a, targets in graph.items() for b in targets
                  if layer_of(b, layers) > layer_of(a, layers))  # fmt: skip
