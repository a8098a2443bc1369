"""The runs of a sweep and the parameter values of each: grid points x random draws, every
draw seeded from the master seed and the run's identity (never from execution order), and
the dotted parameter paths applied to a variant (the plant) or a scenario (plant options).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
from dataclasses import dataclass

import numpy as np

from vdc_compose.scenario.schema import PlantOptions, Scenario, SensorOptions
from vdc_compose.sweep.schema import Choice, Grid, Integers, Normal, Sweep, Uniform
from vdc_compose.variant.format import Variant

SCENARIO_SCOPES = {"plant": PlantOptions, "sensors": SensorOptions}
INERTIAL_FIELDS = ("mass", "com", "inertia")  # links.<link>.mass means links.<link>.inertial.mass


class PathError(ValueError):
    """A parameter path that does not name a number of the variant or the scenario."""


def scope(path: str) -> str:
    """``"plant"`` or ``"sensors"`` for the scenario's options, ``"variant"`` otherwise."""
    head = path.split(".")[0]
    return head if head in SCENARIO_SCOPES else "variant"


def variant_keys(dump: dict, path: str) -> tuple:
    """The keys of ``path`` in a variant's ``model_dump``: list items by name (links,
    actuators), ``inertial.`` implied before mass/com/inertia; PathError when it names no number."""
    node, keys, walked = dump, [], []
    for part in path.split("."):
        where = ".".join(walked) or "the variant"
        if isinstance(node, list):
            if part.isdigit() and not (node and isinstance(node[0], dict) and "name" in node[0]):
                index = int(part)
                if index >= len(node):
                    raise PathError(f"{where} has {len(node)} values; index {index} is out of range")
            else:
                names = [item.get("name") for item in node if isinstance(item, dict)]
                if part not in names:
                    raise PathError(f"'{part}' is not in {where} (its names: {', '.join(map(str, names))})")
                index = names.index(part)
            keys.append(index)
            node = node[index]
        elif isinstance(node, dict):
            if part not in node and part in INERTIAL_FIELDS and isinstance(node.get("inertial"), dict):
                keys.append("inertial")
                node = node["inertial"]
            if part not in node:
                fields = ", ".join(sorted(k for k in node if node[k] is not None))
                raise PathError(f"'{part}' is not a field of {where} (its fields: {fields})")
            keys.append(part)
            node = node[part]
        elif node is None:
            raise PathError(f"{where} is not set in this variant")
        else:
            raise PathError(f"{where} is a single value; '{part}' cannot follow it")
        walked.append(part)
    if isinstance(node, bool) or not isinstance(node, int | float):
        what = "a group of values; name one of them" if isinstance(node, dict | list) else f"not a number ({node!r})"
        raise PathError(f"{path} is {what}")
    return tuple(keys)


def _set(tree: dict, keys: tuple, value) -> None:
    for key in keys[:-1]:
        tree = tree[key]
    tree[keys[-1]] = value


def _typed(old, value):
    """``value`` for a field holding ``old``: a float field gets a float, an integer field an
    integer when the value is one (else the float, for the schema to refuse)."""
    if isinstance(old, float):
        return float(value)
    if isinstance(old, int) and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def perturbed_variant(variant: Variant, values: dict[str, float]) -> Variant:
    """A copy of ``variant`` with the variant-scope ``values`` set (validated again)."""
    dump = variant.model_dump(mode="json", warnings=False)
    for path, value in values.items():
        if scope(path) == "variant":
            keys = variant_keys(dump, path)
            old = dump
            for key in keys:
                old = old[key]
            _set(dump, keys, _typed(old, value))
    return Variant.model_validate(dump)


def perturbed_scenario(scenario: Scenario, values: dict[str, float]) -> Scenario:
    """A copy of ``scenario`` with ``plant.<option>`` and ``sensors.<option>`` values set."""
    dump = scenario.model_dump(mode="json", warnings=False)
    for path, value in values.items():
        head = scope(path)
        if head == "variant":
            continue
        keys = ("plant", "options" if head == "plant" else "sensors", *path.split(".")[1:])
        old = dump
        for key in keys:
            old = old[key]
        _set(dump, keys, _typed(old, value))
    changed = Scenario.model_validate(dump)
    changed.__dict__["_source"] = scenario.__dict__.get("_source")
    return changed


def check_scenario_path(path: str) -> None:
    """PathError unless ``path`` is ``plant.<option>`` or ``sensors.<option>`` of a scenario."""
    head, _, rest = path.partition(".")
    fields = SCENARIO_SCOPES[head].model_fields
    if rest not in fields:
        raise PathError(f"'{rest}' is not an option of the scenario's {head} (its options: {', '.join(fields)})")


def representative_values(distribution) -> list:
    """Values that stand for a distribution when a sweep is checked: every listed value, the
    bounds of integers, the midpoint of uniform, the mean of normal."""
    if isinstance(distribution, Grid | Choice):
        return list(distribution.grid if isinstance(distribution, Grid) else distribution.choice)
    if isinstance(distribution, Integers):
        return list(distribution.integers)
    if isinstance(distribution, Uniform):
        return [0.5 * (distribution.uniform[0] + distribution.uniform[1])]
    return [distribution.normal[0]]


def _stream(path: str) -> int:
    return int.from_bytes(hashlib.sha256(path.encode()).digest()[:8], "little")


def draw(distribution, seed: int, path: str, index: int):
    """Draw ``index`` of the perturbation at ``path``: a function of (seed, path, index) only, so
    every variant, scenario and grid point sees the same draw (common random numbers)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, _stream(path), index]))
    if isinstance(distribution, Uniform):
        return float(rng.uniform(*distribution.uniform))
    if isinstance(distribution, Normal):
        return float(rng.normal(*distribution.normal))
    if isinstance(distribution, Integers):
        return int(rng.integers(distribution.integers[0], distribution.integers[1], endpoint=True))
    values = distribution.choice
    return values[int(rng.integers(len(values)))]


@dataclass(frozen=True)
class Sample:
    """One sample of a variant x scenario: its index, grid point, draw and parameter values."""

    index: int
    grid_point: int
    draw: int
    values: dict


def grid_points(sweep: Sweep) -> list[dict]:
    """Every combination of the grid values, the first grid in the file varying slowest."""
    axes = [(path, d.grid) for path, d in sweep.perturb.items() if isinstance(d, Grid)]
    return [dict(zip([p for p, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]


def samples(sweep: Sweep) -> list[Sample]:
    """Grid points x ``samples`` draws; sample index = grid point x samples + draw."""
    out = []
    for g, point in enumerate(grid_points(sweep)):
        for d in range(sweep.samples):
            values = {}
            for path, distribution in sweep.perturb.items():
                values[path] = (
                    point[path] if isinstance(distribution, Grid) else draw(distribution, sweep.seed, path, d)
                )
            out.append(Sample(g * sweep.samples + d, g, d, values))
    return out


def perturbed_copy(tree, keys: tuple, value):
    """A deep copy of ``tree`` with ``keys`` set to ``value`` (for checking values)."""
    changed = copy.deepcopy(tree)
    _set(changed, keys, value)
    return changed
