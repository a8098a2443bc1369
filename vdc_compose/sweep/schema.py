"""The sweep file format: which variants and scenarios to run, which parameters to perturb
(a distribution or a grid per dotted path), how many random samples, and the master seed.

Semantics (docs/sweeps.md): every grid point (the cartesian product of the grids) is run
with ``samples`` random draws of the other perturbations, for every variant x scenario.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    Tag,
    model_validator,
)

Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=40)]
Real = StrictFloat | StrictInt
ParameterPath = Annotated[str, Field(pattern=r"^[a-z_][a-z0-9_]*(\.[a-z0-9_]+)+$", max_length=200)]


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Uniform(Model):
    """Uniform on ``[low, high]``."""

    uniform: tuple[Real, Real] = Field(description="[low, high]")

    @model_validator(mode="after")
    def _ordered(self):
        low, high = self.uniform
        if not low < high:
            raise ValueError(f"uniform bounds must satisfy low < high, got [{low}, {high}]")
        return self


class Normal(Model):
    """Normal with ``mean`` and standard deviation ``std`` (> 0)."""

    normal: tuple[Real, Real] = Field(description="[mean, std]")

    @model_validator(mode="after")
    def _spread(self):
        if not self.normal[1] > 0:
            raise ValueError(f"the standard deviation of normal: [mean, std] must be > 0, got {self.normal[1]}")
        return self


class Integers(Model):
    """Uniform integers ``low..high`` inclusive (e.g. sensor noise seeds)."""

    integers: tuple[StrictInt, StrictInt] = Field(description="[low, high], both included")

    @model_validator(mode="after")
    def _ordered(self):
        if not self.integers[0] <= self.integers[1]:
            raise ValueError(f"integers bounds must satisfy low <= high, got {list(self.integers)}")
        return self


class Choice(Model):
    """One of the listed values, each equally likely."""

    choice: tuple[Real, ...] = Field(min_length=1, description="the values to choose from")


class Grid(Model):
    """Every listed value in turn: a grid axis (crossed with the other grids)."""

    grid: tuple[Real, ...] = Field(min_length=1, description="the grid values")


DISTRIBUTIONS = ("uniform", "normal", "integers", "choice", "grid")


def _distribution_tag(value) -> str | None:
    keys = set(value) if isinstance(value, dict) else {k for k in DISTRIBUTIONS if hasattr(value, k)}
    found = [k for k in DISTRIBUTIONS if k in keys]
    return found[0] if len(found) == 1 and len(keys) == 1 else None


Distribution = Annotated[
    Annotated[Uniform, Tag("uniform")]
    | Annotated[Normal, Tag("normal")]
    | Annotated[Integers, Tag("integers")]
    | Annotated[Choice, Tag("choice")]
    | Annotated[Grid, Tag("grid")],
    Discriminator(
        _distribution_tag,
        custom_error_type="unknown_distribution",
        custom_error_message="a perturbation is one of {uniform: [low, high]}, {normal: [mean, std]}, "
        "{integers: [low, high]}, {choice: [v1, v2, ...]} or {grid: [v1, v2, ...]}",
    ),
]


class Sweep(Model):
    """Variants x scenarios x perturbations, run on Dask distributed, stored as Parquet."""

    name: Name = Field(description="the sweep's name (recorded in every row)")
    description: str = Field("", description="one line for people")
    variants: tuple[str, ...] = Field(min_length=1, description="variant files or globs, relative to this file")
    scenarios: tuple[str, ...] = Field(
        min_length=1, description="scenario files (relative to this file) or names of shipped scenarios"
    )
    samples: Annotated[StrictInt, Field(ge=1, le=1_000_000)] = Field(
        1, description="random draws per grid point (per variant and scenario)"
    )
    seed: Annotated[StrictInt, Field(ge=0)] = Field(0, description="master seed of every random draw")
    perturb: dict[ParameterPath, Distribution] = Field(
        default_factory=dict,
        description="dotted parameter path -> distribution or grid: links.<link>.<field>, "
        "actuators.<actuator>.<field>, hydraulics.<field>, ... of the variant (the plant), "
        "plant.<option> and sensors.<option> of the scenario",
    )
    controller: Literal["nominal", "follows"] = Field(
        "nominal",
        description="nominal: the controller keeps the composed nominal variant (model mismatch); "
        "follows: it is composed from the perturbed variant too",
    )
    plant: Literal["auto", "compiled", "python"] = Field(
        "auto", description="plant implementation, as simulate --plant"
    )
    traces: StrictBool = Field(True, description="store every run's traces at full resolution")
