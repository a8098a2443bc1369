"""What the tests read out of a generated folder's manifest.json beyond the signal lists."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class AdaptationGroup:
    """One projected adaptation group: ``<subsystem>.<field>_adapt`` switches it, the estimate
    is clamped to ``[<field>_lower, <field>_upper]`` and reported as ``outputs`` (in order)."""

    subsystem: str
    field: str
    size: int
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    outputs: tuple[str, ...]

    @property
    def switch(self) -> str:
        return f"{self.field}_adapt"


def adaptation_groups(manifest: dict) -> list[AdaptationGroup]:
    """Every adaptation group with its ``theta_hat.*`` outputs.

    An estimate is named ``theta_hat.<field>.<element>`` when the group has its own name
    (the backlash inverse of a reference law), otherwise ``theta_hat.<subsystem>.<element>``
    with the subsystem's groups in parameter order. Fails unless every ``theta_hat`` output
    belongs to exactly one group.
    """
    params = {(p["subsystem"], p["field"]): p for p in manifest["parameters"]}
    estimates = [o["name"] for o in manifest["outputs"] if o["name"].startswith("theta_hat.")]
    unclaimed = list(estimates)
    groups = []
    for p in manifest["parameters"]:
        if not (p["field"].endswith("_adapt") and p["size"] == 1):
            continue
        sub, field = p["subsystem"], p["field"][: -len("_adapt")]
        size = params[(sub, field)]["size"]
        own = [n for n in unclaimed if n.startswith(f"theta_hat.{field}.")]
        names = own if len(own) == size else [n for n in unclaimed if n.startswith(f"theta_hat.{sub}.")][:size]
        assert len(names) == size, f"{sub}.{field}: {size} parameters but outputs {names}"
        for n in names:
            unclaimed.remove(n)
        lower, upper = params[(sub, f"{field}_lower")]["default"], params[(sub, f"{field}_upper")]["default"]
        groups.append(AdaptationGroup(sub, field, size, tuple(lower), tuple(upper), tuple(names)))
    assert not unclaimed, f"theta_hat outputs of no adaptation group: {unclaimed}"
    return groups


def band_of_estimates(manifest: dict) -> dict[str, float]:
    """``theta_hat`` output name -> width of its projection band (upper - lower, defaults)."""
    return {
        name: hi - lo
        for g in adaptation_groups(manifest)
        for name, lo, hi in zip(g.outputs, g.lower, g.upper, strict=True)
    }


def variant_file(repo: Path, name: str) -> Path:
    """The variant file a shipped ``generated/<name>/`` folder was composed from."""
    for folder in (repo / "variants", repo / "variants" / "synthetic", repo / "variants" / "linear"):
        if (folder / f"{name}.yaml").is_file():
            return folder / f"{name}.yaml"
    raise FileNotFoundError(f"no variant file for generated/{name} under {repo / 'variants'}")
