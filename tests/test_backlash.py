"""Adaptive backlash inverse (P-II section 5): sharp limit, reduction, derivative, bounds."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import VARIANTS

from vdc_compose.kinds.backlash import backlash_inverse
from vdc_compose.pipeline import derive_variant

BACKLASH = VARIANTS / "hiab033_backlash.yaml"


def discontinuous_inverse(u_tr, du_tr, inverse_slope, c_r, c_l):
    """P-II eq. 51."""
    if du_tr > 0:
        return u_tr * inverse_slope + c_r
    if du_tr < 0:
        return u_tr * inverse_slope + c_l
    return u_tr * inverse_slope


@pytest.mark.parametrize("trial", range(5))
def test_sharp_limit_matches_discontinuous_inverse(trial):
    rng = np.random.default_rng(trial)
    theta = np.array([rng.uniform(0.9, 1.1), rng.uniform(0, 0.01), rng.uniform(-0.01, 0)])
    u, du = ca.SX.sym("u"), ca.SX.sym("du")
    v, _ = backlash_inverse(u, du, ca.DM(theta), 1e-6, 1e-7)
    f = ca.Function("v", [u, du], [v])
    for _ in range(200):
        u_tr = rng.uniform(-0.5, 0.5)
        du_tr = rng.choice([-1, 1]) * rng.uniform(1e-3, 1.0)  # away from the switching point
        assert float(f(u_tr, du_tr)) == pytest.approx(discontinuous_inverse(u_tr, du_tr, *theta), abs=1e-12)


@pytest.fixture(scope="module")
def kernel():
    d = derive_variant(BACKLASH)
    model = d.subsystem("references")
    k = next(k for k in model.kernels if k.function.name().endswith("_slew_backlash"))
    defaults = {p.name: np.array(p.default) for p in model.params}
    return k.function, defaults


def evaluate(kernel, q, dq, q_d, dq_d, ddq_d, theta=None, adapt=0.0, jump=None):
    f, d = kernel
    theta = d["backlash_slew"] if theta is None else theta
    switch = d["backlash_slew_switch"].copy()
    if jump is not None:
        switch[3] = jump
    out = f(q, dq, q_d, dq_d, ddq_d, d["lambda_slew"], theta, switch, adapt,
            d["backlash_slew_rate_dt"], d["backlash_slew_lower"], d["backlash_slew_upper"])  # fmt: skip
    return [np.array(o).ravel() for o in out]


def test_no_backlash_reduces_to_the_joint_space_law(kernel):
    """With [1/m, c_r, c_l] = [1, 0, 0] and no jump gain, away from reversals:
    qdot_r = qdot_d + lambda (q_d - q). With the jump gain c_k of eq. 60, a gap below
    1/c_s reads as "on the other line", so c_k sign(qdot_d) is added (eqs. 60-61 as printed)."""
    rng = np.random.default_rng(3)
    lam = float(kernel[1]["lambda_slew"][0])
    c_k = float(kernel[1]["backlash_slew_switch"][3])
    for _ in range(50):
        q, q_d = rng.uniform(-1, 1, 2)
        dq_d = rng.choice([-1, 1]) * rng.uniform(0.05, 0.5)
        joint_space = dq_d + lam * (q_d - q)
        no_gap = np.array([1.0, 0.0, 0.0])
        assert evaluate(kernel, q, 0.0, q_d, dq_d, 0.0, no_gap, jump=0.0)[0][0] == pytest.approx(joint_space, rel=1e-6)
        with_jump = evaluate(kernel, q, 0.0, q_d, dq_d, 0.0, no_gap)[0][0]
        assert with_jump == pytest.approx(joint_space + c_k * np.sign(dq_d), rel=1e-6)


def test_required_acceleration_is_the_time_derivative(kernel):
    rng = np.random.default_rng(4)
    h = 1e-7
    for _ in range(20):
        q, dq, q_d = rng.uniform(-1, 1), rng.normal(0, 0.2), rng.uniform(-1, 1)
        dq_d, ddq_d = rng.normal(0, 0.2), rng.normal(0, 1)
        theta = np.array([1.02, 0.004, -0.003])
        analytic = evaluate(kernel, q, dq, q_d, dq_d, ddq_d, theta)[1][0]

        def dq_r(t, q=q, dq=dq, q_d=q_d, dq_d=dq_d, ddq_d=ddq_d, theta=theta):
            return evaluate(kernel, q + dq * t, dq, q_d + dq_d * t, dq_d + ddq_d * t, ddq_d, theta)[0][0]

        numeric = (dq_r(h) - dq_r(-h)) / (2 * h)
        assert analytic == pytest.approx(numeric, rel=1e-4, abs=1e-4)


def test_adaptation_never_leaves_its_bounds(composed_variants):
    from vdc_compose import Controller

    controller = Controller(composed_variants["hiab033_backlash"])
    rate = "references.backlash_slew_rate_dt"
    controller.set_param(rate, np.full(3, 10.0))  # aggressive on purpose
    controller.reset()
    lower = controller.get_param("references.backlash_slew_lower")
    upper = controller.get_param("references.backlash_slew_upper")
    rng = np.random.default_rng(5)
    seen = []
    for _ in range(500):
        sensors = {n: rng.uniform(1e6, 19e6) for n in controller.sensor_names}
        sensors.update({"p_s": 20e6, "p_t": 0.0, "q.slew": rng.uniform(-3, 3), "dq.slew": rng.normal(0, 1),
                        "q.lift": 0.3, "dq.lift": 0.0, "q.tilt": -1.0, "dq.tilt": 0.0})  # fmt: skip
        references = {n: 0.0 for n in controller.reference_names}
        references.update({"q_d.slew": rng.uniform(-3, 3), "dq_d.slew": rng.normal(0, 1), "q_d.lift": 0.3,
                           "q_d.tilt": -1.0, "ddq_d.slew": rng.normal(0, 3)})  # fmt: skip
        out = controller.step(sensors, references)
        names = ("inverse_slope", "right_offset", "left_offset")
        values = np.array([out[f"theta_hat.backlash_slew.{n}"] for n in names])
        assert np.all(values >= lower) and np.all(values <= upper)
        seen.append(values)
    seen = np.array(seen)
    assert np.ptp(seen, axis=0).min() > 0  # every element moved
    assert np.any(seen == lower) or np.any(seen == upper)  # and the bounds were reached
