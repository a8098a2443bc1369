"""Parameter adaptation with projection (Zhu Def. 2.11, VDC_NOTES section 8).

Discretised at the control rate: ``theta+ = clamp(theta + Ts rho s, lower, upper)``.
Clamping after the Euler step is the discrete form of the projection: an element at a
bound whose update would push it outward stays at the bound, so
``(theta - theta_hat)(s - kappa) <= 0`` holds for any theta inside the bounds.
"""

from __future__ import annotations

import casadi as ca

from vdc_compose.kinds.model import NONNEGATIVE, SWITCH, Param, StateVar
from vdc_compose.variant.schema import Adaptation


def clamp(x: ca.SX, lower, upper) -> ca.SX:
    """``x`` limited to [lower, upper], elementwise, with a NaN passed through.

    ``fmin(fmax(x, lower), upper)`` would turn a NaN into ``lower`` (C's fmax returns the
    other argument), hiding a broken computation behind a plausible value; a NaN kept
    as NaN reaches the step's finite check, which commands the safe state and sets the
    output-non-finite status bit (fuzz finding, README).
    """
    return ca.if_else(x < lower, lower, ca.if_else(x > upper, upper, x))


def projected_update(theta_hat: ca.SX, s: ca.SX, rate_dt: ca.SX, lower: ca.SX, upper: ca.SX):
    """One projected adaptation step; ``rate_dt = rho * Ts`` (0 disables the update)."""
    return clamp(theta_hat + rate_dt * s, lower, upper)


def adaptation_params(group: str, nominal, settings: Adaptation, dt: float, unit: str,
                      what: str) -> list[Param]:
    """Nominal values, switch, per-element rate and ordered bounds of one parameter group.

    The update gain is normalised per element, ``rho_i = rate * w_i^2`` with ``w_i`` the
    half-width of the projection band, so one ``rate`` suits elements of very different
    scales (kg next to kg m^2, 1/beta ~ 1e-9 next to areas ~ 1e-3).
    """
    nominal = tuple(float(v) for v in nominal)
    span = tuple(abs(v) * settings.bound_fraction for v in nominal)
    # An element whose nominal is zero still gets a band so that it can adapt.
    span = tuple(s if s > 0 else settings.bound_fraction for s in span)
    return [
        Param(group, nominal, unit, f"nominal {what}"),
        Param(f"{group}_adapt", (1.0 if settings.enabled else 0.0,), "1",
              f"1 = use and adapt the estimate of the {what}, 0 = use the nominal value", requires=SWITCH),
        Param(f"{group}_rate_dt", tuple(settings.rate * w * w * dt for w in span), "SI",
              f"adaptation gain rho_i times the sample time, per element of the {what} (0 freezes it)",
              requires=NONNEGATIVE),
        Param(f"{group}_lower", tuple(v - s for v, s in zip(nominal, span)), unit,
              f"projection lower bound of the {what}"),
        Param(f"{group}_upper", tuple(v + s for v, s in zip(nominal, span)), unit,
              f"projection upper bound of the {what}"),
    ]  # fmt: skip


def adaptation_state(group: str, size: int, what: str) -> StateVar:
    return StateVar(f"{group}_hat", size, group, f"adapted estimate of the {what}")
