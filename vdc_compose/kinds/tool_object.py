"""Tool object fixed to the end of a chain, with an environment cut {G} (P-I section 3.3-4.4).

Kinematics through the fixed placement, ``^O V = ^T U_O^T ^T V`` (P-I eqs. 16, 35); the
required net force ``^O F*_r = Y theta_hat + K (V_r - V)`` (P-I eq. 37) with the payload
lumped into theta; the force pass ``^O F_r = ^O F*_r + ^O U_G ^G F_r`` (P-I eq. 38) with
``^G F_r = 0`` in free space (P-I eq. 39). The environment cut is a boundary of the SOG:
``^G F_r = ^G F = 0``, so its VPF vanishes.
"""

from __future__ import annotations

from typing import Annotated, Literal

import casadi as ca
import numpy as np
from pydantic import Field

from vdc_compose.kinds import adaptation
from vdc_compose.kinds.fixed_base import KINEMATIC_BUFFERS
from vdc_compose.kinds.model import (
    POSITIVE,
    ROTATION,
    Kernel,
    ModelBuilder,
    OutputCopy,
    Param,
    Ref,
    Signal,
    StateCommit,
    SubsystemModel,
    ref_buffer,
    ref_param,
)
from vdc_compose.kinds.protocol import Kind
from vdc_compose.kinds.rigid_link import _adapt_kernel, _kernel
from vdc_compose.symbolic.rigid_body import INERTIAL_PARAMETER_NAMES, N_INERTIAL, inertial_parameters, newton_euler
from vdc_compose.symbolic.spatial import force_to_parent, rot_rpy, velocity_to_child
from vdc_compose.variant.plausible import CM, GRAMS, MM, PlausibleRange
from vdc_compose.variant.schema import Inertial, LinkControl, Model, Name, NonNegative, Origin, Vec3


class Payload(Model):
    """A load carried by the tool object, rigidly: a point mass by default."""

    mass: Annotated[NonNegative, PlausibleRange(0.0, 50_000.0, "kg", (GRAMS,))] = Field(
        0.0, description="payload mass [kg]"
    )
    com: Annotated[Vec3, PlausibleRange(0.0, 50.0, "m", (MM, CM), measure="norm")] = Field(
        (0.0, 0.0, 0.0), description="payload centre of mass in the tool frame [m]"
    )


class Tool(Model):
    """The tool object at the end of a chain (P-I object 4): a rigid body fixed to its parent
    link, with an environment cut {G}. In free space ``^G F_r = ^G F = 0`` (P-I eqs. 19, 39)."""

    name: Name
    parent: Name = Field(description="the link the tool hangs from")
    origin: Origin = Field(Origin(), description="fixed placement of the tool frame in the parent frame")
    inertial: Inertial
    payload: Payload = Payload()
    environment: Literal["free_space"] = Field(
        "free_space", description="the environment cut {G}: free_space (no contact, ^G F = 0)"
    )
    control: LinkControl = LinkControl()

    def total_inertial(self) -> tuple[float, tuple[float, float, float], tuple]:
        """Mass, centre of mass and inertia about it of tool + payload (parallel axes)."""
        m1, m2 = self.inertial.mass, self.payload.mass
        c1, c2 = np.array(self.inertial.com), np.array(self.payload.com)
        mass = m1 + m2
        com = (m1 * c1 + m2 * c2) / mass
        inertia = np.array(self.inertial.inertia, dtype=float)
        for m, c in ((m1, c1), (m2, c2)):
            d = c - com
            inertia = inertia + m * (d @ d * np.eye(3) - np.outer(d, d))
        return mass, tuple(float(v) for v in com), tuple(tuple(float(v) for v in row) for row in inertia)


def environment_force(tool: Tool) -> ca.SX:
    """``^G F_r`` by the declared environment: zero in free space (P-I eq. 39)."""
    if tool.environment == "free_space":
        return ca.SX.zeros(6)
    raise ValueError(f"no environment model {tool.environment!r}")


def build(tool: Tool, prefix: str, dt: float) -> SubsystemModel:
    name = tool.name
    model = ModelBuilder(name, "tool_object")
    mass, com, inertia = tool.total_inertial()
    theta_nominal = inertial_parameters(mass, com, inertia)
    rotation0 = np.array(rot_rpy(ca.DM(tool.origin.rpy)).full())
    model.params += [
        Param("origin_rotation", tuple(rotation0.flatten(order="F")), "1",
              requires=ROTATION, description="rotation of the tool frame in the parent frame, column-major"),
        Param("origin_translation", tuple(tool.origin.xyz), "m", "tool frame origin in the parent frame"),
        Param("velocity_gain", (tool.control.velocity_gain,) * 6, "N s/m, N m s/rad",
              "diagonal of K_O in F*_r = Y theta + K_O (V_r - V)", requires=POSITIVE,
              condition="K_O positive definite"),
        *adaptation.adaptation_params("theta", theta_nominal, tool.control.adaptation, dt,
                                      "kg, kg m, kg m^2", "13 inertial parameters of tool + payload"),
    ]  # fmt: skip
    model.state.append(adaptation.adaptation_state("theta", N_INERTIAL, "13 inertial parameters"))
    model.kernels += [_forward_kernel(tool, prefix), _adapt_kernel(tool, prefix), _backward_kernel(tool, prefix)]
    model.commits.append(StateCommit(Ref("state", name, "theta_hat", N_INERTIAL),
                                     ref_buffer(name, "theta_next", N_INERTIAL)))  # fmt: skip
    for i, pname in enumerate(INERTIAL_PARAMETER_NAMES):
        model.outputs.append(OutputCopy(Signal(f"theta_hat.{name}.{pname}", "SI", f"adapted {pname} of {name}"),
                                        ref_buffer(name, "theta_next", N_INERTIAL), i))  # fmt: skip
    return model.freeze()


def _forward_kernel(tool: Tool, prefix: str) -> Kernel:
    name, parent = tool.name, tool.parent
    v_p, vr_p = ca.SX.sym("V_parent", 6), ca.SX.sym("V_r_parent", 6)
    dvr_p, g_p = ca.SX.sym("dV_r_parent", 6), ca.SX.sym("g_up_parent", 3)
    rot0, pos0 = ca.SX.sym("origin_rotation", 9), ca.SX.sym("origin_translation", 3)
    gain, theta = ca.SX.sym("velocity_gain", 6), ca.SX.sym("theta", N_INERTIAL)
    placement = ca.reshape(rot0, 3, 3)
    velocity = velocity_to_child(placement, pos0, v_p)  # P-I eq. 16
    required = velocity_to_child(placement, pos0, vr_p)  # P-I eq. 35
    d_required = velocity_to_child(placement, pos0, dvr_p)  # a fixed placement commutes with d/dt
    g_up = placement.T @ g_p
    model_force = newton_euler(theta, required, d_required, velocity[3:6], g_up)  # Y theta
    f_star_r = model_force + gain * (required - velocity)  # P-I eq. 37
    inputs = [
        ("V_parent", v_p, Ref("buffer", parent, "V", 6)),
        ("V_r_parent", vr_p, Ref("buffer", parent, "V_r", 6)),
        ("dV_r_parent", dvr_p, Ref("buffer", parent, "dV_r", 6)),
        ("g_up_parent", g_p, Ref("buffer", parent, "g_up", 3)),
        ("origin_rotation", rot0, ref_param(name, "origin_rotation", 9)),
        ("origin_translation", pos0, ref_param(name, "origin_translation", 3)),
        ("velocity_gain", gain, ref_param(name, "velocity_gain", 6)),
        ("theta", theta, Ref("adaptive", name, "theta", N_INERTIAL)),
    ]
    outputs = [
        *[(buf, expr, ref_buffer(name, buf, size))
          for (buf, size), expr in zip(KINEMATIC_BUFFERS, (velocity, required, d_required, g_up))],
        ("F_star_r", f_star_r, ref_buffer(name, "F_star_r", 6)),
    ]  # fmt: skip
    return _kernel(f"{prefix}_{name}_forward", "forward", inputs, outputs)


def _backward_kernel(tool: Tool, prefix: str) -> Kernel:
    name = tool.name
    f_star_r = ca.SX.sym("F_star_r", 6)
    rot0, pos0 = ca.SX.sym("origin_rotation", 9), ca.SX.sym("origin_translation", 3)
    # {G} coincides with {O} (the environment acts at the tool frame): ^O U_G = I.
    force = f_star_r + environment_force(tool)  # P-I eq. 38
    to_parent = force_to_parent(ca.reshape(rot0, 3, 3), pos0, force)
    inputs = [
        ("F_star_r", f_star_r, ref_buffer(name, "F_star_r", 6)),
        ("origin_rotation", rot0, ref_param(name, "origin_rotation", 9)),
        ("origin_translation", pos0, ref_param(name, "origin_translation", 3)),
    ]
    outputs = [("F_r", force, ref_buffer(name, "F_r", 6)), ("to_parent", to_parent, ref_buffer(name, "to_parent", 6))]
    return _kernel(f"{prefix}_{name}_backward", "backward", inputs, outputs)


# -- stability ledger (P-I Theorem 1, eqs. 47-52) ----------------------------------------


def ledger(ctx, node):
    """``nudot_O = -e^T K_O e + p[T_O]``: one driven cut, the environment cut a boundary."""
    from vdc_compose.kinds.rigid_link import add_rigid_body_checks
    from vdc_compose.proof_terms import (
        Identity,
        Ledger,
        Term,
        call,
        identity_function,
        symbols_for,
    )

    tool: Tool = node.model
    model = ctx.model(tool.name)
    book = Ledger(tool.name, "tool_object")
    cut = ctx.driven_cut(tool.name)
    book.terms.append(Term("vpf", cut.name, +1))
    book.dissipation.append(f"-(V_r - V)^T K (V_r - V) at {tool.name}, K = diag(velocity_gain)")
    backward = ctx.kernel(tool.name, "backward")
    sym = symbols_for(backward, tool.name)
    out = call(backward, sym)
    # e^T (F*_r - F*) = e^T (F_r - F) - e^T U_G (^G F_r - ^G F): the environment term must be
    # identically zero (free space), which is what this residual checks.
    residual = out["F_r"] - sym["F_star_r"]
    book.identities.append(Identity(
        f"{tool.name}: environment cut G_{tool.name} is free space, ^G F_r = ^G F = 0 (P-I eqs. 19, 39)",
        identity_function(f"{tool.name}_environment", list(sym.values()), residual,
                          ca.fabs(sym["F_star_r"]) + 1),
        ctx.sampler(list(sym.values()), tool.name)))  # fmt: skip
    book.boundary.append(f"G_{tool.name}: environment of {tool.name} in free space: ^G F_r = ^G F = 0, p = 0")
    add_rigid_body_checks(ctx, book, tool, model, "K_O")
    return book


def cut_identity(ctx, cut):
    """At the fixed cut to the parent: ``e_P^T U (F_r - F) = e_O^T (F_r - F) = p[cut]``
    since ``e_O = U^T e_P`` through the fixed placement (no joint, so no port)."""
    from vdc_compose.proof_terms import Identity, call, identity_function, symbols_for

    child = cut.driven
    forward, backward = ctx.kernel(child, "forward"), ctx.kernel(child, "backward")
    fsym = symbols_for(forward, child)
    fout = call(forward, fsym)
    force_error = ca.SX.sym(f"{child}.force_error", 6)
    bsym = symbols_for(backward, child)
    shared = {k: fsym[k] for k in ("origin_rotation", "origin_translation")}
    # The force map to the parent is linear in F_r: feed it the force error directly.
    bout = call(backward, {**bsym, **shared, "F_star_r": force_error})
    lhs = (fsym["V_r_parent"] - fsym["V_parent"]).T @ bout["to_parent"]
    p_cut = (fout["V_r"] - fout["V"]).T @ bout["F_r"]
    free = [*fsym.values(), force_error]
    fn = identity_function(f"cut_{cut.name}", free, lhs - p_cut, ca.fabs(lhs) + ca.fabs(p_cut))
    return Identity(f"cut {cut.name}: e^T U (F_r - F) = p[{cut.name}] (fixed placement)", fn, ctx.sampler(free, child))


KIND = Kind("tool_object", "tool", "tool object fixed to a link, with a payload and a free-space environment cut",
            lambda tool, ctx: build(tool, ctx.prefix, ctx.dt), ledger, schema=Tool, cut_identity=cut_identity,
            pictures={"tool_object": ("#ead1dc", "box", False, "tool object")})
