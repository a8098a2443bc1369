"""The variant format: a base, links, actuators, a tool and a reference law (pydantic, immutable).

The unions of the ``kind:``-tagged entries (base, actuators, reference law), the tool object and
the defaults are built from the kind registry, so a new kind's schema model (in its own module)
is accepted by being registered. The kind-independent parts (links, cylinders, valves,
adaptation, hydraulics, control loop) are in ``schema.py``.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field, PrivateAttr, field_validator

from vdc_compose.kinds.registry import controller_tags, schemas_in_role
from vdc_compose.variant.schema import ControlLoop, Hydraulics, Model, Name


def _union(role: str):
    """The discriminated union of the registered schemas of ``role`` (registry order)."""
    members = schemas_in_role(role)
    return Annotated[Union[members], Field(discriminator="kind")]  # noqa: UP007 (a runtime tuple)


def _default(role: str):
    """The entry of the first registered kind of ``role`` whose schema needs no field (its default)."""
    for schema in schemas_in_role(role):
        if all(not field.is_required() for field in schema.model_fields.values()):
            return schema()
    raise LookupError(f"no registered {role} kind has a default entry")


def _single(role: str) -> type:
    """The one registered schema of ``role`` (the tool object: a variant carries at most one)."""
    (schema,) = schemas_in_role(role)
    return schema


Actuator = _union("actuator")
Base = _union("base")
Reference = _union("reference")
Link = _single("link")
Tool = _single("tool")
Controller = Literal[("vdc", *controller_tags())]  # vdc, or a controller kind without a certificate


class Variant(Model):
    """One product variant: base + links + actuators."""

    name: Name
    description: str = Field("", description="free text for people; written escaped into generated comments")
    base: Base = _default("base")
    hydraulics: Hydraulics = Hydraulics()
    control: ControlLoop = ControlLoop()
    links: tuple[Link, ...] = Field(min_length=1)
    actuators: tuple[Actuator, ...] = ()
    tool: Tool | None = Field(None, description="tool object at the end of a chain (grapple, gripper)")
    reference: Reference = _default("reference")
    controller: Controller = Field(
        "vdc", description="vdc (certified) or linear: the P-V full-state feedback of a series elastic "
        "actuator (no stability certificate)"
    )

    _source: object = PrivateAttr(default=None)

    @field_validator("tool", mode="before")
    @classmethod
    def _one_tool(cls, tool):
        if isinstance(tool, (list, tuple)):
            raise ValueError(f"a variant carries one tool object (a mapping), not a list of {len(tool)}; "
                             "a second gripper is a second variant")  # fmt: skip
        return tool

    @property
    def source(self):
        """Where each field came from (file, line), for error messages."""
        return self._source
