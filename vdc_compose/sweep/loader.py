"""Load a sweep file: the variant loader's located YAML reading, the sweep schema, then the
checks a schema cannot state (variant files and globs, scenarios, every parameter path
against every variant and scenario), each error naming file, line and field."""

from __future__ import annotations

import glob
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import ValidationError

from vdc_compose.scenario.schema import Scenario
from vdc_compose.sweep import sampling
from vdc_compose.sweep.schema import DISTRIBUTIONS, Grid, Normal, Sweep, Uniform
from vdc_compose.variant import load_variant
from vdc_compose.variant.format import Variant
from vdc_compose.variant.loader import (
    VariantError,
    _describe_pydantic_error,
    first_problem,
    format_path,
    read_located,
)


class SweepError(VariantError):
    """A mistake in a sweep file (or its output folder), naming file, line and field."""


@dataclass
class SweepPlan:
    """A checked sweep: the loaded variants (with their files) and scenarios, and its file."""

    sweep: Sweep
    file: Path
    variants: dict[str, tuple[Path, Variant]] = field(default_factory=dict)  # name -> (file, variant)
    scenarios: dict[str, Scenario] = field(default_factory=dict)

    def definition_hash(self) -> str:
        """Hash of what the results depend on: the sweep, every resolved variant and scenario."""
        parts = {
            "sweep": self.sweep.model_dump(mode="json", warnings=False),
            "variants": {n: [f.name, v.model_dump(mode="json", warnings=False)] for n, (f, v) in self.variants.items()},
            "scenarios": {n: s.model_dump(mode="json", warnings=False) for n, s in self.scenarios.items()},
        }
        return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def load_sweep(path: str | Path) -> SweepPlan:
    """Load and check a sweep file; SweepError (or the variant's or scenario's own error)."""
    file = Path(path)
    data, source = read_located(file, "sweep", SweepError)
    try:
        sweep = Sweep.model_validate(data)
    except ValidationError as exc:
        first, others = first_problem(exc)
        loc = tuple(first["loc"])
        if loc[:1] == ("perturb",):
            loc = loc[:2]
        loc = tuple(p for p in loc if not (isinstance(p, str) and (p.startswith("[") or p in DISTRIBUTIONS)))
        text = _describe_pydantic_error(first)
        if first["type"] == "string_pattern_mismatch" and loc[:1] == ("perturb",):
            text = "a parameter path is dotted lower-case names, e.g. links.lift_boom.mass or plant.friction_scale"
        more = f" ({len(others)} more problem(s) after this one)" if others else ""
        raise SweepError(source.locate(loc), format_path(loc), text + more) from None
    plan = SweepPlan(sweep, file)

    def fail(at: tuple, message: str):
        raise SweepError(source.locate(at), format_path(at), message)

    for i, pattern in enumerate(sweep.variants):
        matches = sorted(glob.glob(str(file.parent / pattern))) if glob.has_magic(pattern) else [file.parent / pattern]
        if not matches or not Path(matches[0]).is_file():
            fail(("variants", i), f"'{pattern}' " + ("matches no file" if glob.has_magic(pattern) else
                 "does not exist") + f" (relative to {file.parent or '.'})")  # fmt: skip
        for match in matches:
            variant = load_variant(match)
            if variant.name in plan.variants and plan.variants[variant.name][0].resolve() != Path(match).resolve():
                fail(("variants", i), f"two variant files named '{variant.name}': {plan.variants[variant.name][0]} "
                     f"and {match}; names identify runs and must differ")  # fmt: skip
            plan.variants[variant.name] = (Path(match), variant)
    for i, reference in enumerate(sweep.scenarios):
        scenario = _scenario(reference, file, ("scenarios", i), fail)
        if scenario.name in plan.scenarios:
            fail(("scenarios", i), f"scenario '{scenario.name}' is listed twice")
        plan.scenarios[scenario.name] = scenario
    for name, (_, variant) in plan.variants.items():
        for scenario_name, scenario in plan.scenarios.items():
            from vdc_compose.sim.scenario_run import bind

            try:
                bind(scenario, variant, warn=True)
            except VariantError as error:
                fail(("scenarios",), f"scenario '{scenario_name}' does not fit variant '{name}': {error}")
    for path, distribution in sweep.perturb.items():
        _check_path(plan, path, distribution, lambda message, p=path: fail(("perturb", p), message))
    _check_size(sweep, plan, fail)
    return plan


# A million runs of even a 1 s scenario are about six CPU-days; the runs are listed (and the
# grid's points formed) before the first starts, so the count is checked from the file alone.
MAX_RUNS = 1_000_000


def _check_size(sweep: Sweep, plan: SweepPlan, fail) -> None:
    grids = [(path, len(d.grid)) for path, d in sweep.perturb.items() if isinstance(d, Grid)]
    points = math.prod(n for _, n in grids)
    runs = points * sweep.samples * len(plan.variants) * len(plan.scenarios)
    if runs > MAX_RUNS:
        spelled = " x ".join([f"{n} ({path})" for path, n in grids] + [f"{sweep.samples} samples",
                             f"{len(plan.variants)} variant(s)", f"{len(plan.scenarios)} scenario(s)"])  # fmt: skip
        fail(("perturb",) if grids else ("samples",), f"{runs:,} runs ({spelled}); at most {MAX_RUNS:,} in one "
             "sweep: split it into several, or draw samples instead of gridding every axis")  # fmt: skip


def _scenario(reference: str, file: Path, at: tuple, fail) -> Scenario:
    from vdc_compose.pipeline import resolve_scenario
    from vdc_compose.scenario import ScenarioError

    local = file.parent / reference
    try:
        scenario = resolve_scenario(local if reference.endswith((".yaml", ".yml")) else reference)
    except ScenarioError as error:
        if reference.endswith((".yaml", ".yml")) and not local.is_file():
            fail(at, f"scenario file '{reference}' does not exist (relative to {file.parent})")
        if error.location.file == Path(reference):  # an unknown name, not an error inside a file
            fail(at, error.message)
        raise
    return scenario


def _check_path(plan: SweepPlan, path: str, distribution, fail) -> None:
    """The path names a number of every variant (or a scenario option) and every value that
    stands for the distribution is valid there."""
    values = sampling.representative_values(distribution)
    continuous = isinstance(distribution, Uniform | Normal)
    integer_field = f"{path} is an integer; give integers: [low, high], grid: or choice: of integers"
    if sampling.scope(path) != "variant":
        try:
            sampling.check_scenario_path(path)
            head, _, option = path.partition(".")
            nominal = getattr(sampling.SCENARIO_SCOPES[head](), option)
            if continuous and isinstance(nominal, int):
                try:
                    sampling.perturbed_scenario(next(iter(plan.scenarios.values())), {path: nominal + 0.5})
                except ValidationError:
                    fail(integer_field)
            for scenario in plan.scenarios.values():
                for value in values:
                    sampling.perturbed_scenario(scenario, {path: value})
        except sampling.PathError as error:
            fail(str(error))
        except ValidationError as error:
            fail(f"value {value!r} is not valid here: {_describe_pydantic_error(error.errors()[0])}")
        return
    for name, (_, variant) in plan.variants.items():
        try:
            dump = variant.model_dump(mode="json", warnings=False)
            nominal = dump
            for key in sampling.variant_keys(dump, path):
                nominal = nominal[key]
            if continuous and isinstance(nominal, int):
                try:
                    sampling.perturbed_variant(variant, {path: nominal + 0.5})
                except ValidationError:
                    fail(integer_field)
            for value in values:
                sampling.perturbed_variant(variant, {path: value})
        except sampling.PathError as error:
            fail(f"in variant '{name}': {error}")
        except ValidationError as error:
            fail(f"value {value!r} is not valid in variant '{name}': {_describe_pydantic_error(error.errors()[0])}")
