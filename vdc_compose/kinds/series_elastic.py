"""Hydraulic series elastic actuator (HSEA): cylinder -> piston -> spring -> load (P-V, P-VI).

The load is an ordinary rigid link on a prismatic joint (rigid_link.py); this module adds
what is particular to the HSEA, following the decomposition of P-VI section III (object +
open chain, Fig. 2):

* the spring with a pretension zone (P-VI eqs. 33-34), whose force estimates the contact
  force from the measured compression ``x_sp`` (positive when compressed, pushing the load
  in +x and the piston in -x); piston position ``x_c = offset + x_l + x_sp`` (P-VI eq. 9);
* the impedance law in required-velocity form, the load joint's reference law
  (P-VI eq. 37): ``xdot_lr = xdot_dl + D_x (x_dl - x_l) + D_d (f_d - f_e)``;
* the actuator's ``control`` kernel: the spring maps the load joint's required force
  ``f_sr = tau_r`` to the piston's required velocity
  ``xdot_cr = xdot_lr + (fdot_sr + lambda_s (f_sr - f_s)) / k(x_sp)``, the piston body
  (mass m_p) adds ``F*_r = m_p xddot_cr + K_p (xdot_cr - xdot_c)`` (P-VI eqs. 27, 30, 32),
  and the existing cylinder law and valve inverse of hydraulic_cylinder.py do the rest;
* the environment cut {G} at the load (P-VI eqs. 12, 25, 40-41), with
  ``^G F_r = z f_d``: a boundary of the SOG, free space or a passive contact;
* the P-V linear full-state feedback + position-based impedance controller (eqs. 13,
  17-23) as a second controller kind, without a stability certificate.

Accompanying function of the spring: ``nu_s = (f_sr - f_s)^2 / (2 k(x_sp))``. With the
required velocity above, ``fdot_sr - fdot_s = k [(xdot_cr - xdot_c) - (xdot_lr - xdot_l)]
- lambda_s (f_sr - f_s)``, so ``nudot_s = -(lambda_s / k) e_s^2 + (xdot_cr - xdot_c) e_s -
port[load]`` up to the term of the changing stiffness (listed as an assumption).
"""

from __future__ import annotations

from typing import Annotated, Literal

import casadi as ca
from pydantic import Field, model_validator

from vdc_compose.kinds import cylinder_actuator, hydraulic_cylinder
from vdc_compose.kinds.cylinder_actuator import (
    CylinderActuatorBase,
    _adapt_kernel,
    adapted_commits,
    adapted_outputs,
    adapted_states,
)
from vdc_compose.kinds.model import (
    NONNEGATIVE,
    POSITIVE,
    Kernel,
    ModelBuilder,
    OutputCopy,
    Param,
    Ref,
    Signal,
    StateCommit,
    StateVar,
    StatusFlag,
    SubsystemModel,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
    ref_state,
)
from vdc_compose.kinds.protocol import BuildContext, ExtraNode, Kind
from vdc_compose.kinds.rigid_link import REFERENCES, Link
from vdc_compose.variant.plausible import GRAMS, N_PER_MM, PlausibleRange
from vdc_compose.variant.schema import Flag, HydraulicControl, Model, NonNegative, Positive, Real


class SeriesSpring(Model):
    """Spring of a hydraulic series elastic actuator with a pretension zone (P-VI eqs. 33-34):
    slope ``k_inner`` for ``|x_sp| <= pretension``, ``k_outer`` beyond, continuous force,
    smooth switches ``eta(x) = (tanh((x - x_o)/c) + 1)/2``."""

    k_inner: Annotated[Positive, PlausibleRange(1.0e4, 1.0e10, "N/m", (N_PER_MM,))] = Field(
        1.0e6, description="stiffness inside the pretension zone (1000 N/mm, P-VI) [N/m]"
    )
    k_outer: Annotated[Positive, PlausibleRange(1.0e4, 1.0e10, "N/m", (N_PER_MM,))] = Field(
        5.0e5, description="stiffness beyond the pretension zone (500 N/mm, P-VI) [N/m]"
    )
    pretension: Positive = Field(
        0.005, description="half-width x_pr of the pretension zone [m] (not printed in P-V/P-VI; our choice)"
    )
    switch_width: Positive = Field(2.0e-4, description="c_eta of the smooth switch (P-VI eq. 34) [m]")
    switch_offset: NonNegative = Field(0.0, description="x_o of the smooth switch (P-VI eq. 34) [m]")
    range: Positive = Field(0.015, description="measuring range of the compression sensor (MTS, P-VI) [m]")

    @model_validator(mode="after")
    def _zone(self) -> SeriesSpring:
        if not self.pretension < self.range:
            raise ValueError(f"pretension zone inverted: pretension ({self.pretension} m) must lie inside the "
                             f"compression range ({self.range} m)")  # fmt: skip
        if not self.switch_width < self.pretension:
            raise ValueError(f"switch_width ({self.switch_width} m) must be narrower than the pretension zone "
                             f"({self.pretension} m)")  # fmt: skip
        return self


class Impedance(Model):
    """Target impedance in required-velocity form (P-VI eq. 37):
    ``xdot_r = xdot_dl + D_x (x_dl - x_l) + D_d (f_d - f_e)``, ``D_d = 1/K_d``, ``D_x = K_x/K_d``
    (eqs. 38-39). P-VI prints D_x = 5e-5 and D_d = 1.75; by units (D_x [1/s] multiplies a
    position error, D_d [m/(N s)] a force error) and by eqs. 38-39 they are swapped: a 1 kN
    force error times 1.75 m/(N s) would ask for 1750 m/s. Defaults: D_x = 1.75, D_d = 5e-5."""

    stiffness_gain: Positive = Field(1.75, description="D_x = K_x / K_d [1/s]")
    force_gain: NonNegative = Field(5.0e-5, description="D_d = 1 / K_d [m/(N s)]; 0 = no impedance")
    desired_force: Real = Field(0.0, description="f_d, force the load should exert on the environment [N]")


class SeriesElasticControl(HydraulicControl):
    """Inner VDC loop of the HSEA: the cylinder law (P-II eq. 38) plus the spring and piston."""

    spring_gain: Positive = Field(
        30.0, description="lambda_s of xdot_cr = xdot_lr + (fdot_sr + lambda_s (f_sr - f_s)) / k(x_sp) [1/s]"
    )
    piston_velocity_gain: Positive = Field(200.0, description="K_p of the piston body's required force [N s/m]")


class LinearHseaControl(Model):
    """P-V linear full-state feedback (eq. 13) with the position-based impedance controller
    (eqs. 17-23): ``u = K1 (x_ref - x_l) + K2 (x_ref - x_c) - K3 xdot_l - K4 xdot_c - K5 p_l``,
    ``x_ref = x_r - x_e``, ``M_d xddot_e + B_d xdot_e + K_d x_e = f_e - f_r``."""

    position_gain_load: NonNegative = Field(4.0, description="K1 on the load position error [1/m]")
    position_gain_cylinder: NonNegative = Field(
        3.0, description="K2 on the cylinder position error [1/m] (6 oscillates near the retracted end)"
    )
    velocity_gain_load: NonNegative = Field(0.0, description="K3 on the load velocity [s/m]")
    velocity_gain_cylinder: NonNegative = Field(0.05, description="K4 on the cylinder velocity [s/m]")
    pressure_gain: NonNegative = Field(1.0e-8, description="K5 on the load pressure p_l [1/Pa]")
    contact_stiffness: Positive = Field(5.0e5, description="K_d of eq. 20 (the spring stiffness, P-V) [N/m]")
    contact_frequency_hz: Positive = Field(7.95, description="omega_n / 2 pi of eq. 21 (P-V: 7.95 Hz) [Hz]")
    contact_damping: Positive = Field(1.0, description="zeta of eq. 22 [1]")
    desired_force: Real = Field(0.0, description="f_r of eq. 19 (P-V: 0) [N]")
    impedance: Flag = Field(True, description="position-based impedance outer loop on (x_e = 0 when off)")


class SeriesElasticActuator(CylinderActuatorBase):
    """Hydraulic series elastic actuator (P-V, P-VI): cylinder -> piston (mass) -> spring with
    a pretension zone -> load on a prismatic joint; piston position ``x_c = offset + q + x_sp``.
    Sensors: the load joint ``q``, ``dq``, spring compression ``x_sp.<name>``, ``dx_sp.<name>``."""

    kind: Literal["series_elastic_cylinder"]
    offset: Real = Field(0.0, description="piston position x_c at load coordinate 0 and no compression [m]")
    piston_mass: Annotated[Positive, PlausibleRange(0.1, 5_000.0, "kg", (GRAMS,))] = Field(
        2.0, description="moving piston + rod mass (P-V Table 1: 2 kg) [kg]"
    )
    spring: SeriesSpring = SeriesSpring()
    control: SeriesElasticControl
    impedance: Impedance = Impedance()
    environment: Literal["free_space", "passive_contact"] = Field(
        "passive_contact", description="the load's environment cut: free_space (^G F = 0) or passive_contact "
        "(a boundary taken as an assumption in the certificate)"
    )
    linear: LinearHseaControl = LinearHseaControl()


SPRING_NAMES = ("k_inner", "k_outer", "pretension", "switch_width", "switch_offset")
ASSUMPTION_CONTACT = (
    "Contact with a passive environment (P-VI section V): at the load's environment cut the VPF "
    "p[G] = (xdot_lr - xdot_l)(f_d - f_e) is not zero in contact; the environment (a spring-damper, "
    "pure damping and stiffness as P-VI assumes for eq. 36) is taken to be passive, so its driven-side "
    "term closes the cut. Not proven here: an assumption of the certificate"
)
ASSUMPTION_SPRING = (
    "Series spring with a pretension zone: nu_s = (f_sr - f_s)^2 / (2 k(x_sp)); the term "
    "-(dk/dx_sp) xdot_sp (f_sr - f_s)^2 / (2 k^2) of the changing stiffness is neglected (it is zero "
    "outside the smooth switches of P-VI eq. 34 at |x_sp| = x_pr); fdot_sr and xddot_cr are filtered "
    "numerical derivatives, taken as the time derivatives"
)


def environment_name(load: str) -> str:
    """Name of the environment node at a series elastic actuator's load."""
    return f"{load}_environment"


# -- spring model (P-VI eqs. 33-34) ------------------------------------------------------


def _eta(x, width, offset):
    """Smooth switch of P-VI eq. 34."""
    return (ca.tanh((x - offset) / width) + 1) / 2


def spring_force(x_sp, spring) -> ca.SX:
    """Force of the spring at compression ``x_sp`` (P-VI eq. 33, read as continuous piecewise
    linear: slope k1 for |x| <= x_pr, k2 beyond, odd in x); ``spring`` = [k1, k2, x_pr, c, x_o]."""
    k1, k2, x_pr, width, offset = (spring[i] for i in range(5))

    def branch(x):  # one direction, x >= 0
        inner = _eta(x_pr - x, width, offset) * k1 * x
        outer = _eta(x - x_pr, width, offset) * (k1 * x_pr + k2 * (x - x_pr))
        return inner + outer

    return _eta(x_sp, width, offset) * branch(x_sp) - _eta(-x_sp, width, offset) * branch(-x_sp)


def spring_stiffness(x_sp, spring) -> ca.SX:
    """``k(x_sp) = d f_s / d x_sp`` of the smooth model, by CasADi."""
    x = ca.SX.sym("x")
    return ca.substitute(ca.jacobian(spring_force(x, spring), x), x, x_sp)


# Physical range of the spring sensors: the compression sensor's measuring range with a
# margin of half of it, and a compression rate no spring of this class reaches.
SPRING_RATE_LIMIT = 10.0  # m/s


def compression_range(spring: SeriesSpring) -> tuple[float, float]:
    return (-1.5 * spring.range, 1.5 * spring.range)


# k1, k2, x_pr, c_eta > 0 and x_o >= 0, as the schema (SeriesSpring) requires.
SPRING = (POSITIVE, POSITIVE, POSITIVE, POSITIVE, NONNEGATIVE)


def spring_values(spring: SeriesSpring) -> tuple[float, ...]:
    return (spring.k_inner, spring.k_outer, spring.pretension, spring.switch_width, spring.switch_offset)


# -- the impedance law: the load joint's required velocity (P-VI eq. 37) -----------------


def impedance_reference(link: Link, actuator: SeriesElasticActuator, prefix: str) -> SubsystemModel:
    """Reference law of the load joint: ``xdot_lr`` of P-VI eq. 37 and its time derivative (the
    part of the reference subsystem this actuator contributes; the reference law merges it)."""
    joint, spec = link.joint.name, actuator.impedance
    model = ModelBuilder(REFERENCES, "joint_reference")
    model.references += [
        Signal(f"q_d.{joint}", "m", f"desired load position x_dl of joint {joint}"),
        Signal(f"dq_d.{joint}", "m/s", f"desired load velocity of joint {joint}"),
        Signal(f"ddq_d.{joint}", "m/s^2", f"desired load acceleration of joint {joint}"),
    ]
    model.params += [
        Param(f"lambda_{joint}", (spec.stiffness_gain,), "1/s", f"D_x of joint {joint} (P-VI eq. 37)",
              condition=f"D_x of {joint} > 0",
              requires=POSITIVE),
        Param(f"impedance_{joint}", (spec.force_gain,), "m/(N s)", f"D_d of joint {joint} (P-VI eq. 37); 0 = "
              "position control", requires=NONNEGATIVE,
              condition=f"D_d of {joint} >= 0"),
    ]  # fmt: skip
    q, dq, x_sp, dx_sp = ca.SX.sym("q"), ca.SX.sym("dq"), ca.SX.sym("x_sp"), ca.SX.sym("dx_sp")
    q_d, dq_d, ddq_d = ca.SX.sym("q_d"), ca.SX.sym("dq_d"), ca.SX.sym("ddq_d")
    d_x, d_d = ca.SX.sym("lambda"), ca.SX.sym("impedance")
    f_d, spring = ca.SX.sym("desired_force"), ca.SX.sym("spring", 5)
    f_e = spring_force(x_sp, spring)  # contact force estimated from the compression (P-VI eq. 33)
    dq_r = dq_d + d_x * (q_d - q) + d_d * (f_d - f_e)  # P-VI eq. 37
    ddq_r = ddq_d + d_x * (dq_d - dq) - d_d * spring_stiffness(x_sp, spring) * dx_sp
    names = ["q", "dq", "q_d", "dq_d", "ddq_d", "x_sp", "dx_sp", "lambda", "impedance", "desired_force", "spring"]
    function = kernel_function(f"{prefix}_{REFERENCES}_{joint}_impedance",
                               [q, dq, q_d, dq_d, ddq_d, x_sp, dx_sp, d_x, d_d, f_d, spring],
                               [dq_r, ddq_r, f_e], names, ["dq_r", "ddq_r", "f_e"])  # fmt: skip
    environment = environment_name(link.name)
    args = (
        ref_signal("sensor", f"q.{joint}"), ref_signal("sensor", f"dq.{joint}"),
        ref_signal("reference", f"q_d.{joint}"), ref_signal("reference", f"dq_d.{joint}"),
        ref_signal("reference", f"ddq_d.{joint}"), ref_signal("sensor", f"x_sp.{actuator.name}"),
        ref_signal("sensor", f"dx_sp.{actuator.name}"), ref_param(REFERENCES, f"lambda_{joint}"),
        ref_param(REFERENCES, f"impedance_{joint}"), ref_param(environment, "desired_force"),
        ref_param(actuator.name, "spring", 5),
    )  # fmt: skip
    results = (ref_buffer(REFERENCES, f"dq_r_{joint}"), ref_buffer(REFERENCES, f"ddq_r_{joint}"),
               ref_buffer(REFERENCES, f"f_e_{joint}"))  # fmt: skip
    model.kernels.append(Kernel("reference", function, args, results))
    model.outputs.append(OutputCopy(Signal(f"f_e.{joint}", "N", f"contact force of joint {joint} estimated "
                                           "from the spring compression (P-VI eq. 33)"),
                                    ref_buffer(REFERENCES, f"f_e_{joint}")))  # fmt: skip
    return model.freeze()


# -- the environment cut {G} at the load ------------------------------------------------


def build_environment(actuator: SeriesElasticActuator, link: Link, prefix: str) -> SubsystemModel:
    """``^G F_r = z f_d`` in contact, 0 in free space; {G} at the load frame (``^O U_G = I``)."""
    name = environment_name(link.name)
    model = ModelBuilder(name, "environment")  # its ledger's and manifest's kind: the cut's role
    model.params.append(Param("desired_force", (actuator.impedance.desired_force,), "N",
                              "f_d: force the load should exert on the environment (P-VI eq. 35)"))  # fmt: skip
    f_d = ca.SX.sym("desired_force")
    z = ca.DM([1, 0, 0, 0, 0, 0])
    force = z * f_d if actuator.environment == "passive_contact" else ca.SX.zeros(6)  # P-VI eq. 41
    function = kernel_function(f"{prefix}_{name}_backward", [f_d], [force, force], ["desired_force"],
                               ["F_r", "to_parent"])  # fmt: skip
    model.kernels.append(Kernel("backward", function, (ref_param(name, "desired_force"),),
                                (ref_buffer(name, "F_r", 6), ref_buffer(name, "to_parent", 6))))  # fmt: skip
    return model.freeze()


# -- the actuator: spring, piston body, cylinder (VDC inner loop) ----------------------


def build(actuator: SeriesElasticActuator, link: Link, prefix: str, dt: float, filter_hz: float) -> SubsystemModel:
    name, joint = actuator.name, actuator.joint
    model = ModelBuilder(name, actuator.kind)
    control = actuator.control
    model.params += [
        Param("offset", (actuator.offset,), "m", "piston position at load coordinate 0 and no compression"),
        Param("spring", spring_values(actuator.spring), "N/m, N/m, m, m, m",
              "spring [k1, k2, x_pr, c_eta, x_o] (P-VI eqs. 33-34)", requires=SPRING),
        Param("stiffness_floor", (0.5 * min(actuator.spring.k_inner, actuator.spring.k_outer),), "N/m",
              "smallest spring stiffness used in the spring's required velocity", requires=POSITIVE),
        Param("spring_gain", (control.spring_gain,), "1/s", "lambda_s on the spring force error", requires=POSITIVE,
              condition="lambda_s > 0"),
        Param("piston_mass", (actuator.piston_mass,), "kg", "piston + rod mass m_p", requires=POSITIVE),
        Param("piston_velocity_gain", (control.piston_velocity_gain,), "N s/m", "K_p of the piston body",
              condition="K_p > 0",
              requires=POSITIVE),
        Param("leakage", (actuator.cylinder.leakage,), "m^5/(N s)", "internal leakage c_l compensated in u_fd",
              requires=NONNEGATIVE),
        *hydraulic_cylinder.parameters(actuator.cylinder, actuator.valve, control, dt, filter_hz),
    ]  # fmt: skip
    model.state += [
        *adapted_states(),
        StateVar("f_pr_previous", 1, None, "required piston force of the previous step"),
        StateVar("df_pr_previous", 1, None, "filtered derivative of the required piston force"),
        StateVar("f_sr_previous", 1, None, "required spring force of the previous step"),
        StateVar("df_sr_previous", 1, None, "filtered derivative of the required spring force"),
        StateVar("dx_cr_previous", 1, None, "required piston velocity of the previous step"),
        StateVar("ddx_cr_previous", 1, None, "filtered derivative of the required piston velocity"),
    ]
    model.sensors += [
        Signal(f"x_sp.{name}", "m", f"spring compression of {name} (positive: compressed, load pushed +x)",
               compression_range(actuator.spring)),
        Signal(f"dx_sp.{name}", "m/s", f"spring compression rate of {name}", (-SPRING_RATE_LIMIT, SPRING_RATE_LIMIT)),
        Signal(f"p_a.{name}", "Pa", f"chamber A pressure of {name}"),
        Signal(f"p_b.{name}", "Pa", f"chamber B pressure of {name}"),
    ]
    sym: dict[str, ca.SX] = {}
    args: list[tuple[str, Ref]] = []

    def arg(key: str, ref: Ref) -> None:
        sym[key] = ca.SX.sym(key, ref.size)
        args.append((key, ref))

    arg("q", ref_signal("sensor", f"q.{joint}"))
    arg("dq", ref_signal("sensor", f"dq.{joint}"))
    arg("dq_r", ref_buffer(REFERENCES, f"dq_r_{joint}"))
    arg("tau_r", ref_buffer(link.name, "tau_r"))
    arg("x_sp", ref_signal("sensor", f"x_sp.{name}"))
    arg("dx_sp", ref_signal("sensor", f"dx_sp.{name}"))
    for key in ("p_a", "p_b"):
        arg(key, ref_signal("sensor", f"{key}.{name}"))
    arg("p_s", ref_signal("sensor", "p_s"))
    arg("p_t", ref_signal("sensor", "p_t"))
    arg("primed", Ref("state", "", "primed"))
    groups = {group: len(names) for group, names, _, _ in hydraulic_cylinder.ADAPTATION_GROUPS}
    for state in model.state:
        if state.name.endswith("_previous"):
            arg(state.name, ref_state(name, state.name))
    for param in model.params:
        source = "adaptive" if param.name in groups else "param"
        arg(param.name, Ref(source, name, param.name, param.size))

    out = control_law(sym)
    sizes = {"flags": 4, **{f"s_{group}": size for group, size in groups.items()}}
    results = [(key, ref_buffer(name, key, sizes.get(key, 1))) for key in out]
    function = kernel_function(f"{prefix}_{name}_control", [sym[k] for k, _ in args],
                               [out[k] for k, _ in results], [k for k, _ in args], [k for k, _ in results])
    model.kernels.append(Kernel("control", function, tuple(r for _, r in args), tuple(r for _, r in results)))
    model.kernels += [_adapt_kernel(name, group, size, prefix) for group, size in groups.items()]
    model.commits += [
        *adapted_commits(name),
        *[StateCommit(ref_state(name, f"{key}_previous"), ref_buffer(name, f"{key}_next"))
          for key in ("f_pr", "df_pr", "f_sr", "df_sr", "dx_cr", "ddx_cr")],
    ]  # fmt: skip
    model.flags += [StatusFlag(ref_buffer(name, "flags", 4), i, bit)
                    for i, bit in enumerate(hydraulic_cylinder.FLAG_NAMES)]  # fmt: skip
    model.outputs += [
        OutputCopy(Signal(f"u.{name}", "1", f"valve command of {name}, normalised to [-1, 1]"), ref_buffer(name, "u")),
        OutputCopy(Signal(f"f_pr.{name}", "N", f"required piston force of {name}"), ref_buffer(name, "f_pr")),
        OutputCopy(Signal(f"f_p.{name}", "N", f"measured piston force A_a p_a - A_b p_b of {name}"),
                   ref_buffer(name, "f_p")),
        OutputCopy(Signal(f"f_s.{name}", "N", f"spring force of {name} from its compression (P-VI eq. 33)"),
                   ref_buffer(name, "f_s")),
        OutputCopy(Signal(f"dx_cr.{name}", "m/s", f"required piston velocity of {name}"), ref_buffer(name, "dx_r")),
    ]  # fmt: skip
    model.outputs += adapted_outputs(name)
    return model.freeze()


def _filtered_derivative(value, previous, previous_rate, sym):
    """First-order filtered backward difference (as for fdot_pr, hydraulic_cylinder.py)."""
    raw = ca.if_else(sym["primed"] > 0.5, (value - previous) / sym["sample_time"], 0)
    alpha = sym["derivative_filter"]
    return alpha * previous_rate + (1 - alpha) * raw


def control_law(sym: dict[str, ca.SX]) -> dict[str, ca.SX]:
    """Spring -> piston -> cylinder: the required piston motion and force, then P-II eq. 38."""
    spring = sym["spring"]
    f_s = spring_force(sym["x_sp"], spring)  # P-VI eq. 33
    raw_stiffness = spring_stiffness(sym["x_sp"], spring)
    stiffness = ca.fmax(raw_stiffness, sym["stiffness_floor"])
    f_sr = sym["tau_r"]  # the spring delivers the load joint's required force (P-VI eqs. 25, 31)
    df_sr = _filtered_derivative(f_sr, sym["f_sr_previous"], sym["df_sr_previous"], sym)
    dx_c = sym["dq"] + sym["dx_sp"]  # P-VI eq. 9
    dx_cr = sym["dq_r"] + (df_sr + sym["spring_gain"] * (f_sr - f_s)) / stiffness
    ddx_cr = _filtered_derivative(dx_cr, sym["dx_cr_previous"], sym["ddx_cr_previous"], sym)
    piston_force = sym["piston_mass"] * ddx_cr + sym["piston_velocity_gain"] * (dx_cr - dx_c)  # P-VI eq. 27
    f_cr = piston_force + f_sr  # P-VI eqs. 30, 32: the piston's force pass with the spring as its child
    motion = hydraulic_cylinder.PistonMotion(
        x=sym["offset"] + sym["q"] + sym["x_sp"], dx=dx_c, dx_r=dx_cr, f_cr=f_cr,
        singular=raw_stiffness < sym["stiffness_floor"], leakage=sym["leakage"],
    )  # fmt: skip
    out = hydraulic_cylinder.control_law(motion, sym)
    out.update({"dx": dx_c, "f_s": f_s, "f_sr": f_sr, "f_sr_next": f_sr, "df_sr_next": df_sr,
                "dx_cr_next": dx_cr, "ddx_cr_next": ddx_cr})  # fmt: skip
    return out


# -- stability ledgers ------------------------------------------------------------------


def ledger(ctx, node):
    """``nudot <= -(lambda_s/k) e_s^2 - K_p e_v^2 - (k_f/k_x) e_f^2 - port[load]``.

    Identities: the spring's required velocity law, the spring delivering the load's
    required force, the piston velocity ``xdot_c = xdot_l + xdot_sp``, the piston's force
    pass (the spring acts on the piston with the opposite sign), the valve inverse and the
    projections of the adaptation groups.
    """
    from vdc_compose.proof_terms import Ledger, Term

    actuator: SeriesElasticActuator = node.model
    book = Ledger(actuator.name, actuator.kind)
    book.terms.append(Term("port", f"port_{actuator.joint}", -1))
    book.dissipation += [f"-(lambda_s/k) (f_sr - f_s)^2 - K_p (xdot_cr - xdot_c)^2 - (k_f/k_x) (f_pr - f_p)^2 "
                         f"at {actuator.name}"]  # fmt: skip
    book.assumptions.append(ASSUMPTION_SPRING)
    control = ctx.kernel(actuator.name, "control")
    book.identities += [
        _smooth_spring_law_identity(ctx, actuator, control),
        _spring_law_identity(ctx, actuator, control),
        _spring_port_identity(ctx, actuator, control),
        _piston_force_pass_identity(ctx, actuator, control),
        _valve_inverse_identity(ctx, actuator, control),
        *[ctx.projection_identity_of(ctx.kernel(actuator.name, f"adapt_{group}"), actuator.name, group,
                                     "theta_next", "lower", "upper",
                                     {"theta": group, "lower": f"{group}_lower", "upper": f"{group}_upper"})
          for group, _, _, _ in hydraulic_cylinder.ADAPTATION_GROUPS],
    ]  # fmt: skip
    # Spring stiffnesses, lambda_s, K_p, the stiffness floor, k_f, k_x, valve coefficients
    # > 0, D_d >= 0 (reference law) and the projection bounds: the parameters' requirements,
    # which init() checks too (the prover adds them).
    return book


def _sampler(ctx, actuator, free, extra=None):
    """Compressions inside the sensor range, forces of a few kN, small velocities."""
    r = actuator.spring.range
    overrides = {
        "x_sp": lambda rng, v: rng.uniform(-r, r, 1),
        "dx_sp": lambda rng, v: rng.uniform(-0.05, 0.05, 1),
        "q": lambda rng, v: rng.uniform(0.1, 0.3, 1),
        "tau_r": lambda rng, v: rng.uniform(-3e3, 3e3, 1),
        "f_pr_previous": lambda rng, v: rng.uniform(-3e3, 3e3, 1),
        "f_sr_previous": lambda rng, v: rng.uniform(-3e3, 3e3, 1),
        "df_pr_previous": lambda rng, v: rng.uniform(-1e3, 1e3, 1),
        "df_sr_previous": lambda rng, v: rng.uniform(-1e3, 1e3, 1),
        "dx_cr_previous": lambda rng, v: rng.uniform(-0.05, 0.05, 1),
        "ddx_cr_previous": lambda rng, v: rng.uniform(-0.5, 0.5, 1),
        **(extra or {}),
    }
    return ctx.sampler(free, actuator.name, overrides=overrides)


def _smooth_spring_law_identity(ctx, actuator, control):
    """``k(x_sp) (xdot_cr - xdot_lr) = fdot_sr + lambda_s (f_sr - f_s)`` for the smooth spring
    model itself (f_s of P-VI eqs. 33-34, k = d f_s / d x_sp): an exact identity."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    sym = symbols_for(control, actuator.name)
    out = call(control, sym)
    f_s = spring_force(sym["x_sp"], sym["spring"])
    stiffness = spring_stiffness(sym["x_sp"], sym["spring"])
    lhs = stiffness * (out["dx_r"] - sym["dq_r"])
    rhs = out["df_sr_next"] + sym["spring_gain"] * (out["f_sr"] - f_s)
    residual = ca.vertcat(lhs - rhs, out["f_s"] - f_s)
    magnitude = ca.vertcat(ca.fabs(lhs) + ca.fabs(rhs), ca.fabs(f_s) + 1)
    free = list(sym.values())
    fn = identity_function(f"{actuator.name}_smooth_spring_law", free, residual, magnitude)
    return Identity(f"{actuator.name}: spring required velocity k (xdot_cr - xdot_lr) = fdot_sr + lambda_s "
                    "(f_sr - f_s), f_s and k = df_s/dx of the smooth spring model (P-VI eqs. 33-34)", fn,
                    _sampler(ctx, actuator, free))  # fmt: skip


def _spring_law_identity(ctx, actuator, control):
    """``k(x_sp) (xdot_cr - xdot_lr) = fdot_sr + lambda_s (f_sr - f_s)``, f_s and k written anew."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    sym = symbols_for(control, actuator.name)
    out = call(control, sym)
    x = sym["x_sp"]
    k1, k2, x_pr = sym["spring"][0], sym["spring"][1], sym["spring"][2]
    # outside the switches the smooth model is the piecewise-linear spring of P-VI Fig. 3
    sharp = ca.if_else(ca.fabs(x) <= x_pr, k1 * x, ca.sign(x) * (k1 * x_pr + k2 * (ca.fabs(x) - x_pr)))
    stiffness = ca.if_else(ca.fabs(x) <= x_pr, k1, k2)
    far = ca.fabs(ca.fabs(x) - x_pr) > 20 * sym["spring"][3]
    lhs = stiffness * (out["dx_r"] - sym["dq_r"])
    rhs = out["df_sr_next"] + sym["spring_gain"] * (out["f_sr"] - sharp)
    residual = ca.vertcat(ca.if_else(far, lhs - rhs, 0), ca.if_else(far, out["f_s"] - sharp, 0))
    magnitude = ca.vertcat(ca.fabs(lhs) + ca.fabs(rhs), ca.fabs(sharp) + 1)
    free = list(sym.values())
    fn = identity_function(f"{actuator.name}_spring_law", free, residual, magnitude)
    return Identity(f"{actuator.name}: spring required velocity k (xdot_cr - xdot_lr) = fdot_sr + lambda_s "
                    "(f_sr - f_s), f_s of P-VI eq. 33 away from the switches", fn,
                    _sampler(ctx, actuator, free),
                    inexact="compares the smooth spring (tanh switches) with the piecewise-linear one, "
                            "equal away from the switches only to within the tanh saturation")  # fmt: skip


def _spring_port_identity(ctx, actuator, control):
    """The spring's load side is the load joint: ``(xdot_lr - xdot_l)(f_sr - f_s) = port[joint]``
    and its piston side moves with ``xdot_c = xdot_l + xdot_sp`` (P-VI eq. 9)."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    sym = symbols_for(control, actuator.name)
    out = call(control, sym)
    tau = ca.SX.sym(f"{actuator.name}.tau", 1)
    spring_power = (sym["dq_r"] - sym["dq"]) * (out["f_sr"] - tau)
    port = (sym["dq_r"] - sym["dq"]) * (sym["tau_r"] - tau)
    residual = ca.vertcat(spring_power - port, out["dx"] - (sym["dq"] + sym["dx_sp"]))
    magnitude = ca.vertcat(ca.fabs(spring_power) + ca.fabs(port), ca.fabs(out["dx"]) + 1e-3)
    free = [*sym.values(), tau]
    fn = identity_function(f"{actuator.name}_spring_port", free, residual, magnitude)
    sampler = _sampler(ctx, actuator, free, {"tau": lambda rng, v: rng.uniform(-3e3, 3e3, 1)})
    return Identity(f"{actuator.name}: spring transmission closes port[port_{actuator.joint}] = "
                    "(xdot_lr - xdot_l)(f_sr - f_s), xdot_c = xdot_l + xdot_sp", fn, sampler)  # fmt: skip


def _piston_force_pass_identity(ctx, actuator, control):
    """``f_pr - Y_f theta_f = f_sr + m_p xddot_cr + K_p (xdot_cr - xdot_c)``: the piston's force pass,
    the spring pulling back on the piston (P-VI eqs. 27, 30, 32)."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    sym = symbols_for(control, actuator.name)
    out = call(control, sym)
    friction = hydraulic_cylinder.friction_regressor(out["dx_r"], sym["friction_smoothing"]) @ sym["friction"]
    delivered = out["f_pr"] - friction
    expected = (sym["tau_r"] + sym["piston_mass"] * out["ddx_cr_next"]
                + sym["piston_velocity_gain"] * (out["dx_r"] - out["dx"]))  # fmt: skip
    free = list(sym.values())
    fn = identity_function(f"{actuator.name}_piston_force_pass", free, delivered - expected,
                           ca.fabs(delivered) + ca.fabs(expected))  # fmt: skip
    return Identity(f"{actuator.name}: piston force pass f_cr = f_sr + m_p xddot_cr + K_p (xdot_cr - xdot_c) "
                    "(spring force on the piston with opposite sign)", fn, _sampler(ctx, actuator, free))  # fmt: skip


def _valve_inverse_identity(ctx, actuator, control):
    """Unsaturated: the orifice model driven by u gives u_fd of P-II eq. 38 (with leakage)."""

    def uniform(scale):
        return lambda rng, v: rng.uniform(-scale, scale, 1)

    small = {key: (lambda rng, v, key=key: v[key] * 1e-3) for key in ("force_gain", "velocity_gain", "spring_gain")}
    small_states = {key: uniform(10.0) for key in ("tau_r", "f_pr_previous", "f_sr_previous", "df_pr_previous",
                                                   "df_sr_previous")}  # fmt: skip
    slow = {key: uniform(0.01) for key in ("dq", "dq_r", "dx_cr_previous", "ddx_cr_previous")}
    overrides = {**small, **small_states, **slow, "x_sp": uniform(1e-5), "dx_sp": uniform(1e-3)}
    return cylinder_actuator.valve_inverse_identity(
        ctx, actuator, control, lambda free: _sampler(ctx, actuator, free, overrides), piston_force=False,
        velocity=lambda sym, out: out["dx"])  # fmt: skip


def environment_ledger(ctx, node):
    """The environment is driven by the load at {G}: ``+p[G]``. Free space: ``^G F_r = ^G F = 0``
    (checked on the kernel); passive contact: an assumption of the certificate (issue 4)."""
    from vdc_compose.proof_terms import Identity, Ledger, Term, call, identity_function, symbols_for

    actuator: SeriesElasticActuator = node.model
    cut = ctx.driven_cut(node.name)
    book = Ledger(node.name, "environment")
    book.terms.append(Term("vpf", cut.name, +1))
    if actuator.environment == "passive_contact":
        book.boundary.append(f"{cut.name}: contact with a passive environment at {cut.frame} "
                             "(assumption, not proven)")  # fmt: skip
        book.assumptions.append(ASSUMPTION_CONTACT)
        return book
    backward = ctx.kernel(node.name, "backward")
    sym = symbols_for(backward, node.name)
    out = call(backward, sym)
    book.identities.append(Identity(
        f"{node.name}: environment cut {cut.frame} declared free space, ^G F_r = ^G F = 0",
        identity_function(f"{node.name}_free_space", list(sym.values()), out["F_r"], ca.DM.ones(6)),
        ctx.sampler(list(sym.values()), node.name), tolerance=0.0))  # fmt: skip
    book.boundary.append(f"{cut.name}: environment in free space: ^G F_r = ^G F = 0, p = 0")
    return book


def environment_cut_identity(ctx, cut):
    """At {G} (the load frame, ``^O U_G = I``): the environment's contribution to the load's force
    sum is its ``^G F_r``, so ``e_O^T (to_parent - F) = e_G^T (F_r - F) = p[G]``."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    backward = ctx.kernel(cut.driven, "backward")
    sym = symbols_for(backward, cut.driven)
    out = call(backward, sym)
    error = ca.SX.sym(f"{cut.driven}.velocity_error", 6)
    force = ca.SX.sym(f"{cut.driven}.F", 6)
    lhs = error.T @ (out["to_parent"] - force)
    p_cut = error.T @ (out["F_r"] - force)
    free = [*sym.values(), error, force]
    fn = identity_function(f"cut_{cut.name}", free, lhs - p_cut, ca.fabs(lhs) + ca.fabs(p_cut))
    return Identity(f"cut {cut.name}: e^T U_G (F_r - F) = p[{cut.name}] ({cut.frame} at the load frame)", fn,
                    ctx.sampler(free, cut.driven))  # fmt: skip


# -- the two kinds this module supplies -------------------------------------------------


def _extra_nodes(actuator: SeriesElasticActuator, load: Link) -> list[ExtraNode]:
    """The load's environment cut {G} (P-VI eq. 12)."""
    name = environment_name(load.name)
    return [ExtraNode(name, "hsea_environment", f"vcp_{name}", load.name, f"G_{load.name}")]


def _check(variant, k: int, actuator: SeriesElasticActuator, link: Link) -> None:
    cylinder_actuator.check_joint_type(variant, k, actuator, link, "prismatic")
    cylinder_actuator.check_direct_stroke(variant, k, actuator, link)
    cylinder_actuator.check_valve_capacity(variant, k, actuator, link, 1.0)


def _joint_reference(link: Link, actuator, ctx: BuildContext) -> SubsystemModel:
    """The load joint's reference is the impedance law (P-VI eq. 37)."""
    return impedance_reference(link, actuator, ctx.prefix)


def _build(actuator: SeriesElasticActuator, ctx: BuildContext) -> SubsystemModel:
    return build(actuator, ctx.sog.link_of_joint(actuator.joint), ctx.prefix, ctx.dt, ctx.filter_hz)


def _build_environment(actuator: SeriesElasticActuator, ctx: BuildContext) -> SubsystemModel:
    return build_environment(actuator, ctx.sog.link_of_joint(actuator.joint), ctx.prefix)


KIND = Kind(
    "series_elastic_cylinder", "actuator", "hydraulic series elastic actuator: cylinder, piston, spring with a "
    "pretension zone, load on a prismatic joint (P-V, P-VI), impedance reference",
    _build, ledger, schema=SeriesElasticActuator, tag="series_elastic_cylinder", label="actuator", check=_check,
    extra_nodes=_extra_nodes, joint_reference=_joint_reference, assumptions=cylinder_actuator.ASSUMPTIONS,
    shared_sensors=cylinder_actuator.SHARED_SIGNALS,
)  # fmt: skip
ENVIRONMENT_KIND = Kind(
    "hsea_environment", "environment", "environment cut {G} at a series elastic actuator's load: free space or "
    "passive contact", _build_environment, environment_ledger, label="environment",
    cut_identity=environment_cut_identity,
    pictures={"environment": ("#f4cccc", "octagon", False, "environment (contact cut)")},
)  # fmt: skip
