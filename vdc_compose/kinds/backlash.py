"""The adaptive smooth backlash inverse of a geared actuator (P-II section 5, P-IV sec. 4.5).

Its schema model (an actuator's ``backlash:``) and the required joint velocity through it,
``qdot_r`` of P-II eq. 62 with the adaptation of eq. 57, which the joint-space reference law
uses for a joint whose actuator declares one.
"""

from __future__ import annotations

import casadi as ca
from pydantic import Field, model_validator

from vdc_compose.kinds import adaptation
from vdc_compose.kinds.model import (
    NONNEGATIVE,
    POSITIVE,
    SWITCH,
    Kernel,
    ModelBuilder,
    OutputCopy,
    Param,
    Ref,
    Signal,
    StateCommit,
    StateVar,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
)
from vdc_compose.kinds.rigid_link import REFERENCES
from vdc_compose.variant.schema import Adaptation, Model, NonNegative, Positive, Real


class BacklashInverse(Model):
    """Adaptive smooth backlash inverse of a geared actuator (P-II section 5).

    ``v_bc = Y_bc(udot_tr) theta_bc``, ``theta_bc = [1/m, c_r, c_l]`` (P-II eq. 55), and the
    required joint velocity of P-II eq. 62 with the smooth switches of eqs. 52 and 54.
    """

    inverse_slope: Positive = Field(1.0, description="1/m, initial estimate [1]")
    right_offset: Real = Field(0.0, description="c_r, initial estimate [rad]")
    left_offset: Real = Field(0.0, description="c_l, initial estimate [rad]")
    lower: tuple[Real, Real, Real] = Field((0.9, 0.0, -0.01), description="bounds of [1/m, c_r, c_l]")
    upper: tuple[Real, Real, Real] = Field((1.1, 0.01, 0.0), description="bounds of [1/m, c_r, c_l]")
    switch_width: Positive = Field(0.005, description="c of eta_c(x) = (tanh((x - x_o)/c) + 1)/2 [rad/s]")
    switch_offset: NonNegative = Field(0.0005, description="x_o of eta_c [rad/s]")
    selective_gain: Positive = Field(1000.0, description="c_s of eta_s(x) = 1 - tanh(c_s |x|) [1/rad]")
    jump_gain: Positive = Field(0.05, description="c_k, boundary gain of the jump between c_l and c_r [rad/s]")
    adaptation: Adaptation = Adaptation(enabled=True)

    @model_validator(mode="after")
    def _bounds(self) -> BacklashInverse:
        for i, name in enumerate(("1/m", "c_r", "c_l")):
            if not self.lower[i] < self.upper[i]:
                raise ValueError(f"backlash bounds inverted for {name}: lower {self.lower[i]} >= upper {self.upper[i]}")
        initial = (self.inverse_slope, self.right_offset, self.left_offset)
        for i, name in enumerate(("1/m", "c_r", "c_l")):
            if not self.lower[i] <= initial[i] <= self.upper[i]:
                raise ValueError(f"initial {name} = {initial[i]} lies outside its bounds "
                                 f"[{self.lower[i]}, {self.upper[i]}]")  # fmt: skip
        return self


def _eta_c(x, width, offset):
    """Smooth step (P-II eq. 52)."""
    return (ca.tanh((x - offset) / width) + 1) / 2


def _eta_s(x, gain):
    """Smooth selector, 1 at x = 0 (P-II eq. 54)."""
    return 1 - ca.tanh(gain * ca.fabs(x))


def backlash_inverse(u_tr, du_tr, theta, width, offset):
    """``v_bc = Y_bc(udot_tr) theta_bc`` and ``Y_bc`` (P-II eq. 55)."""
    y_bc = ca.horzcat(u_tr, _eta_c(du_tr, width, offset), _eta_c(-du_tr, width, offset))
    return y_bc @ theta, y_bc


def add_backlash(model: ModelBuilder, joint: str, spec, prefix: str, dt: float) -> None:
    """Required velocity through the adaptive backlash inverse (P-II eqs. 55-62)."""
    group = f"backlash_{joint}"
    nominal = (spec.inverse_slope, spec.right_offset, spec.left_offset)
    half = [(u - lo) / 2 for lo, u in zip(spec.lower, spec.upper)]
    model.params += [
        Param(group, nominal, "1, rad, rad", f"backlash inverse [1/m, c_r, c_l] of joint {joint}"),
        Param(f"{group}_adapt", (1.0 if spec.adaptation.enabled else 0.0,), "1", "1 = adapt theta_bc", requires=SWITCH),
        Param(f"{group}_rate_dt", tuple(spec.adaptation.rate * w * w * dt for w in half), "SI",
              "adaptation gain rho_i times the sample time, per element", requires=NONNEGATIVE),
        Param(f"{group}_lower", tuple(spec.lower), "1, rad, rad", "projection lower bounds"),
        Param(f"{group}_upper", tuple(spec.upper), "1, rad, rad", "projection upper bounds"),
        Param(f"{group}_switch", (spec.switch_width, spec.switch_offset, spec.selective_gain, spec.jump_gain),
              "rad/s, rad/s, 1/rad, rad/s", "c_eta_c, x_o, c_eta_s, c_k (P-II eqs. 52, 54, 60)",
              requires=(POSITIVE, NONNEGATIVE, POSITIVE, NONNEGATIVE)),  # c_k = 0: no jump (baseline)
    ]  # fmt: skip
    model.state.append(StateVar(f"{group}_hat", 3, group, f"adapted backlash inverse of joint {joint}"))
    q, dq = ca.SX.sym("q"), ca.SX.sym("dq")
    u_tr, du_tr, ddu_tr = ca.SX.sym("q_d"), ca.SX.sym("dq_d"), ca.SX.sym("ddq_d")
    lam, theta = ca.SX.sym("lambda"), ca.SX.sym("theta", 3)
    switch = ca.SX.sym("switch", 4)
    adapt, rate_dt = ca.SX.sym("adapt"), ca.SX.sym("rate_dt", 3)
    lower, upper = ca.SX.sym("lower", 3), ca.SX.sym("upper", 3)
    width, offset, selective, jump = switch[0], switch[1], switch[2], switch[3]
    v_bc, y_bc = backlash_inverse(u_tr, du_tr, theta, width, offset)
    on_line = v_bc - u_tr * theta[0]
    theta_bv = ca.vertcat(
        theta[0] * _eta_s(on_line - theta[1], selective),
        theta[0] * _eta_s(on_line - theta[2], selective),
        _eta_s(on_line - theta[2], selective),
        _eta_s(on_line - theta[1], selective),
    )  # eq. 61
    y_bv = ca.horzcat(
        du_tr * _eta_c(du_tr, width, offset),
        du_tr * _eta_c(-du_tr, width, offset),
        jump * _eta_c(du_tr, width, offset),
        -jump * _eta_c(-du_tr, width, offset),
    )  # eq. 60
    dq_r = y_bv @ theta_bv + lam * (v_bc - q)  # P-II eq. 62
    ddq_r = ca.jtimes(dq_r, ca.vertcat(q, u_tr, du_tr), ca.vertcat(dq, du_tr, ddu_tr))
    s_bc = y_bc.T @ (du_tr - dq)  # P-II eq. 57
    theta_next = ca.if_else(adapt > 0.5, adaptation.clamp(theta + rate_dt * s_bc, lower, upper), theta)
    names = ["q", "dq", "q_d", "dq_d", "ddq_d", "lambda", "theta", "switch", "adapt", "rate_dt", "lower", "upper"]
    function = kernel_function(f"{prefix}_{REFERENCES}_{joint}_backlash",
                               [q, dq, u_tr, du_tr, ddu_tr, lam, theta, switch, adapt, rate_dt, lower, upper],
                               [dq_r, ddq_r, theta_next, v_bc], names,
                               ["dq_r", "ddq_r", "theta_next", "v_bc"])  # fmt: skip
    args = (
        ref_signal("sensor", f"q.{joint}"), ref_signal("sensor", f"dq.{joint}"),
        ref_signal("reference", f"q_d.{joint}"), ref_signal("reference", f"dq_d.{joint}"),
        ref_signal("reference", f"ddq_d.{joint}"), ref_param(REFERENCES, f"lambda_{joint}"),
        Ref("adaptive", REFERENCES, group, 3), ref_param(REFERENCES, f"{group}_switch", 4),
        ref_param(REFERENCES, f"{group}_adapt"), ref_param(REFERENCES, f"{group}_rate_dt", 3),
        ref_param(REFERENCES, f"{group}_lower", 3), ref_param(REFERENCES, f"{group}_upper", 3),
    )  # fmt: skip
    results = (ref_buffer(REFERENCES, f"dq_r_{joint}"), ref_buffer(REFERENCES, f"ddq_r_{joint}"),
               ref_buffer(REFERENCES, f"{group}_next", 3), ref_buffer(REFERENCES, f"{group}_v_bc"))  # fmt: skip
    model.kernels.append(Kernel("reference", function, args, results))
    model.commits.append(StateCommit(Ref("state", REFERENCES, f"{group}_hat", 3),
                                     ref_buffer(REFERENCES, f"{group}_next", 3)))  # fmt: skip
    for i, name in enumerate(("inverse_slope", "right_offset", "left_offset")):
        model.outputs.append(OutputCopy(Signal(f"theta_hat.{group}.{name}", "1" if i == 0 else "rad",
                                               f"adapted backlash {name} of joint {joint}"),
                                        ref_buffer(REFERENCES, f"{group}_next", 3), i))  # fmt: skip


def projection_identities(ctx, model) -> list:
    """The prover's identity for the projection of each backlash inverse's adaptation in ``model``."""
    found = []
    for kernel in model.kernels:
        name = kernel.function.name()
        if name.endswith("_backlash"):
            group = "backlash_" + name[: -len("_backlash")].rsplit(f"{REFERENCES}_", 1)[1]
            aliases = {
                "theta": group,
                "lower": f"{group}_lower",
                "upper": f"{group}_upper",
                "switch": f"{group}_switch",
                "lambda": f"lambda_{group[len('backlash_') :]}",
            }
            found.append(ctx.projection_identity_of(kernel.function, model.name, group, "theta_next",
                                                    "lower", "upper", aliases))  # fmt: skip
    return found
