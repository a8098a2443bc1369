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
):
    """A function ``rng -> values`` of random values for ``free`` symbols, drawn by input name
    (``draw``): ``params`` the owner's nominal parameters, ``limits`` its joint range."""
    specs = [(symbol_name(s).split(".", 1)[-1], s.numel()) for s in free]
    overrides = overrides or {}

    def sample(rng: np.random.Generator) -> list[np.ndarray]:
        values = {}
        for name, size in specs:
            values[name] = draw(name, size, rng, params, limits, hydraulics, extreme, adapt)
        for name, fn in overrides.items():
            if name in values:
                values[name] = fn(rng, values)
        return [values[name] for name, _ in specs]

    return sample


def symbol_name(symbol: ca.SX) -> str:
    if symbol.numel() == 1:
        return symbol.name()
    return symbol[0].name().rsplit("_", 1)[0]  # CasADi names vector elements "<name>_<i>"


def draw(name, size, rng, params, limits, hyd, extreme, adapt) -> np.ndarray:
    """Physically plausible random values, by the name of the kernel input."""
    if name == "adapt" or name.endswith("_adapt"):
        return np.ones(size) if adapt else np.zeros(size)
    if name == "rate_dt" or name.endswith("_rate_dt"):
        return np.full(size, 1e3) if extreme else rng.uniform(1e-3, 1e-2, size)
    if name in params:
        return np.array(params[name], dtype=float).reshape(size)
    if name in ("q", "q_d"):
        lo, hi = limits
        return rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo), size)
    if name in ("p_a", "p_b"):
        return rng.uniform(hyd.tank_pressure + 1.0e6, hyd.supply_pressure - 1.0e6, size)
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
    return rng.uniform(-scale, scale, size)
