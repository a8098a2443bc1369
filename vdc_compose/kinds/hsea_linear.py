"""The P-V linear controller of a series elastic actuator (``controller: linear``): one kernel,
no VDC plan and no stability certificate; apart from the VDC kinds of ``series_elastic.py``."""

from __future__ import annotations

import math

import casadi as ca

from vdc_compose.kinds import adaptation, cylinder_actuator
from vdc_compose.kinds.model import (
    NONNEGATIVE,
    POSITIVE,
    SWITCH,
    Kernel,
    ModelBuilder,
    OutputCopy,
    Param,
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
from vdc_compose.kinds.protocol import BuildContext, EntryError, Kind
from vdc_compose.kinds.rigid_link import Link
from vdc_compose.kinds.series_elastic import (
    SPRING,
    SPRING_RATE_LIMIT,
    SeriesElasticActuator,
    compression_range,
    spring_force,
    spring_values,
)

NO_CERTIFICATE = ("no stability certificate (linear P-V design): the linear full-state feedback of P-V "
                  "eq. 13 with the position-based impedance controller of eqs. 17-23 is tuned on a "
                  "linearised fifth-order model (P-V eqs. 1-12); it has no virtual-power-flow proof")  # fmt: skip


def build_linear(actuator: SeriesElasticActuator, link: Link, prefix: str, dt: float) -> SubsystemModel:
    """P-V eq. 13 with the PBIC of eqs. 17-23, in one kernel.

    References: the PBIC's output ``x_ref = x_r - x_e`` (eq. 23) is the position reference of
    the inner loop (P-V Fig. 4), so it replaces x_r in both position terms of eq. 13 (with
    x_lref = x_r the K1 term would keep pushing into the obstacle whatever the PBIC does).
    Signs: P-V prints ``u = K1 (x_lref - x1) - K2 (x_ref - x2) + K3 x3 - K4 x4 - K5 x5``; with
    positive gains the K2 and K3 terms would feed back positively. We use stabilising signs
    throughout (``+K2 (x_ref - x_c)``, ``-K3 xdot_l``), which is what tuning the gains "such
    that the position error of the cylinder is minimized" requires. P-V eq. 20 as printed,
    ``xddot_e = M_d^-1 (-B_d xdot_e + K_d (x_e - x_f))``, is read as the admittance
    ``M_d xddot_e + B_d xdot_e + K_d x_e = f_e - f_r`` (x_f = (f_r - f_e)/K_d of eq. 19 in
    metres), integrated semi-implicitly at the control rate. p_l = p_a - (A_b/A_a) p_b is
    the load pressure of the asymmetric cylinder (P-V assumes a symmetric one).
    """
    name, joint, spec = actuator.name, actuator.joint, actuator.linear
    model = ModelBuilder(name, "hsea_linear")
    omega = 2 * math.pi * spec.contact_frequency_hz
    mass_d = spec.contact_stiffness / omega**2  # P-V eq. 21
    damping_d = spec.contact_damping * 2 * math.sqrt(spec.contact_stiffness * mass_d)  # P-V eq. 22
    model.params += [
        Param("gains", (spec.position_gain_load, spec.position_gain_cylinder, spec.velocity_gain_load,
                        spec.velocity_gain_cylinder, spec.pressure_gain), "1/m, 1/m, s/m, s/m, 1/Pa",
              "K1..K5 of P-V eq. 13", requires=NONNEGATIVE),
        Param("contact", (mass_d, damping_d, spec.contact_stiffness), "kg, N s/m, N/m",
              "M_d, B_d, K_d of P-V eqs. 20-22", requires=POSITIVE),
        Param("desired_force", (spec.desired_force,), "N", "f_r of P-V eq. 19"),
        Param("impedance_on", (1.0 if spec.impedance else 0.0,), "1", "1 = position-based impedance on",
              requires=SWITCH),
        Param("spring", spring_values(actuator.spring), "N/m, N/m, m, m, m", "spring of P-VI eq. 33", requires=SPRING),
        Param("area_ratio", (actuator.cylinder.area_b / actuator.cylinder.area_a,), "1", "A_b / A_a",
              requires=POSITIVE),
        Param("sample_time", (dt,), "s", "control period Ts", requires=POSITIVE),
    ]  # fmt: skip
    model.state += [StateVar("x_e", 1, None, "contact compression x_e of P-V eq. 20"),
                    StateVar("dx_e", 1, None, "its rate")]  # fmt: skip
    model.sensors += [
        Signal(f"q.{joint}", "m", f"measured load position of joint {joint}"),
        Signal(f"dq.{joint}", "m/s", f"measured load velocity of joint {joint}"),
        Signal(f"x_sp.{name}", "m", f"spring compression of {name} (positive: compressed, load pushed +x)",
               compression_range(actuator.spring)),
        Signal(f"dx_sp.{name}", "m/s", f"spring compression rate of {name}", (-SPRING_RATE_LIMIT, SPRING_RATE_LIMIT)),
        Signal(f"p_a.{name}", "Pa", f"chamber A pressure of {name}"),
        Signal(f"p_b.{name}", "Pa", f"chamber B pressure of {name}"),
    ]
    model.references += [
        Signal(f"q_d.{joint}", "m", f"desired load position x_r of joint {joint}"),
        Signal(f"dq_d.{joint}", "m/s", f"desired load velocity of joint {joint} (unused by P-V eq. 13)"),
        Signal(f"ddq_d.{joint}", "m/s^2", f"desired load acceleration of joint {joint} (unused)"),
    ]
    s = {key: ca.SX.sym(key, size) for key, size in (
        ("q", 1), ("dq", 1), ("x_sp", 1), ("dx_sp", 1), ("p_a", 1), ("p_b", 1), ("q_d", 1), ("x_e", 1), ("dx_e", 1),
        ("gains", 5), ("contact", 3), ("desired_force", 1), ("impedance_on", 1), ("spring", 5), ("area_ratio", 1),
        ("sample_time", 1))}  # fmt: skip
    k = s["gains"]
    f_e = spring_force(s["x_sp"], s["spring"])  # contact force from the compression (P-VI eq. 33)
    mass_d, damping_d, stiffness_d = s["contact"][0], s["contact"][1], s["contact"][2]
    ddx_e = (f_e - s["desired_force"] - damping_d * s["dx_e"] - stiffness_d * s["x_e"]) / mass_d  # P-V eq. 20
    dx_e_next = s["impedance_on"] * (s["dx_e"] + s["sample_time"] * ddx_e)
    x_e_next = s["impedance_on"] * (s["x_e"] + s["sample_time"] * dx_e_next)
    x_ref = s["q_d"] - x_e_next  # P-V eq. 23
    x_c = s["q"] + s["x_sp"]  # cylinder position in load coordinates (P-V eq. 17)
    p_l = s["p_a"] - s["area_ratio"] * s["p_b"]
    u_raw = (k[0] * (x_ref - s["q"]) + k[1] * (x_ref - x_c) - k[2] * s["dq"]
             - k[3] * (s["dq"] + s["dx_sp"]) - k[4] * p_l)  # P-V eq. 13, stabilising signs
    u = adaptation.clamp(u_raw, -1, 1)  # a NaN gain gives u = NaN: the output guard commands the safe state
    flags = ca.vertcat(0, 0, 0, ca.fabs(u_raw) > 1)
    order = list(s)
    function = kernel_function(f"{prefix}_{name}_linear", [s[key] for key in order],
                               [u, x_e_next, dx_e_next, x_ref, f_e, flags], order,
                               ["u", "x_e_next", "dx_e_next", "x_ref", "f_e", "flags"])  # fmt: skip
    sources = {
        "q": ref_signal("sensor", f"q.{joint}"), "dq": ref_signal("sensor", f"dq.{joint}"),
        "x_sp": ref_signal("sensor", f"x_sp.{name}"), "dx_sp": ref_signal("sensor", f"dx_sp.{name}"),
        "p_a": ref_signal("sensor", f"p_a.{name}"), "p_b": ref_signal("sensor", f"p_b.{name}"),
        "q_d": ref_signal("reference", f"q_d.{joint}"), "x_e": ref_state(name, "x_e"), "dx_e": ref_state(name, "dx_e"),
    }  # fmt: skip
    args = tuple(sources.get(key) or ref_param(name, key, s[key].numel()) for key in order)
    results = (ref_buffer(name, "u"), ref_buffer(name, "x_e_next"), ref_buffer(name, "dx_e_next"),
               ref_buffer(name, "x_ref"), ref_buffer(name, "f_e"), ref_buffer(name, "flags", 4))  # fmt: skip
    model.kernels.append(Kernel("control", function, args, results))
    model.commits += [StateCommit(ref_state(name, "x_e"), ref_buffer(name, "x_e_next")),
                      StateCommit(ref_state(name, "dx_e"), ref_buffer(name, "dx_e_next"))]  # fmt: skip
    model.flags.append(StatusFlag(ref_buffer(name, "flags", 4), 3, "saturated"))
    model.outputs += [
        OutputCopy(Signal(f"u.{name}", "1", f"valve command of {name}, normalised to [-1, 1]"), ref_buffer(name, "u")),
        OutputCopy(Signal(f"x_ref.{name}", "m", "cylinder position reference x_ref of P-V eq. 23"),
                   ref_buffer(name, "x_ref")),
        OutputCopy(Signal(f"f_e.{joint}", "N", f"contact force of joint {joint} estimated from the spring "
                          "compression (P-VI eq. 33)"), ref_buffer(name, "f_e")),
    ]  # fmt: skip
    return model.freeze()


def _build(variant, ctx: BuildContext) -> SubsystemModel:
    actuator = next(a for a in variant.actuators if isinstance(a, SeriesElasticActuator))
    return build_linear(actuator, ctx.sog.link_of_joint(actuator.joint), ctx.prefix, ctx.dt)


def _check_variant(variant) -> None:
    if sum(isinstance(a, SeriesElasticActuator) for a in variant.actuators) != 1:
        raise EntryError(("controller",), "controller 'linear' is the P-V design of one series elastic "
                            "actuator; the variant needs exactly one actuator of kind series_elastic_cylinder")


KIND = Kind(
    "hsea_linear", "controller", "the P-V linear full-state feedback of one series elastic actuator, with "
    "position-based impedance (no stability certificate)", _build, tag="linear", check_variant=_check_variant,
    shared_sensors=cylinder_actuator.SHARED_SIGNALS, uncertified=NO_CERTIFICATE,
)  # fmt: skip
