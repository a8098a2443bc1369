"""A CasADi-generated RNEA of the same arm, for side-by-side step timing (``bench``).

Classical recursive Newton-Euler (Featherstone, ch. 5 in classical-acceleration form)
with the nominal parameters baked in as constants: the lean reference a hand-tuned
inverse-dynamics routine would be. It shares no code with the VDC kernels beyond the
rotation helpers, so it also serves as a second, independent inverse-dynamics check.
"""

from __future__ import annotations

import casadi as ca
import jinja2
import numpy as np

from vdc_compose.codegen.kernels import generate_subsystem_source
from vdc_compose.derive import Derivation
from vdc_compose.subsystems.rigid_link import joint_transform
from vdc_compose.symbolic.spatial import rot_rpy, skew


def rnea_function(derivation: Derivation) -> ca.Function:
    """``tau = RNEA(q, dq, ddq)`` with gravity, joints in the variant's link order."""
    variant = derivation.sog.variant
    links = derivation.sog.links_root_to_leaf()
    n = len(links)
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    base = variant.base.name
    omega = {base: ca.DM.zeros(3)}
    alpha = {base: ca.DM.zeros(3)}
    accel = {base: -ca.DM(variant.base.gravity)}  # gravity as an upward base acceleration
    rot, pos, force, moment = {}, {}, {}, {}
    for i, link in enumerate(links):
        rotation0 = rot_rpy(ca.DM(link.joint.origin.rpy))
        r, p = joint_transform(link, q[i], ca.SX(rotation0), ca.SX(ca.DM(link.joint.origin.xyz)))
        axis = ca.DM(link.joint.axis)
        w_p, a_p, al_p = omega[link.parent], accel[link.parent], alpha[link.parent]
        w = r.T @ w_p
        al = r.T @ al_p
        a = r.T @ (a_p + ca.cross(al_p, p) + ca.cross(w_p, ca.cross(w_p, p)))
        if link.joint.type == "revolute":
            al = al + ca.cross(w, axis * dq[i]) + axis * ddq[i]
            w = w + axis * dq[i]
        else:
            a = a + 2 * ca.cross(w, axis * dq[i]) + axis * ddq[i]
        omega[link.name], alpha[link.name], accel[link.name] = w, al, a
        rot[link.name], pos[link.name] = r, p
        m = link.inertial.mass
        c = ca.DM(link.inertial.com)
        inertia_origin = ca.DM(np.array(link.inertial.inertia)) - m * (skew(c) @ skew(c))
        force[link.name] = m * (a + ca.cross(al, c) + ca.cross(w, ca.cross(w, c)))
        moment[link.name] = inertia_origin @ al + ca.cross(w, inertia_origin @ w) + m * ca.cross(c, a)
    tau = [None] * n
    for i in reversed(range(n)):
        link = links[i]
        axis = ca.DM(link.joint.axis)
        f, nm = force[link.name], moment[link.name]
        tau[i] = axis.T @ (nm if link.joint.type == "revolute" else f)
        if link.parent != base:
            r, p = rot[link.name], pos[link.name]
            force[link.parent] = force[link.parent] + r @ f
            moment[link.parent] = moment[link.parent] + r @ nm + ca.cross(p, r @ f)
    return ca.Function(
        f"{derivation.prefix}_rnea", [q, dq, ddq], [ca.vertcat(*tau)], ["q", "dq", "ddq"],
        ["tau"], {"cse": True},
    )  # fmt: skip


def bench_files(derivation: Derivation, env: jinja2.Environment, context: dict) -> dict[str, str]:
    """``bench/``: the RNEA kernel and the timing harness (not needed on a PLC)."""
    prefix = derivation.prefix
    source, header = generate_subsystem_source(
        f"{prefix}_rnea", [rnea_function(derivation)], f"{prefix}_config.h"
    )
    links = derivation.sog.links_root_to_leaf()
    joints = []
    for link in links:
        lim = link.joint.limits
        joints.append({"name": link.joint.name, "lower": lim.lower, "upper": lim.upper,
                       "velocity": lim.velocity})  # fmt: skip
    pressures = [s.c_name for s in derivation.sensors if s.name.startswith(("p_a.", "p_b."))]
    bench = env.get_template("bench_main.c.j2").render(
        {**context, "joints": joints, "pressure_fields": pressures,
         "supply": derivation.sog.variant.hydraulics.supply_pressure,
         "tank": derivation.sog.variant.hydraulics.tank_pressure}
    )  # fmt: skip
    return {
        f"bench/{prefix}_rnea.c": source,
        f"bench/{prefix}_rnea.h": header,
        "bench/bench_main.c": bench,
    }
