"""Random sample points for the floating-point and exact tests: plausible values by input name.

A kernel input is drawn by its name: switches on or off, parameters at their nominal values,
joint positions inside the joint range, pressures between tank and supply, forces at their scale.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def sampler(
    free: list[ca.SX],
    params: dict[str, np.ndarray],
    limits: tuple[float, float],
    hydraulics,
    extreme: bool = False,
    adapt: bool = False,
    overrides: dict | None = None,
) -> Sampler:
    """Random values for ``free`` symbols, drawn by input name (``draw``): ``params`` the
    owner's nominal parameters, ``limits`` its joint range."""
    return Sampler(free, params, limits, hydraulics, extreme, adapt, overrides or {})


class Sampler:
    """``sampler(rng)``: one sample, a list of values for the free symbols; ``matrix(rng, n)``:
    n samples at once (the same values from the same draws as n calls, one row per element)."""

    def __init__(self, free, params, limits, hydraulics, extreme, adapt, overrides) -> None:
        self.specs = [(symbol_name(s).split(".", 1)[-1], s.numel()) for s in free]
        self.rules = [rule(name, size, params, limits, hydraulics, extreme, adapt) for name, size in self.specs]
        self.overrides = overrides

    def __call__(self, rng: np.random.Generator) -> list[np.ndarray]:
        values = {}
        for (name, size), how in zip(self.specs, self.rules):
            values[name] = _drawn(how, size, rng)
        for name, fn in self.overrides.items():
            if name in values:
                values[name] = fn(rng, values)
        return [values[name] for name, _ in self.specs]

    def matrix(self, rng: np.random.Generator, count: int) -> np.ndarray:
        names = [name for name, _ in self.specs]
        spans = [how[1] - how[0] for how in self.rules if isinstance(how, tuple)]
        if len(set(names)) < len(names) or not all(np.isfinite(r) and r >= 0 for r in spans):
            # a repeated name takes its last draw, a bad range raises in Generator.uniform: as the calls do
            samples = [self(rng) for _ in range(count)]
            return np.vstack([np.column_stack([np.ravel(np.asarray(sample[i], dtype=float)) for sample in samples])
                              for i in range(len(self.specs))])  # fmt: skip
        # one sample's draws are its uniform elements in order, then its overrides' draws;
        # low + span * u is how Generator.uniform computes each of them
        offsets = np.cumsum([0] + [size for _, size in self.specs])
        fixed = np.zeros(offsets[-1])
        uniform, low, span = [], [], []
        for i, ((_, size), how) in enumerate(zip(self.specs, self.rules)):
            if isinstance(how, tuple):
                uniform += range(offsets[i], offsets[i + 1])
                low += [how[0]] * size
                span += [how[1] - how[0]] * size
            else:
                fixed[offsets[i] : offsets[i + 1]] = np.ravel(how)
        uniform, low, span = np.array(uniform, dtype=int), np.array(low), np.array(span)
        overridden = [(name, fn, offsets[names.index(name)], size) for name, fn in self.overrides.items()
                      for index_name, size in self.specs if index_name == name]  # fmt: skip
        if not overridden:
            out = np.repeat(fixed[:, None], count, axis=1)
            out[uniform, :] = low[:, None] + span[:, None] * rng.random((count, len(uniform))).T
            return out
        out = np.empty((offsets[-1], count))
        for j in range(count):
            drawn = fixed.copy()
            drawn[uniform] = low + span * rng.random(len(uniform))
            values = {name: drawn[offsets[i] : offsets[i + 1]] for i, (name, _) in enumerate(self.specs)}
            column = drawn.copy()  # the views in values stay as drawn, as the calls' arrays do
            for name, fn, start, size in overridden:
                values[name] = fn(rng, values)
                if np.size(values[name]) != size:
                    raise ValueError(f"sampler override of {name}: {np.size(values[name])} values, {size} expected")
                column[start : start + size] = np.ravel(values[name])
            out[:, j] = column
        return out


def symbol_name(symbol: ca.SX) -> str:
    if symbol.numel() == 1:
        return symbol.name()
    return symbol[0].name().rsplit("_", 1)[0]  # CasADi names vector elements "<name>_<i>"


def draw(name, size, rng, params, limits, hyd, extreme, adapt) -> np.ndarray:
    """Physically plausible random values, by the name of the kernel input."""
    return _drawn(rule(name, size, params, limits, hyd, extreme, adapt), size, rng)


def _drawn(how: tuple[float, float] | np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
    if isinstance(how, tuple):
        return rng.uniform(how[0], how[1], size)
    return how.copy()


def rule(name, size, params, limits, hyd, extreme, adapt) -> tuple[float, float] | np.ndarray:
    """How ``draw`` draws an input: uniformly in (low, high), or a fixed value."""
    if name == "adapt" or name.endswith("_adapt"):
        return np.ones(size) if adapt else np.zeros(size)
    if name == "rate_dt" or name.endswith("_rate_dt"):
        return np.full(size, 1e3) if extreme else (1e-3, 1e-2)
    if name in params:
        return np.array(params[name], dtype=float).reshape(size)
    if name in ("q", "q_d"):
        lo, hi = limits
        return (lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
    if name in ("p_a", "p_b"):
        return (hyd.tank_pressure + 1.0e6, hyd.supply_pressure - 1.0e6)
    if name == "p_s":
        return np.full(size, hyd.supply_pressure)
    if name == "p_t":
        return np.full(size, hyd.tank_pressure)
    if name == "primed":
        return np.ones(size)
    scale = {"tau_r": 1e4, "f_pr_previous": 1e4, "df_pr_previous": 1e4, "F_star_r": 1e3,
             "child_sum": 1e3, "force_error": 1e3}.get(name, 1.0)  # fmt: skip
    if extreme:
        scale *= 1e6
    return (-scale, scale)
