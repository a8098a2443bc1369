"""Rigid link hung on a revolute or prismatic joint (P-I eqs. 1-4, 12-26; VDC_NOTES 1-3).

Forward kernel (root to leaf): velocity, required velocity, analytic dV_r/dt, gravity
in the body frame, required net force ``F*_r = Y theta_hat + K (V_r - V)`` and the
projected adaptation step. Backward kernel (leaf to root): ``F_r = F*_r + sum U F_r``
of the children, the joint's required torque or force, and the contribution to the
parent's force sum. Both depend only on this link's own quantities, so a link's
kernels are the same in every variant that uses it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from pydantic import Field

from vdc_compose.kinds import adaptation, passive_chain
from vdc_compose.kinds.fixed_base import KINEMATIC_BUFFERS
from vdc_compose.kinds.model import (
    POSITIVE,
    REFERENCES_SUBSYSTEM,
    ROTATION,
    Kernel,
    ModelBuilder,
    OutputCopy,
    Param,
    Ref,
    Signal,
    StateCommit,
    SubsystemModel,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
    ref_state,
)
from vdc_compose.kinds.protocol import BuildContext, Kind
from vdc_compose.symbolic.rigid_body import (
    INERTIAL_PARAMETER_NAMES,
    N_INERTIAL,
    inertial_parameters,
    newton_euler,
    regressor_transpose,
)
from vdc_compose.symbolic.spatial import (
    force_to_parent,
    rot_axis_angle,
    rot_rpy,
    rot_x,
    rot_y,
    rot_z,
    velocity_to_child,
)
from vdc_compose.variant.schema import Inertial, Joint, LinkControl, Model, Name


class Link(Model):
    """A rigid body hung on a joint from its parent (the base or another link)."""

    name: Name
    parent: Name = Field(description="name of the parent link, or of the base")
    joint: Joint
    inertial: Inertial
    control: LinkControl = LinkControl()

REFERENCES = REFERENCES_SUBSYSTEM  # owner of the required joint velocities (kinds/references/); a reserved name


def joint_units(link: Link) -> tuple[str, str, str, str]:
    if link.joint.type == "revolute":
        return "rad", "rad/s", "rad/s^2", "N m"
    return "m", "m/s", "m/s^2", "N"


def _joint_rotation(axis: tuple[float, float, float], angle: ca.SX) -> ca.SX:
    for unit, rot in (((1, 0, 0), rot_x), ((0, 1, 0), rot_y), ((0, 0, 1), rot_z)):
        if tuple(axis) == unit:
            return rot(angle)
    return rot_axis_angle(axis, angle)


def joint_transform(link: Link, q: ca.SX, origin_rotation: ca.SX, origin_translation: ca.SX):
    """``^P R_B`` and ``^P r_PB`` of the link frame B in its parent frame P (URDF joint)."""
    motion_rotation, motion_offset = joint_motion(link, q)
    return origin_rotation @ motion_rotation, origin_translation + origin_rotation @ motion_offset


def joint_motion(link: Link, q: ca.SX):
    """Rotation and offset of B in the fixed joint frame J (B = J at q = 0)."""
    axis = ca.DM(link.joint.axis)
    if link.joint.type == "revolute":
        return _joint_rotation(link.joint.axis, q), ca.DM.zeros(3)
    return ca.DM.eye(3), axis * q


def joint_twist(link: Link) -> ca.DM:
    """``z`` with ``^B V = ^P U_B^T ^P V + z qdot`` (VDC_NOTES section 1)."""
    axis = list(link.joint.axis)
    return ca.DM([0, 0, 0, *axis] if link.joint.type == "revolute" else [*axis, 0, 0, 0])


# A measured joint position more than this fraction of the joint's range beyond a limit,
# or a velocity beyond this multiple of the velocity limit, is outside the physical range.
POSITION_MARGIN, VELOCITY_FACTOR = 0.1, 3.0


def position_range(link: Link) -> tuple[float, float] | None:
    """Joint limits widened by POSITION_MARGIN of the range (sensor_range bit outside)."""
    limits = link.joint.limits
    if limits is None:
        return None
    margin = POSITION_MARGIN * (limits.upper - limits.lower)
    return (limits.lower - margin, limits.upper + margin)


def velocity_range(link: Link) -> tuple[float, float] | None:
    limits = link.joint.limits
    return None if limits is None else (-VELOCITY_FACTOR * limits.velocity, VELOCITY_FACTOR * limits.velocity)


def build(link: Link, parent: str, prefix: str, dt: float) -> SubsystemModel:
    name, joint = link.name, link.joint.name
    q_unit, dq_unit, ddq_unit, effort_unit = joint_units(link)
    model = ModelBuilder(name, "rigid_link")

    theta_nominal = inertial_parameters(link.inertial.mass, link.inertial.com, link.inertial.inertia)
    rotation0 = np.array(rot_rpy(ca.DM(link.joint.origin.rpy)).full())  # fixed placement
    model.params += [
        Param("origin_rotation", tuple(rotation0.flatten(order="F")), "1",
              requires=ROTATION, description="rotation of the joint frame in the parent frame at q = 0, column-major"),
        Param("origin_translation", tuple(link.joint.origin.xyz), "m",
              "joint frame origin in the parent frame"),
        Param("velocity_gain", (link.control.velocity_gain,) * 6, "N s/m, N m s/rad",
              "diagonal of K_A in F*_r = Y theta + K_A (V_r - V)", requires=POSITIVE,
              condition="K_A positive definite"),
        *adaptation.adaptation_params("theta", theta_nominal, link.control.adaptation, dt,
                                      "kg, kg m, kg m^2", "13 inertial parameters"),
    ]  # fmt: skip
    model.state.append(adaptation.adaptation_state("theta", N_INERTIAL, "13 inertial parameters"))
    model.sensors += [
        Signal(f"q.{joint}", q_unit, f"measured position of joint {joint}", position_range(link)),
        Signal(f"dq.{joint}", dq_unit, f"measured velocity of joint {joint}", velocity_range(link)),
    ]

    model.kernels.append(_forward_kernel(link, parent, prefix))
    model.kernels.append(_adapt_kernel(link, prefix))
    model.kernels.append(_backward_kernel(link, prefix))
    model.commits.append(StateCommit(ref_state(name, "theta_hat", 13), ref_buffer(name, "theta_next", 13)))
    what = (f"model torque/force at passive joint {joint} (z^T F_r; no actuator acts on it, ~0 when the "
            "model matches)" if link.joint.passive else f"required torque/force of joint {joint}")
    model.outputs.append(OutputCopy(Signal(f"tau_r.{joint}", effort_unit, what), ref_buffer(name, "tau_r")))
    for i, pname in enumerate(INERTIAL_PARAMETER_NAMES):
        model.outputs.append(
            OutputCopy(Signal(f"theta_hat.{name}.{pname}", "SI", f"adapted {pname} of {name}"),
                       ref_buffer(name, "theta_next", 13), i)
        )  # fmt: skip
    return model.freeze()


def _forward_kernel(link: Link, parent: str, prefix: str) -> Kernel:
    name, joint = link.name, link.joint.name
    v_p, vr_p = ca.SX.sym("V_parent", 6), ca.SX.sym("V_r_parent", 6)
    dvr_p, g_p = ca.SX.sym("dV_r_parent", 6), ca.SX.sym("g_up_parent", 3)
    q, dq = ca.SX.sym("q"), ca.SX.sym("dq")
    dq_r, ddq_r = ca.SX.sym("dq_r"), ca.SX.sym("ddq_r")
    rot0 = ca.SX.sym("origin_rotation", 9)
    pos0 = ca.SX.sym("origin_translation", 3)
    gain = ca.SX.sym("velocity_gain", 6)
    theta = ca.SX.sym("theta", N_INERTIAL)

    # ^P U_B = ^P U_J ^J U_B: the fixed placement J, then the joint's own motion, applied
    # one after the other so neither 6x6 product is formed (same result as U^T V).
    placement = ca.reshape(rot0, 3, 3)
    motion_rotation, motion_offset = joint_motion(link, q)
    z = joint_twist(link)

    def to_body(vector_j):
        return velocity_to_child(motion_rotation, motion_offset, vector_j)

    velocity = to_body(velocity_to_child(placement, pos0, v_p)) + z * dq
    # dq_r, ddq_r: the joint's required velocity and its derivative, from the variant's
    # reference law (kinds/references/), so that this kernel is the same whatever commands it.
    required_j = velocity_to_child(placement, pos0, vr_p)
    required = to_body(required_j) + z * dq_r
    # Analytic dV_r/dt: the fixed placement commutes with d/dt; the joint motion is
    # differentiated along the measured joint velocity (CasADi jtimes).
    rj = ca.SX.sym("rj", 6)
    motion_rate = ca.substitute(ca.jtimes(to_body(rj), q, dq), rj, required_j)
    d_required = motion_rate + to_body(velocity_to_child(placement, pos0, dvr_p)) + z * ddq_r
    g_up = motion_rotation.T @ (placement.T @ g_p)
    # Y theta (P-I eq. 4) evaluated in the Newton-Euler form, never forming Y
    model_force = newton_euler(theta, required, d_required, velocity[3:6], g_up)
    f_star_r = model_force + gain * (required - velocity)  # P-I eq. 4 / P-II eq. 27

    inputs = [
        ("V_parent", v_p, Ref("buffer", parent, "V", 6)),
        ("V_r_parent", vr_p, Ref("buffer", parent, "V_r", 6)),
        ("dV_r_parent", dvr_p, Ref("buffer", parent, "dV_r", 6)),
        ("g_up_parent", g_p, Ref("buffer", parent, "g_up", 3)),
        ("q", q, ref_signal("sensor", f"q.{joint}")),
        ("dq", dq, ref_signal("sensor", f"dq.{joint}")),
        *required_joint_motion(link, dq_r, ddq_r),
        ("origin_rotation", rot0, ref_param(name, "origin_rotation", 9)),
        ("origin_translation", pos0, ref_param(name, "origin_translation", 3)),
        ("velocity_gain", gain, ref_param(name, "velocity_gain", 6)),
        ("theta", theta, Ref("adaptive", name, "theta", N_INERTIAL)),
    ]
    outputs = [
        *[(buf, expr, ref_buffer(name, buf, size))
          for (buf, size), expr in zip(KINEMATIC_BUFFERS, (velocity, required, d_required, g_up))],
        ("F_star_r", f_star_r, ref_buffer(name, "F_star_r", 6)),
        ("joint_rotation", ca.vec(ca.SX(motion_rotation)), ref_buffer(name, "joint_rotation", 9)),
    ]  # fmt: skip
    return _kernel(f"{prefix}_{name}_forward", "forward", inputs, outputs)


def required_joint_motion(link: Link, dq_r: ca.SX, ddq_r: ca.SX):
    """Where the forward kernel's ``dq_r`` and ``ddq_r`` come from.

    An actuated joint takes them from the reference law. A passive joint has no actuator
    to close its port ``(qdot_r - qdot)(tau_r - tau)``, so its required velocity is its
    measured one, ``qdot_r = qdot`` (and ``qddot_r`` the acceleration that makes its required
    torque vanish, P-I eq. 46, solved in passive_chain.py): the port
    is then zero whatever ``tau_r``, and the chain passes the tip's velocity error through
    to the tool. The anti-sway law of P-I eq. 30 acts in the arm's required velocities
    instead (kinds/references/), where it cannot break a port.
    """
    joint = link.joint.name
    if link.joint.passive:
        # ddq_r: the passive chain's constraint solve (passive_chain.py) rewires it.
        return [("dq_r", dq_r, ref_signal("sensor", f"dq.{joint}")),
                ("ddq_r", ddq_r, Ref("buffer", link.name, f"ddq_r_{joint}"))]  # fmt: skip
    return [("dq_r", dq_r, Ref("buffer", REFERENCES, f"dq_r_{joint}")),
            ("ddq_r", ddq_r, Ref("buffer", REFERENCES, f"ddq_r_{joint}"))]  # fmt: skip


def _adapt_kernel(link: Link, prefix: str) -> Kernel:
    """Projected update of theta from ``s = Y^T (V_r - V)`` (P-II eqs. 30, 33).

    A kernel of its own so that the step skips it when the group's adaptation is off.
    """
    name = link.name
    velocity, required = ca.SX.sym("V", 6), ca.SX.sym("V_r", 6)
    d_required, g_up = ca.SX.sym("dV_r", 6), ca.SX.sym("g_up", 3)
    theta = ca.SX.sym("theta", N_INERTIAL)
    rate_dt = ca.SX.sym("theta_rate_dt", N_INERTIAL)
    lower, upper = ca.SX.sym("theta_lower", N_INERTIAL), ca.SX.sym("theta_upper", N_INERTIAL)
    s = regressor_transpose(required, d_required, velocity[3:6], g_up, required - velocity)
    inputs = [
        ("V", velocity, ref_buffer(name, "V", 6)),
        ("V_r", required, ref_buffer(name, "V_r", 6)),
        ("dV_r", d_required, ref_buffer(name, "dV_r", 6)),
        ("g_up", g_up, ref_buffer(name, "g_up", 3)),
        ("theta", theta, Ref("adaptive", name, "theta", N_INERTIAL)),
        ("theta_rate_dt", rate_dt, ref_param(name, "theta_rate_dt", N_INERTIAL)),
        ("theta_lower", lower, ref_param(name, "theta_lower", N_INERTIAL)),
        ("theta_upper", upper, ref_param(name, "theta_upper", N_INERTIAL)),
    ]
    theta_next = adaptation.projected_update(theta, s, rate_dt, lower, upper)
    outputs = [("theta_next", theta_next, ref_buffer(name, "theta_next", N_INERTIAL))]
    kernel = _kernel(f"{prefix}_{name}_adapt", "adapt", inputs, outputs)
    return Kernel("adapt", kernel.function, kernel.args, kernel.results,
                  enabled_by=ref_param(name, "theta_adapt"),
                  otherwise=(ref_buffer(name, "theta_next", N_INERTIAL),
                             Ref("adaptive", name, "theta", N_INERTIAL)))  # fmt: skip


def _backward_kernel(link: Link, prefix: str) -> Kernel:
    name = link.name
    joint_rotation = ca.SX.sym("joint_rotation", 9)
    f_star_r, child_sum = ca.SX.sym("F_star_r", 6), ca.SX.sym("child_sum", 6)
    rot0, pos0 = ca.SX.sym("origin_rotation", 9), ca.SX.sym("origin_translation", 3)
    q = ca.SX.sym("q")
    _, motion_offset = joint_motion(link, q)
    force = f_star_r + child_sum  # P-I eq. 24: ^A F_r = ^A F*_r + sum ^A U_C ^C F_r
    tau_r = joint_twist(link).T @ force  # joint axis component (P-I eq. 26)
    in_joint_frame = force_to_parent(ca.reshape(joint_rotation, 3, 3), motion_offset, force)
    to_parent = force_to_parent(ca.reshape(rot0, 3, 3), pos0, in_joint_frame)  # ^P U_B ^B F_r
    inputs = [
        ("joint_rotation", joint_rotation, ref_buffer(name, "joint_rotation", 9)),
        ("F_star_r", f_star_r, ref_buffer(name, "F_star_r", 6)),
        ("child_sum", child_sum, ref_buffer(name, "child_sum", 6)),
        ("origin_rotation", rot0, ref_param(name, "origin_rotation", 9)),
        ("origin_translation", pos0, ref_param(name, "origin_translation", 3)),
    ]
    if link.joint.type == "prismatic":
        inputs.insert(0, ("q", q, ref_signal("sensor", f"q.{link.joint.name}")))
    outputs = [
        ("F_r", force, ref_buffer(name, "F_r", 6)),
        ("tau_r", tau_r, ref_buffer(name, "tau_r")),
        ("to_parent", to_parent, ref_buffer(name, "to_parent", 6)),
    ]
    return _kernel(f"{prefix}_{name}_backward", "backward", inputs, outputs)


def _kernel(fname: str, role: str, inputs, outputs) -> Kernel:
    function = kernel_function(fname, [sym for _, sym, _ in inputs], [expr for _, expr, _ in outputs],
                               [n for n, _, _ in inputs], [n for n, _, _ in outputs])
    return Kernel(role, function, tuple(r for _, _, r in inputs), tuple(r for _, _, r in outputs))


# -- stability ledger (VDC_NOTES section 4; P-I section 5) ------------------------------


def ledger(ctx, node):
    """Port ledger of a rigid link and the identities that justify it.

    ``nudot <= -(V_r - V)^T K (V_r - V) + (V_r - V)^T (F*_r - F*)`` with
    ``(V_r - V)^T (F*_r - F*) = p[own cut] - sum over children (p[child cut] - port[child])``.
    """
    from vdc_compose.proof_terms import (
        Ledger,
        Term,
    )

    link: Link = node.model
    model = ctx.model(link.name)
    book = Ledger(link.name, "rigid_link")
    book.terms.append(Term("vpf", ctx.driven_cut(link.name).name, +1))
    book.dissipation.append(f"-(V_r - V)^T K (V_r - V) at {link.name}, K = diag(velocity_gain)")
    for cut in ctx.child_cuts(link.name):
        book.terms += ctx.driving_terms(cut)
        book.identities.append(ctx.cut_identity(cut))
    book.identities.append(_force_pass_identity(ctx, link))
    add_rigid_body_checks(ctx, book, link, model, "K_A")
    return book


def add_rigid_body_checks(ctx, book, body, model, gain_label: str) -> None:
    """What every rigid body's ledger checks (links and the tool object alike): the
    required-force law, the adaptation law, the projection, ``K`` positive definite and
    the theta bounds ordered."""
    book.identities += [
        _required_force_identity(ctx, body),
        _adaptation_law_identity(ctx, body),
        ctx.projection_identity(body.name, "adapt", "theta", "theta_next"),
    ]
    # K positive definite and the theta bounds: the parameters' requirements (the prover).


def _force_pass_identity(ctx, link: Link):
    """e^T (F*_r - F*) = e^T (F_r - F) - e^T (sum of children's U F): P-I eq. 24, linear."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    backward = ctx.kernel(link.name, "backward")
    sym = symbols_for(backward, link.name)
    error = ca.SX.sym("e", 6)
    out = call(backward, sym)
    lhs = error.T @ sym["F_star_r"]
    rhs = error.T @ out["F_r"] - error.T @ sym["child_sum"]
    free = [error, *sym.values()]
    fn = identity_function(f"{link.name}_force_pass", free, lhs - rhs, ca.fabs(lhs) + ca.fabs(rhs))
    return Identity(f"{link.name}: e^T (F*_r - F*) = p[{ctx.driven_cut(link.name).name}] - "
                    "sum e^T U (F_r - F) of the children (force pass, P-I eq. 24)",
                    fn, ctx.sampler(free, link.name))  # fmt: skip


def _required_force_identity(ctx, link: Link):
    """F*_r = M dV_r/dt + C(w) V_r + G (theta_hat) + K (V_r - V): P-I eq. 4, P-II eq. 27."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for
    from vdc_compose.symbolic.rigid_body import dynamics_rhs

    forward = ctx.kernel(link.name, "forward")
    sym = symbols_for(forward, link.name)
    out = call(forward, sym)
    model_force = dynamics_rhs(sym["theta"], out["V_r"], out["dV_r"], out["V"][3:6], out["g_up"])
    expected = model_force + sym["velocity_gain"] * (out["V_r"] - out["V"])
    residual = out["F_star_r"] - expected
    free = list(sym.values())
    fn = identity_function(f"{link.name}_required_force", free, residual, ca.fabs(expected) + 1)
    return Identity(f"{link.name}: F*_r = Y theta_hat + K (V_r - V) (P-II eq. 27)", fn,
                    ctx.sampler(free, link.name))  # fmt: skip


def _adaptation_law_identity(ctx, link: Link):
    """theta+ - theta = rho Ts Y^T (V_r - V) away from the bounds (P-II eqs. 30, 33)."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for
    from vdc_compose.symbolic.rigid_body import regressor

    adapt = ctx.kernel(link.name, "adapt")
    sym = symbols_for(adapt, link.name)
    wide = {**sym, "theta_lower": sym["theta"] - 1e9, "theta_upper": sym["theta"] + 1e9}
    out = call(adapt, wide)
    y = regressor(sym["V_r"], sym["dV_r"], sym["V"][3:6], sym["g_up"])  # the matrix form's Jacobian
    step = sym["theta_rate_dt"] * (y.T @ (sym["V_r"] - sym["V"]))
    residual = (out["theta_next"] - sym["theta"]) - step
    free = list(sym.values())
    fn = identity_function(f"{link.name}_adaptation_law", free, residual,
                           ca.fabs(step) + 1e-7 * (ca.fabs(sym["theta"]) + 1))  # fmt: skip
    return Identity(f"{link.name}: adaptation s = Y^T (V_r - V) (P-II eq. 30)", fn,
                    ctx.sampler(free, link.name), tolerance=1e-6)  # fmt: skip


def joint_cut_identity(ctx, cut):
    """At the joint of ``cut``: ``e_P^T U (F_r - F) = p[cut] - (qdot_r - qdot)(tau_r - tau)``.

    Uses the child's own forward kinematics (V = U^T V_P + z qdot) and backward force
    map (to_parent = U F_r, tau_r = z^T F_r), so the VPF at the cut seen from the parent
    equals the child's VPF minus the actuator port (VDC_NOTES sec. 4).
    """
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    child = cut.driven
    node = ctx.sog.node(child)
    forward, backward = ctx.kernel(child, "forward"), ctx.kernel(child, "backward")
    fsym = symbols_for(forward, child)
    passive = node.model.joint.passive
    inputs = dict(fsym)
    if passive and _wired_to_measured_velocity(ctx, child):
        # A passive joint has no actuator lemma to close its port: the port must vanish,
        # which it does exactly when the link's required joint velocity is wired to the
        # measured one (qdot_r = qdot, rigid_link.required_joint_motion).
        inputs["dq_r"] = fsym["dq"]
        del fsym["dq_r"]
    fout = call(forward, inputs)
    bsym = symbols_for(backward, child)
    force_error = ca.SX.sym(f"{child}.force_error", 6)
    shared = {k: fsym[k] for k in ("origin_rotation", "origin_translation", "q") if k in bsym}
    bout = call(backward, {**bsym, **shared, "joint_rotation": fout["joint_rotation"],
                           "F_star_r": force_error, "child_sum": ca.SX.zeros(6)})  # fmt: skip
    parent_error = fsym["V_r_parent"] - fsym["V_parent"]
    child_error = fout["V_r"] - fout["V"]
    joint_rate_error = inputs["dq_r"] - inputs["dq"]
    lhs = parent_error.T @ bout["to_parent"]
    p_cut = child_error.T @ force_error
    port = 0 if passive else joint_rate_error * bout["tau_r"]
    free = [*fsym.values(), *(bsym[k] for k in bsym if k not in shared and k not in
                              ("joint_rotation", "F_star_r", "child_sum")), force_error]  # fmt: skip
    fn = identity_function(f"cut_{cut.name}", free, lhs - (p_cut - port),
                           ca.fabs(lhs) + ca.fabs(p_cut) + ca.fabs(port))  # fmt: skip
    if passive:
        name = (f"cut {cut.name}: e^T U (F_r - F) = p[{cut.name}]; passive joint {cut.joint} has no port, "
                "so its (qdot_r - qdot)(tau_r - tau) must vanish (qdot_r = qdot)")
    else:
        name = f"cut {cut.name}: e^T U (F_r - F) = p[{cut.name}] - port[port_{cut.joint}]"
    return Identity(name, fn, ctx.sampler(free, child))


def _wired_to_measured_velocity(ctx, link: str) -> bool:
    kernel = next(k for k in ctx.model(link).kernels if k.role == "forward")
    names = [kernel.function.name_in(i) for i in range(kernel.function.n_in())]
    return kernel.args[names.index("dq_r")] == kernel.args[names.index("dq")]


PASSIVE_ASSUMPTION = (
    "Passive joints: the required velocity is the measured one (qdot_r = qdot, so the port "
    "(qdot_r - qdot)(tau_r - tau) is zero, checked above) and the required acceleration is the "
    "one that makes the required torque vanish (P-I eq. 46, passive_chain.py); the proof takes "
    "it as the passive joints' true acceleration, which it is for frictionless pins (P-I "
    "Assumption 1) and a matching model"
)


def joint_cut_terms(ctx, cut) -> list:
    """``-p[cut] + port[joint]``: the parent's VPF rewritten by ``joint_cut_identity`` (no port
    at a passive joint)."""
    from vdc_compose.proof_terms import Term

    terms = [Term("vpf", cut.name, -1)]
    if not ctx.sog.node(cut.driven).model.joint.passive:
        terms.append(Term("port", f"port_{cut.joint}", +1))
    return terms


def _build(link: Link, ctx: BuildContext) -> SubsystemModel:
    return build(link, link.parent, ctx.prefix, ctx.dt)


def _attach_passive_chains(models: dict[str, SubsystemModel], ctx: BuildContext) -> dict[str, SubsystemModel]:
    """Each chain of passive joints gets its constraint solve (passive_chain.py): the new link models."""
    variant, links = ctx.variant, ctx.sog.links_root_to_leaf()
    tool = models.get(variant.tool.name) if variant.tool is not None else None
    return passive_chain.attach(variant, links, [models[link.name] for link in links], tool, ctx.prefix)


def _closing_assumptions(variant) -> tuple[str, ...]:
    return (PASSIVE_ASSUMPTION,) if any(link.joint.passive for link in variant.links) else ()


KIND = Kind(
    "rigid_link", "link", "rigid body on a revolute or prismatic joint (actuated or passive), adaptive",
    _build, ledger, schema=Link, cut_identity=joint_cut_identity, cut_terms=joint_cut_terms,
    finish=_attach_passive_chains, closing_assumptions=_closing_assumptions,
    pictures={"rigid_link": ("#cfe2f3", "box", False, "rigid link on an actuated joint"),
              "passive_link": ("#eef4fb", "box", True, "rigid link on a passive joint")},
    picture_role=lambda node: "passive_link" if node.model.joint.passive else "rigid_link",
)  # fmt: skip
