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
from vdc_compose.kinds.rigid_link import joint_transform
from vdc_compose.symbolic.rigid_body import SpatialInertia, inertial_parameters
from vdc_compose.symbolic.spatial import rot_rpy, skew
from vdc_compose.urdf import to_urdf


def rnea_function(derivation: Derivation, parametric: bool = False) -> ca.Function:
    """``tau = RNEA(q, dq, ddq)`` with gravity, joints in the variant's link order.

    With ``parametric`` the inertial parameters (13 per link, as in the controller), the
    joint placements and gravity are run-time inputs, like the controller's parameters;
    otherwise they are baked in as constants.
    """
    variant = derivation.sog.variant
    links = derivation.sog.links_root_to_leaf()
    n = len(links)
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    theta = ca.SX.sym("theta", 13 * n)
    rotations, translations = ca.SX.sym("origin_rotation", 9 * n), ca.SX.sym("origin_translation", 3 * n)
    gravity = ca.SX.sym("gravity", 3)
    base = variant.base.name
    omega = {base: ca.DM.zeros(3)}
    alpha = {base: ca.DM.zeros(3)}
    # gravity as an upward base acceleration
    accel = {base: -gravity if parametric else -ca.DM(variant.base.gravity)}
    rot, pos, force, moment = {}, {}, {}, {}
    for i, link in enumerate(links):
        if parametric:
            rotation0 = ca.reshape(rotations[9 * i : 9 * i + 9], 3, 3)
            origin = translations[3 * i : 3 * i + 3]
        else:
            rotation0 = ca.SX(rot_rpy(ca.DM(link.joint.origin.rpy)))
            origin = ca.SX(ca.DM(link.joint.origin.xyz))
        r, p = joint_transform(link, q[i], rotation0, origin)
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
        if parametric:
            body = SpatialInertia.from_theta(theta[13 * i : 13 * i + 13])
            m, mc, inertia_origin = body.mass, body.first_moment, body.inertia_origin
        else:
            m = link.inertial.mass
            c = ca.DM(link.inertial.com)
            mc = m * c
            inertia_origin = ca.DM(np.array(link.inertial.inertia)) - m * (skew(c) @ skew(c))
        force[link.name] = m * a + ca.cross(al, mc) + ca.cross(w, ca.cross(w, mc))
        moment[link.name] = inertia_origin @ al + ca.cross(w, inertia_origin @ w) + ca.cross(mc, a)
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
    if parametric:
        return ca.Function(
            f"{derivation.prefix}_rnea_param", [q, dq, ddq, theta, rotations, translations, gravity],
            [ca.vertcat(*tau)],
            ["q", "dq", "ddq", "theta", "origin_rotation", "origin_translation", "gravity"],
            ["tau"], {"cse": True},
        )  # fmt: skip
    return ca.Function(
        f"{derivation.prefix}_rnea", [q, dq, ddq], [ca.vertcat(*tau)], ["q", "dq", "ddq"],
        ["tau"], {"cse": True},
    )  # fmt: skip


def _c(value: float) -> str:
    return repr(float(value))


def _pool_rules(derivation: Derivation, joints: list[str], outputs: set[str]) -> tuple[list, list, list]:
    """How the harness fills each sensor and reference of a pool sample, by signal name:
    joints inside their limits, chambers between tank and supply, Cartesian position
    references at the TCP of the pose (read from the controller's ``x.*`` outputs), other
    references small, other sensors (platform motion, spring) at rest or near it."""
    hydraulics = derivation.sog.variant.hydraulics
    p_s, p_t = hydraulics.supply_pressure, hydraulics.tank_pressure
    index = {name: i for i, name in enumerate(joints)}
    sensors, references, tcp = [], [], []
    for signal in derivation.sensors:
        head, _, tail = signal.name.partition(".")
        if head in ("q", "dq") and tail in index:
            value = f"{head}[k][{index[tail]}]"
        elif head in ("p_a", "p_b"):
            value = f"uniform({_c(p_t + 0.1 * (p_s - p_t))}, {_c(p_s - 0.1 * (p_s - p_t))})"
        elif signal.name in ("p_s", "p_t"):
            value = _c(p_s if signal.name == "p_s" else p_t)
        elif head == "x_sp":
            value = "uniform(-0.004, 0.004)"
        elif head == "dx_sp":
            value = "uniform(-0.05, 0.05)"
        else:
            value = "0.0"
        sensors.append({"field": signal.c_name, "value": value})
    for signal in derivation.references:
        head, _, tail = signal.name.partition(".")
        if head == "q_d" and tail in index:
            value = f"q[k][{index[tail]}] + uniform(-0.01, 0.01)"
        elif head == "dq_d" and tail in index:
            value = f"dq[k][{index[tail]}] + uniform(-0.05, 0.05)"
        elif head == "ddq_d" and tail in index:
            value = f"ddq[k][{index[tail]}]"
        else:
            value = "uniform(-0.01, 0.01)"
        if head == "x_d" and f"x.{tail}" in outputs:
            tcp.append({"field": signal.c_name, "output": f"x.{tail}".replace(".", "_")})
        references.append({"field": signal.c_name, "value": value})
    return sensors, references, tcp


def bench_files(derivation: Derivation, env: jinja2.Environment, context: dict) -> dict[str, str]:
    """``bench/``: the RNEA kernel and the timing harness (not needed on a PLC)."""
    prefix = derivation.prefix
    source, header = generate_subsystem_source(
        f"{prefix}_rnea", [rnea_function(derivation), rnea_function(derivation, parametric=True)],
        f"{prefix}_config.h",
    )
    links = derivation.sog.links_root_to_leaf()
    joints = []
    for link in links:
        lim = link.joint.limits
        joints.append({"name": link.joint.name, "lower": lim.lower, "upper": lim.upper,
                       "velocity": lim.velocity})  # fmt: skip
    outputs = [o.name for o in context["outputs"]]
    sensors, references, tcp = _pool_rules(derivation, [j["name"] for j in joints], set(outputs))
    theta = np.concatenate([inertial_parameters(link.inertial.mass, link.inertial.com, link.inertial.inertia)
                            for link in links])  # fmt: skip
    rotation = np.concatenate([np.array(rot_rpy(ca.DM(link.joint.origin.rpy)).full()).flatten(order="F")
                               for link in links])  # fmt: skip
    translation = [x for link in links for x in link.joint.origin.xyz]
    gravity = getattr(derivation.sog.variant.base, "gravity", (0.0, 0.0, -9.81))
    adapt_fields = [f"{m.name}.{p.name}" for m in derivation.subsystems for p in m.params
                    if p.name.endswith("_adapt") and p.size == 1]  # fmt: skip
    bench = env.get_template("bench_main.c.j2").render(
        {**context, "joints": joints, "links": [link.name for link in links],
         "sensor_rules": sensors, "reference_rules": references, "tcp_rules": tcp,
         "adapt_fields": adapt_fields, "checksum_output": context["outputs"][0].c_name,
         "theta": ", ".join(map(_c, theta)), "rotation": ", ".join(map(_c, rotation)),
         "translation": ", ".join(map(_c, translation)), "gravity": ", ".join(map(_c, gravity))}
    )  # fmt: skip
    return {
        f"bench/{prefix}_rnea.c": source,
        f"bench/{prefix}_rnea.h": header,
        "bench/bench_main.c": bench,
        f"bench/{prefix}.urdf": to_urdf(derivation.sog.variant),  # for a native Pinocchio RNEA beside ours
    }
