"""Valve-controlled cylinder driving one joint through a transmission (one subsystem).

One ``control`` kernel per actuator: transmission (the kind's own module:
triangle_cylinder.py, rack_and_pinion.py, ...), then the hydraulic control law and valve
inverse (hydraulic_cylinder.py), then the projected adaptation steps of the friction,
cylinder and valve-coefficient parameter groups. ``kind`` makes the ``Kind`` of one transmission.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
from pydantic import Field

from vdc_compose.kinds import adaptation, hydraulic_cylinder
from vdc_compose.kinds.hydraulic_cylinder import PistonMotion
from vdc_compose.kinds.model import (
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
from vdc_compose.kinds.protocol import BuildContext, EntryError, Kind, PlantPart
from vdc_compose.kinds.rigid_link import REFERENCES, Link
from vdc_compose.variant.plausible import range_for, slip_hint
from vdc_compose.variant.schema import Cylinder, HydraulicControl, Model, Name, Valve


class CylinderActuatorBase(Model):
    """The fields of every valve-controlled cylinder actuator (its transmission kind adds the rest)."""

    name: Name
    joint: Name = Field(description="the joint this actuator drives")
    cylinder: Cylinder
    valve: Valve
    control: HydraulicControl


SHARED_SENSORS = (("p_s", "supply pressure"), ("p_t", "tank pressure"))
# Physical range of every pressure sensor (Pa): a little vacuum below 0, and up to twice the
# supply pressure (relief valves open well before); status bit sensor_range outside.
VACUUM = -1.0e5


def pressure_range(supply_pressure: float) -> tuple[float, float]:
    return (VACUUM, 2.0 * supply_pressure)


def _adapt_kernel(name: str, group: str, size: int, prefix: str) -> Kernel:
    """Projected update of one parameter group (P-II eqs. 43-48); its own kernel so that
    the step skips it while the group's adaptation is switched off."""
    theta, s = ca.SX.sym("theta", size), ca.SX.sym("s", size)
    rate_dt, lower, upper = ca.SX.sym("rate_dt", size), ca.SX.sym("lower", size), ca.SX.sym("upper", size)
    function = kernel_function(f"{prefix}_{name}_adapt_{group}", [theta, s, rate_dt, lower, upper],
                               [adaptation.projected_update(theta, s, rate_dt, lower, upper)],
                               ["theta", "s", "rate_dt", "lower", "upper"], ["theta_next"])  # fmt: skip
    args = (Ref("adaptive", name, group, size), ref_buffer(name, f"s_{group}", size),
            ref_param(name, f"{group}_rate_dt", size), ref_param(name, f"{group}_lower", size),
            ref_param(name, f"{group}_upper", size))  # fmt: skip
    target = ref_buffer(name, f"{group}_next", size)
    return Kernel(f"adapt_{group}", function, args, (target,), enabled_by=ref_param(name, f"{group}_adapt"),
                  otherwise=(target, Ref("adaptive", name, group, size)))


def adapted_states() -> list[StateVar]:
    """The estimates of every adaptation group of a cylinder (hydraulic_cylinder.ADAPTATION_GROUPS)."""
    return [adaptation.adaptation_state(g, len(n), what) for g, n, _, what in hydraulic_cylinder.ADAPTATION_GROUPS]


def adapted_commits(name: str) -> list[StateCommit]:
    """Each group's next estimate written to its state at the end of the step."""
    return [StateCommit(ref_state(name, f"{g}_hat", len(n)), ref_buffer(name, f"{g}_next", len(n)))
            for g, n, _, _ in hydraulic_cylinder.ADAPTATION_GROUPS]  # fmt: skip


def adapted_outputs(name: str) -> list[OutputCopy]:
    """The outputs ``theta_hat.<actuator>.<element>`` of every adaptation group of a cylinder."""
    labels = {"friction": "friction", "cylinder": "cylinder", "valve_coefficients": "valve coefficient"}
    return [OutputCopy(Signal(f"theta_hat.{name}.{element}", unit, f"adapted {labels[group]} {element}"),
                       ref_buffer(name, f"{group}_next", len(names)), i)
            for group, names, unit, _ in hydraulic_cylinder.ADAPTATION_GROUPS
            for i, element in enumerate(names)]  # fmt: skip


@dataclass(frozen=True)
class Transmission:
    """Joint -> piston of one actuator kind, power preserving:
    ``(qdot_r - qdot)(tau_r - tau) == (xdot_r - xdot)(f_cr - f_c)`` (VDC_NOTES section 6)."""

    params: Callable[[object], list[Param]]
    motion: Callable[[dict[str, ca.SX]], PistonMotion]


ASSUMPTIONS = (
    "Hydraulic cylinder lemma (P-II eqs. 74-75): with u_f = u_fd the pressure dynamics "
    "fdot_p = beta [u_f - (A_a/x_a + A_b/x_b) xdot] give nudot <= -k_f e_f^2 - k_x (xdot_r - xdot) e_f; "
    "taken from the reference, its precondition u_f = u_fd is checked above",
    "Cylinders are massless links of their triangle (VDC_NOTES sec. 6); the rack body is part "
    "of the rack-and-pinion actuator",
    "Valve spool dynamics neglected (high-bandwidth servo valves, P-II eq. 17)",
)
SHARED_SIGNALS = tuple(Signal(name, "Pa", text) for name, text in SHARED_SENSORS)


def kind(name: str, schema: type, transmission: Transmission, doc: str, joint_type: str,
         check: Callable, plant: Callable, max_rate: Callable = lambda actuator, link: 1.0) -> Kind:  # fmt: skip
    """The ``Kind`` of a valve-controlled cylinder behind ``transmission`` on a ``joint_type`` joint;
    ``max_rate(actuator, link)`` is its largest |dx/dq| over the joint range."""

    def build_actuator(actuator, ctx: BuildContext) -> SubsystemModel:
        link = ctx.sog.link_of_joint(actuator.joint)
        return build(actuator, link, ctx.prefix, ctx.dt, ctx.filter_hz, transmission)

    def check_actuator(variant, k: int, actuator, link) -> None:
        check_joint_type(variant, k, actuator, link, joint_type)
        check(variant, k, actuator, link)
        check_valve_capacity(variant, k, actuator, link, max_rate(actuator, link))

    return Kind(name, "actuator", doc, build_actuator, ledger, schema=schema, tag=name, label="actuator",
                check=check_actuator, plant=plant, assumptions=ASSUMPTIONS, shared_sensors=SHARED_SIGNALS)


def plant_part(actuator, position: Callable) -> PlantPart:
    """The plant's view of a valve-controlled cylinder behind the transmission ``position``."""
    c = actuator.cylinder
    return PlantPart(position, c.area_a, c.area_b, c.area_a, c.area_b, c.stroke, c.dead_volume_a, c.dead_volume_b,
                     c.bulk_modulus, c.leakage, 0.5 * (c.friction.coulomb_positive + c.friction.coulomb_negative),
                     0.5 * (c.friction.viscous_positive + c.friction.viscous_negative))  # fmt: skip


def check_joint_type(variant, k: int, actuator, link, expected: str) -> None:
    """An actuator drives the joint type it is made for (a rack cannot push a prismatic joint)."""
    if link.joint.type != expected:
        raise EntryError(
            ("actuators", k, "kind"),
            f"a {actuator.kind} actuator drives a {expected} joint, but joint "
            f"'{link.joint.name}' is {link.joint.type}",
        )  # fmt: skip


# Below this fraction of the joint's velocity limit, a valve at full opening cannot move the
# cylinder in any useful way (a unit slip in bore, flow or pressure; shipped variants: 0.8-2.8).
MIN_VALVE_SPEED_FRACTION = 0.01


def check_valve_capacity(variant, k: int, actuator, link, max_rate: float) -> None:
    """The valve at full opening must move the joint at a useful fraction of its velocity limit;
    ``max_rate`` is the largest |dx/dq| of the piston over the joint range (m per rad or m per m)."""
    window = variant.hydraulics.supply_pressure - variant.hydraulics.tank_pressure
    piston_speed = actuator.valve.coefficient * math.sqrt(window / 2) / actuator.cylinder.area_a
    needed = max_rate * link.joint.limits.velocity
    if piston_speed >= MIN_VALVE_SPEED_FRACTION * needed:
        return
    cylinder, valve = actuator.cylinder, actuator.valve
    suspects = [(("cylinder", "bore"), slip_hint(range_for(Cylinder, "bore"), cylinder.bore)),
                (("valve", "nominal_flow"), slip_hint(range_for(Valve, "nominal_flow"), valve.nominal_flow)),
                (("valve", "nominal_pressure_drop"),
                 slip_hint(range_for(Valve, "nominal_pressure_drop"), valve.nominal_pressure_drop))]  # fmt: skip
    field, hint = next(((f, h) for f, h in suspects if h), (("cylinder", "bore"), ""))
    unit = "rad/s" if link.joint.type == "revolute" else "m/s"
    raise EntryError(
        ("actuators", k, *field),
        f"at full opening the valve moves the piston (bore {cylinder.bore:g} m) at most {piston_speed:.3g} m/s, "
        f"so joint '{link.joint.name}' at most {piston_speed / needed * link.joint.limits.velocity:.3g} {unit}, "
        f"under {MIN_VALVE_SPEED_FRACTION:.0%} of its velocity limit {link.joint.limits.velocity:g} {unit}{hint}",
    )  # fmt: skip


def check_direct_stroke(variant, k: int, actuator, link) -> None:
    """``x = offset + q`` must stay inside the stroke over the joint range."""
    limits, stroke = link.joint.limits, actuator.cylinder.stroke
    for bound in (limits.lower, limits.upper):
        x = actuator.offset + bound
        if not 0.0 <= x <= stroke:
            raise EntryError(
                ("actuators", k, "offset"),
                f"at {link.joint.name} = {bound:g} m the piston is at x = {x:.4g} m, "
                f"outside the stroke [0, {stroke:g}] m",
            )  # fmt: skip


def check_mid_stroke(k: int, actuator, link, moving: str) -> None:
    """A geared transmission with zero angle at mid-stroke, ``x = stroke/2 + gear_ratio q``: the
    ``moving`` part (the piston, the rack) must stay strictly inside the stroke over the joint range."""
    limits, stroke = link.joint.limits, actuator.cylinder.stroke
    for bound in (limits.lower, limits.upper):
        x = stroke / 2 + actuator.gear_ratio * bound
        if not 0.0 < x < stroke:
            raise EntryError(
                ("actuators", k, "gear_ratio"),
                f"at {link.joint.name} = {bound:g} rad the {moving} is at x = {x:.4g} m, "
                f"outside the stroke (0, {stroke:g}) m; reduce the gear ratio or the limits "
                f"(zero angle at mid-stroke)",
            )  # fmt: skip


def mid_stroke_plant(actuator, lib) -> PlantPart:
    """The plant's ``q -> (x, dx/dq)`` of an ideal gear with zero angle at mid-stroke."""
    mid, ratio = actuator.cylinder.stroke / 2, actuator.gear_ratio
    return plant_part(actuator, lambda q: (mid + ratio * q, lib.constant(ratio)))


def build(actuator, link: Link, prefix: str, dt: float, filter_hz: float,
          transmission: Transmission) -> SubsystemModel:  # fmt: skip
    name, joint = actuator.name, actuator.joint
    model = ModelBuilder(name, actuator.kind)
    model.params += transmission.params(actuator)
    model.params += hydraulic_cylinder.parameters(actuator.cylinder, actuator.valve, actuator.control, dt, filter_hz)
    model.state += [
        *adapted_states(),
        StateVar("f_pr_previous", 1, None, "required piston force of the previous step"),
        StateVar("df_pr_previous", 1, None, "filtered derivative of the required piston force"),
    ]
    model.sensors += [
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
    arg("ddq_r", ref_buffer(REFERENCES, f"ddq_r_{joint}"))
    arg("tau_r", ref_buffer(link.name, "tau_r"))
    arg("p_a", ref_signal("sensor", f"p_a.{name}"))
    arg("p_b", ref_signal("sensor", f"p_b.{name}"))
    arg("p_s", ref_signal("sensor", "p_s"))
    arg("p_t", ref_signal("sensor", "p_t"))
    arg("primed", Ref("state", "", "primed"))
    arg("f_pr_previous", ref_state(name, "f_pr_previous"))
    arg("df_pr_previous", ref_state(name, "df_pr_previous"))
    groups = {group: len(names) for group, names, _, _ in hydraulic_cylinder.ADAPTATION_GROUPS}
    for param in model.params:
        if param.name in groups:
            arg(param.name, Ref("adaptive", name, param.name, param.size))
        else:
            arg(param.name, ref_param(name, param.name, param.size))

    motion = transmission.motion(sym)
    out = hydraulic_cylinder.control_law(motion, sym)
    result_sizes = {"flags": 4, **{f"s_{group}": size for group, size in groups.items()}}
    results = [(key, ref_buffer(name, key, result_sizes.get(key, 1))) for key in out]
    function = kernel_function(f"{prefix}_{name}_control", [sym[k] for k, _ in args],
                               [out[k] for k, _ in results], [k for k, _ in args], [k for k, _ in results])
    model.kernels.append(Kernel("control", function, tuple(r for _, r in args),
                                tuple(r for _, r in results)))  # fmt: skip
    model.kernels += [_adapt_kernel(name, group, size, prefix) for group, size in groups.items()]
    model.commits += [
        *adapted_commits(name),
        StateCommit(ref_state(name, "f_pr_previous"), ref_buffer(name, "f_pr_next")),
        StateCommit(ref_state(name, "df_pr_previous"), ref_buffer(name, "df_pr_next")),
    ]
    model.flags += [
        StatusFlag(ref_buffer(name, "flags", 4), i, bit)
        for i, bit in enumerate(hydraulic_cylinder.FLAG_NAMES)
    ]
    model.outputs += [
        OutputCopy(Signal(f"u.{name}", "1", f"valve command of {name}, normalised to [-1, 1]"),
                   ref_buffer(name, "u")),
        OutputCopy(Signal(f"f_pr.{name}", "N", f"required piston force of {name}"),
                   ref_buffer(name, "f_pr")),
        OutputCopy(Signal(f"f_p.{name}", "N", f"measured piston force A_a p_a - A_b p_b of {name}"),
                   ref_buffer(name, "f_p")),
    ]  # fmt: skip
    model.outputs += adapted_outputs(name)
    return model.freeze()


# -- stability ledger (P-II eqs. 74-75; VDC_NOTES sections 5, 6) -----------------------


def ledger(ctx, node):
    """The actuator closes its joint's port: ``nudot <= -(k_f/k_x) e_f^2 - port``.

    Identities: the transmission is power preserving, the valve inverse realises the
    control law's u_fd (the precondition of the cylinder lemma), f_p is the piston force,
    and the projections keep the adaptation groups within their bounds.
    """
    from vdc_compose.proof_terms import Ledger, Term

    actuator = node.model
    book = Ledger(actuator.name, actuator.kind)
    book.terms.append(Term("port", f"port_{actuator.joint}", -1))
    book.dissipation.append(f"-(k_f/k_x) (f_pr - f_p)^2 at {actuator.name}")
    book.identities += [
        _power_preserving_identity(ctx, actuator),
        _valve_inverse_identity(ctx, actuator),
        *[ctx.projection_identity_of(ctx.kernel(actuator.name, f"adapt_{group}"), actuator.name, group,
                                     "theta_next", "lower", "upper",
                                     {"theta": group, "lower": f"{group}_lower", "upper": f"{group}_upper"})
          for group, _, _, _ in hydraulic_cylinder.ADAPTATION_GROUPS],
    ]  # fmt: skip
    # k_f, k_x, valve coefficients > 0 and both projection bounds: the parameters'
    # requirements, which init() checks too (the prover adds them).
    return book


def _power_preserving_identity(ctx, actuator):
    """(xdot_r - xdot)(f_cr - f_c) == (qdot_r - qdot)(tau_r - tau) (VDC_NOTES sec. 6)."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    control = ctx.kernel(actuator.name, "control")
    sym = symbols_for(control, actuator.name)
    tau_other = ca.SX.sym(f"{actuator.name}.tau", 1)
    with_required = call(control, sym)
    with_actual = call(control, {**sym, "tau_r": tau_other})
    velocity = call(control, {**sym, "dq_r": sym["dq"]})["dx_r"]  # xdot = J qdot
    force_difference = with_required["f_pr"] - with_actual["f_pr"]  # friction terms cancel
    piston_power = (with_required["dx_r"] - velocity) * force_difference
    joint_power = (sym["dq_r"] - sym["dq"]) * (sym["tau_r"] - tau_other)
    free = [*sym.values(), tau_other]
    fn = identity_function(f"{actuator.name}_port", free, piston_power - joint_power,
                           ca.fabs(piston_power) + ca.fabs(joint_power))  # fmt: skip
    sampler = ctx.sampler(free, actuator.name,
                          overrides={"tau": lambda rng, v: rng.uniform(-1e4, 1e4, 1)})  # fmt: skip
    return Identity(f"{actuator.name}: transmission is power preserving, port[port_{actuator.joint}] "
                    "= (xdot_r - xdot)(f_cr - f_c)", fn, sampler)  # fmt: skip


def _orifice_virtual_flow(u, sym, x):
    """u_f = Q_a/x_a - Q_b/x_b of the orifice model (VDC_NOTES sec. 5), written anew here."""
    c = sym["valve_coefficients"]
    p_a, p_b, p_s, p_t = sym["p_a"], sym["p_b"], sym["p_s"], sym["p_t"]

    def nu(dp):
        return ca.sign(dp) * ca.sqrt(ca.fabs(dp))

    opening, closing = ca.if_else(u > 0, 1, 0), ca.if_else(u < 0, 1, 0)
    q_a = c[0] * nu(p_s - p_a) * u * opening + c[1] * nu(p_a - p_t) * u * closing
    q_b = -c[3] * nu(p_b - p_t) * u * opening - c[2] * nu(p_s - p_b) * u * closing
    x_a = sym["dead_volume_a"] / sym["area_a"] + x
    x_b = sym["dead_volume_b"] / sym["area_b"] + sym["stroke"] - x
    return q_a / x_a - q_b / x_b, x_a, x_b


def _valve_inverse_identity(ctx, actuator):
    """Unsaturated: the orifice model driven by u gives u_fd of P-II eq. 38; f_p is the piston force."""
    control = ctx.kernel(actuator.name, "control")

    def small_gains(name, factor):
        return lambda rng, v: v[name] * factor

    overrides = {
        "force_gain": small_gains("force_gain", 1e-3), "velocity_gain": small_gains("velocity_gain", 1e-3),
        "f_pr_previous": lambda rng, v: rng.uniform(-10, 10, 1),
        "df_pr_previous": lambda rng, v: rng.uniform(-10, 10, 1),
        "tau_r": lambda rng, v: rng.uniform(-10, 10, 1),
        "dq": lambda rng, v: rng.uniform(-0.02, 0.02, 1),
        "dq_r": lambda rng, v: rng.uniform(-0.02, 0.02, 1)}  # fmt: skip
    return valve_inverse_identity(ctx, actuator, control, lambda free: ctx.sampler(free, actuator.name,
                                  overrides=overrides), piston_force=True)  # fmt: skip


def valve_inverse_identity(ctx, actuator, control, sampler, piston_force: bool, velocity=None):
    """The precondition of the cylinder lemma for any kernel built on ``hydraulic_cylinder``:
    unsaturated, the orifice model driven by its u gives its u_fd (P-II eqs. 37-38), with the
    leakage flow where the kernel compensates one; with ``piston_force`` also f_p = A_a p_a - A_b p_b.
    ``velocity(sym, out)`` is xdot (default: its transmission at dq_r = dq)."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    sym = symbols_for(control, actuator.name)
    out = call(control, sym)
    if velocity is None:
        xdot = call(control, {**sym, "dq_r": sym["dq"]})["dx_r"]
    else:
        xdot = velocity(sym, out)
    u_f, x_a, x_b = _orifice_virtual_flow(out["u"], sym, out["x"])
    y_c = ca.horzcat(out["df_pr_next"], xdot / x_a, xdot / x_b)
    u_fd = (y_c @ sym["cylinder"] + sym["force_gain"] * (out["f_pr"] - out["f_p"])
            + sym["velocity_gain"] * (out["dx_r"] - xdot))  # fmt: skip
    leaking = "leakage" in sym
    if leaking:
        u_fd = u_fd + sym["leakage"] * (sym["p_a"] - sym["p_b"]) * (1 / x_a + 1 / x_b)  # Q_l (1/x_a + 1/x_b)
    unsaturated = ca.fabs(out["u"]) < 1 - 1e-9
    # A saturated sample does not exercise the identity: it counts as a failure, and the
    # sampler keeps velocities and gains small so that the command stays inside (-1, 1).
    residual = ca.if_else(unsaturated, u_f - u_fd, 1)
    magnitude = ca.if_else(unsaturated, ca.fabs(u_f) + ca.fabs(u_fd), 1)
    if piston_force:
        force = sym["area_a"] * sym["p_a"] - sym["area_b"] * sym["p_b"]
        residual = ca.vertcat(residual, out["f_p"] - force)
        magnitude = ca.vertcat(magnitude, ca.fabs(force))
    free = list(sym.values())
    fn = identity_function(f"{actuator.name}_valve_inverse", free, residual, magnitude)
    flow = " with the leakage flow" if leaking else ""
    return Identity(f"{actuator.name}: valve inverse realises u_fd (P-II eqs. 37-38){flow}, "
                    "precondition of the cylinder lemma", fn, sampler(free))  # fmt: skip
