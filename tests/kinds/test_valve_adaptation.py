"""The valve-coefficient adaptation theta_v of every valve-controlled cylinder (P-II eqs. 18,
42, 45, 48; kinds/hydraulic_cylinder.py): its regressor against the orifice model, its
parameters, and the group in the composed controller."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from vdc_compose.kinds import hydraulic_cylinder
from vdc_compose.kinds.hydraulic_cylinder import PistonMotion, control_law

SCALARS = ("p_s", "p_t", "p_a", "p_b", "stroke", "stroke_margin", "area_a", "area_b", "dead_volume_a",
           "dead_volume_b", "friction_smoothing", "sample_time", "primed", "f_pr_previous", "derivative_filter",
           "df_pr_previous", "force_gain", "velocity_gain", "pressure_margin")  # fmt: skip


def _law():
    sym = {name: ca.SX.sym(name) for name in SCALARS}
    sym.update(friction=ca.SX.sym("friction", 4), cylinder=ca.SX.sym("cylinder", 3),
               valve_coefficients=ca.SX.sym("c", 4))  # fmt: skip
    x, dx, dx_r, f_cr = (ca.SX.sym(n) for n in ("x", "dx", "dx_r", "f_cr"))
    out = control_law(PistonMotion(x, dx, dx_r, f_cr, ca.SX(0)), sym)
    return sym, (x, dx, dx_r, f_cr), out


def _orifice_flow(u, c, p_a, p_b, p_s, p_t, x_a, x_b):
    """u_f = Q_a/x_a - Q_b/x_b of the square-root orifices (VDC_NOTES sec. 5), written anew."""

    def nu(dp):
        return ca.sign(dp) * ca.sqrt(ca.fabs(dp))

    opening, closing = ca.if_else(u > 0, 1, 0), ca.if_else(u < 0, 1, 0)
    q_a = c[0] * nu(p_s - p_a) * u * opening + c[1] * nu(p_a - p_t) * u * closing
    q_b = -c[3] * nu(p_b - p_t) * u * opening - c[2] * nu(p_s - p_b) * u * closing
    return q_a / x_a - q_b / x_b


def test_s_v_is_the_orifice_regressor_times_the_force_error():
    """``s_v = Y_v^T (f_pr - f_p)`` with ``Y_v = -d u_f / d theta_v`` of the orifice model at the
    command the law gives (P-II eqs. 18, 45): checked at random unsaturated states, both signs of u."""
    sym, (x, dx, dx_r, f_cr), out = _law()
    c = sym["valve_coefficients"]
    x_a = sym["dead_volume_a"] / sym["area_a"] + out["x"]
    x_b = sym["dead_volume_b"] / sym["area_b"] + sym["stroke"] - out["x"]
    flow = _orifice_flow(ca.SX.sym("u"), c, sym["p_a"], sym["p_b"], sym["p_s"], sym["p_t"], x_a, x_b)
    u_sym = ca.symvar(flow)[[str(v) for v in ca.symvar(flow)].index("u")]
    y_v = -ca.substitute(ca.jacobian(flow, c), u_sym, out["u"])
    expected = y_v.T * (out["f_pr"] - out["f_p"])
    inputs = [*sym.values(), x, dx, dx_r, f_cr]
    check = ca.Function("check", inputs, [out["s_valve_coefficients"], expected, out["u"]])
    rng = np.random.default_rng(3)
    signs = set()
    for _ in range(200):
        values = {"p_s": 20e6, "p_t": 0.0, "p_a": rng.uniform(2e6, 18e6), "p_b": rng.uniform(2e6, 18e6),
                  "stroke": 0.6, "stroke_margin": 1e-3, "area_a": 5e-3, "area_b": 3e-3, "dead_volume_a": 1e-3,
                  "dead_volume_b": 1e-3, "friction_smoothing": 5e-4, "sample_time": 1e-3, "primed": 1.0,
                  "f_pr_previous": rng.uniform(-1e4, 1e4), "derivative_filter": 0.95,
                  "df_pr_previous": rng.uniform(-1e3, 1e3), "force_gain": 2e-8, "velocity_gain": 5e-3,
                  "pressure_margin": 2e5, "friction": [100.0, 100.0, 50.0, 50.0], "cylinder": [1e-9, 5e-3, 3e-3],
                  "valve_coefficients": rng.uniform(0.5e-7, 1.5e-7, 4)}  # fmt: skip
        args = [values[k] for k in sym] + [rng.uniform(0.05, 0.55), rng.uniform(-0.02, 0.02),
                                           rng.uniform(-0.02, 0.02), rng.uniform(-2e4, 2e4)]  # fmt: skip
        s_v, reference, u = (np.array(v).ravel() for v in check(*args))
        if abs(u[0]) >= 1:
            continue
        signs.add(np.sign(u[0]))
        assert s_v == pytest.approx(reference, rel=1e-12, abs=1e-12 * np.abs(reference).max())
        # exactly two elements act for a given direction of the spool (P-II eq. 20)
        assert np.count_nonzero(s_v) <= 2
    assert signs == {-1.0, 1.0}


def test_theta_v_parameters_are_a_group_with_positive_bounds():
    from conftest import VARIANTS

    from vdc_compose.variant import load_variant

    actuator = load_variant(VARIANTS / "hiab033_arm.yaml").actuators[1]
    params = {p.name: p for p in hydraulic_cylinder.parameters(actuator.cylinder, actuator.valve,
                                                                  actuator.control, 1e-3, 8.0)}  # fmt: skip
    c = actuator.valve.coefficient
    assert params["valve_coefficients"].default == (c,) * 4
    assert params["valve_coefficients_adapt"].default == (0.0,)  # off unless the variant turns it on
    assert params["valve_coefficients_lower"].default == pytest.approx((0.5 * c,) * 4)
    assert params["valve_coefficients_upper"].default == pytest.approx((1.5 * c,) * 4)
    assert params["valve_coefficients_lower"].requires == params["valve_coefficients"].requires == "> 0"
    assert params["valve_coefficients_rate_dt"].default == pytest.approx((1e-2 * (0.5 * c) ** 2 * 1e-3,) * 4)
