"""Hydraulic cylinder with servo valve: control law, valve inverse, adaptation, guards.

Equations (VDC_NOTES section 5; P-II eqs. 15-22, 37-45; dead volumes after Petrovic and
Mattila): ``f_p = A_a p_a - A_b p_b``, ``fdot_p = beta [u_f - (A_a/x_a + A_b/x_b) xdot]``
with ``x_a = V0a/A_a + x`` and ``x_b = V0b/A_b + l0 - x``, the control law
``u_fd = Y_c theta_c + k_f (f_pr - f_p) + k_x (xdot_r - xdot)`` (P-II eq. 38) and the
inverse of the orifice model (P-II eq. 37), written ``u_fd = -Y_v(u) theta_v`` (P-II eq. 42)
so that the orifice coefficients ``theta_v = [c_p1, c_n1, c_p2, c_n2]`` adapt like the other
groups, with ``s_v = Y_v^T (f_pr - f_p)`` (P-II eqs. 18, 45, 48).

The required piston force derivative ``fdot_pr`` is a filtered numerical derivative
(first-order low pass, default 8 Hz as in the published implementations): an analytic
one would need the derivative of the measured accelerations and the reference jerk,
which a 1 kHz loop on encoder signals does not have.

Guards: pressures are clamped into [p_t, p_s], every square-root argument is kept at or
above ``pressure_margin``, the piston position at least ``stroke_margin`` inside the
stroke, and the valve command saturated to [-1, 1]; each clamp raises a flag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca

from vdc_compose.kinds import adaptation
from vdc_compose.kinds.model import NONNEGATIVE, POLE, POSITIVE, Param
from vdc_compose.variant.schema import Cylinder, HydraulicControl, Valve

FLAG_NAMES = ("pressure_range", "end_stop", "denominator", "saturated")
FRICTION_NAMES = ("coulomb_positive", "coulomb_negative", "viscous_positive", "viscous_negative")
CYLINDER_NAMES = ("inverse_bulk_modulus", "area_a", "area_b")
VALVE_NAMES = ("c_p1", "c_n1", "c_p2", "c_n2")
# The adaptation groups of every valve-controlled cylinder: (group, element names, unit, what).
ADAPTATION_GROUPS = (
    ("friction", FRICTION_NAMES, "N, N s/m", "piston friction parameters"),
    ("cylinder", CYLINDER_NAMES, "1/Pa, m^2", "cylinder parameters [1/beta, A_a, A_b]"),
    ("valve_coefficients", VALVE_NAMES, "m^3/(s Pa^0.5)", "orifice coefficients [c_p1, c_n1, c_p2, c_n2]"),
)


@dataclass(frozen=True)
class PistonMotion:
    """What the transmission hands the cylinder: piston position, velocities, force."""

    x: ca.SX
    dx: ca.SX
    dx_r: ca.SX
    f_cr: ca.SX
    singular: ca.SX  # 1 when the transmission had to floor a Jacobian
    # Internal leakage coefficient c_l to compensate in u_fd (0: none, the law of P-II eq. 38):
    # fdot_p = beta [u_f - (A_a/x_a + A_b/x_b) xdot - c_l (p_a - p_b)(1/x_a + 1/x_b)].
    leakage: ca.SX | float = 0.0


def parameters(cylinder: Cylinder, valve: Valve, control: HydraulicControl, dt: float,
               filter_hz: float) -> list[Param]:
    c = valve.coefficient
    f = cylinder.friction
    return [
        Param("area_a", (cylinder.area_a,), "m^2", "piston-side area A_a", requires=POSITIVE),
        Param("area_b", (cylinder.area_b,), "m^2", "rod-side area A_b", requires=POSITIVE),
        Param("stroke", (cylinder.stroke,), "m", "maximum stroke l0", requires=POSITIVE),
        Param("dead_volume_a", (cylinder.dead_volume_a,), "m^3", "dead volume, side A", requires=NONNEGATIVE),
        Param("dead_volume_b", (cylinder.dead_volume_b,), "m^3", "dead volume, side B", requires=NONNEGATIVE),
        Param("force_gain", (control.force_gain,), "m^2/(N s)", "k_f of P-II eq. 38", requires=POSITIVE,
              condition="k_f > 0"),
        Param("velocity_gain", (control.velocity_gain,), "m", "k_x of P-II eq. 38", requires=POSITIVE,
              condition="k_x > 0"),
        Param("friction_smoothing", (f.smoothing_velocity,), "m/s", "v_s of the tanh switch", requires=POSITIVE),
        *adaptation.adaptation_params(
            "friction", (f.coulomb_positive, f.coulomb_negative, f.viscous_positive,
                         f.viscous_negative), control.friction_adaptation, dt,
            "N, N s/m", "piston friction parameters [F_Cp, F_Cn, b_p, b_n]"),
        *adaptation.adaptation_params(
            "cylinder", (1.0 / cylinder.bulk_modulus, cylinder.area_a, cylinder.area_b),
            control.cylinder_adaptation, dt, "1/Pa, m^2",
            "cylinder parameters [1/beta, A_a, A_b] of P-II eq. 41"),
        # after friction and cylinder: a subsystem's groups are in the order of their outputs
        *_valve_params(c, control, dt),
        Param("sample_time", (dt,), "s", "control period Ts", requires=POSITIVE),
        Param("derivative_filter", (math.exp(-2 * math.pi * filter_hz * dt),), "1",
              "pole of the first-order filter on the numerical derivative of f_pr", requires=POLE),
        Param("pressure_margin", (0.2e6,), "Pa", "smallest pressure drop used in the valve inverse", requires=POSITIVE),
        Param("stroke_margin", (1.0e-3,), "m", "closest approach to an end stop in the model", requires=POSITIVE),
    ]  # fmt: skip


def _valve_params(coefficient: float, control: HydraulicControl, dt: float) -> list[Param]:
    """theta_v as an adaptation group; the nominal values and the lower bounds must be positive
    (the valve inverse divides by the coefficients)."""
    params = adaptation.adaptation_params(
        "valve_coefficients", (coefficient,) * 4, control.valve_adaptation, dt, "m^3/(s Pa^0.5)",
        "orifice coefficients [c_p1, c_n1, c_p2, c_n2] (Q_N / sqrt(dp_N), P-II eq. 19)")  # fmt: skip
    positive = {"valve_coefficients": "valve coefficients > 0",
                "valve_coefficients_lower": "valve coefficient lower bounds > 0"}  # fmt: skip
    return [replace(p, requires=POSITIVE, condition=positive[p.name]) if p.name in positive else p for p in params]


def friction_regressor(velocity: ca.SX, smoothing: ca.SX) -> ca.SX:
    """``Y_f`` of the smooth Coulomb + viscous model (schema ``Friction``)."""
    s_pos = (1 + ca.tanh(velocity / smoothing)) / 2
    s_neg = 1 - s_pos
    return ca.horzcat(s_pos, -s_neg, velocity * s_pos, velocity * s_neg)


def _signed_root(drop: ca.SX, margin: ca.SX) -> ca.SX:
    return ca.sqrt(ca.fmax(drop, margin))


def control_law(motion: PistonMotion, sym: dict[str, ca.SX]) -> dict[str, ca.SX]:
    """Valve command and adaptation step from piston motion, pressures and state."""
    p_s, p_t = sym["p_s"], sym["p_t"]
    p_a = adaptation.clamp(sym["p_a"], p_t, p_s)
    p_b = adaptation.clamp(sym["p_b"], p_t, p_s)
    pressure_range = ca.logic_or(
        ca.logic_or(sym["p_a"] < p_t, sym["p_a"] > p_s),
        ca.logic_or(ca.logic_or(sym["p_b"] < p_t, sym["p_b"] > p_s), p_s <= p_t),
    )
    stroke, margin = sym["stroke"], sym["stroke_margin"]
    x = adaptation.clamp(motion.x, margin, stroke - margin)  # NaN-passing, like every clamp
    end_stop = ca.logic_or(motion.x <= margin, motion.x >= stroke - margin)
    area_a, area_b = sym["area_a"], sym["area_b"]
    x_a = sym["dead_volume_a"] / area_a + x  # effective chamber lengths with dead volume
    x_b = sym["dead_volume_b"] / area_b + stroke - x
    f_p = area_a * p_a - area_b * p_b

    y_f = friction_regressor(motion.dx_r, sym["friction_smoothing"])
    f_pr = motion.f_cr + y_f @ sym["friction"]  # P-II eq. 39
    ts = sym["sample_time"]
    raw_derivative = ca.if_else(sym["primed"] > 0.5, (f_pr - sym["f_pr_previous"]) / ts, 0)
    alpha = sym["derivative_filter"]
    df_pr = alpha * sym["df_pr_previous"] + (1 - alpha) * raw_derivative

    y_c = ca.horzcat(df_pr, motion.dx / x_a, motion.dx / x_b)  # P-II eq. 40 with dead volumes
    force_error = f_pr - f_p
    velocity_error = motion.dx_r - motion.dx
    u_fd = y_c @ sym["cylinder"] + sym["force_gain"] * force_error + sym["velocity_gain"] * velocity_error
    if not (isinstance(motion.leakage, float) and motion.leakage == 0.0):
        u_fd = u_fd + motion.leakage * (p_a - p_b) * (1 / x_a + 1 / x_b)  # leakage flow, VDC_NOTES sec. 5

    c = sym["valve_coefficients"]
    pm = sym["pressure_margin"]
    drops = (p_s - p_a, p_a - p_t, p_s - p_b, p_b - p_t)
    denominator = ca.logic_or(
        ca.logic_or(drops[0] < pm, drops[1] < pm), ca.logic_or(drops[2] < pm, drops[3] < pm)
    )
    # Inverse of the orifice model, P-II eq. 37 (x replaced by the effective lengths).
    den_extend = c[0] * _signed_root(drops[0], pm) / x_a + c[3] * _signed_root(drops[3], pm) / x_b
    den_retract = c[1] * _signed_root(drops[1], pm) / x_a + c[2] * _signed_root(drops[2], pm) / x_b
    u_raw = ca.if_else(u_fd > 0, u_fd / den_extend, u_fd / den_retract)
    u = adaptation.clamp(u_raw, -1, 1)  # a NaN stays NaN: the output guard then commands the safe state
    saturated = ca.fabs(u_raw) > 1

    s_f = y_f.T @ velocity_error  # P-II eq. 43
    s_c = y_c.T @ force_error
    # u_fd = -Y_v theta_v for the u realised (P-II eqs. 18, 42); s_v = Y_v^T (f_pr - f_p) (eq. 45)
    roots = [_signed_root(drop, pm) for drop in drops]
    extend, retract = ca.if_else(u > 0, u, 0), ca.if_else(u < 0, u, 0)
    y_v = -ca.horzcat(extend * roots[0] / x_a, retract * roots[1] / x_a, retract * roots[2] / x_b,
                      extend * roots[3] / x_b)  # fmt: skip
    s_v = y_v.T @ force_error
    return {
        "u": u,
        "f_pr": f_pr,
        "f_p": f_p,
        "x": x,
        "dx_r": motion.dx_r,
        "flags": ca.vertcat(pressure_range, end_stop, ca.logic_or(denominator, motion.singular), saturated),
        "f_pr_next": f_pr,
        "df_pr_next": df_pr,
        "s_friction": s_f,
        "s_cylinder": s_c,
        "s_valve_coefficients": s_v,
    }
