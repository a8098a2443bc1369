"""Required accelerations of a chain of passive joints from its force constraint (P-I eq. 46).

A passive joint has no actuator, so its required torque must vanish,
``0 = z^T ^B F_r`` (P-I eqs. 26, 46). With the passive links' required velocities equal to
their measured ones (``qdot_r = qdot``, rigid_link.required_joint_motion) the required
net forces of the chain are affine in the passive joints' required accelerations
``qddot_r``; this kernel solves the constraint for them: the free swing of the chain
under the required motion of its root, the model's estimate of the passive
accelerations (exact for frictionless pins and a matching model, P-I Assumption 1). The
links' own kernels are called, not re-derived, so the constraint holds for exactly the
forces they compute.
"""

from __future__ import annotations

import dataclasses

import casadi as ca

from vdc_compose.kinds.model import Kernel, SubsystemModel, kernel_function, ref_buffer
from vdc_compose.kinds.protocol import EntryError


def chains(variant, links) -> list[list]:
    """Maximal chains of passive links, root first, each hanging from an actuated link or
    the base; a passive link with an actuated descendant is refused."""
    by_parent: dict[str, list] = {}
    for link in links:
        by_parent.setdefault(link.parent, []).append(link)
    out = []
    for link in links:
        if not link.joint.passive or any(l.name == link.parent and l.joint.passive for l in links):
            continue
        chain, current = [link], link
        while True:
            children = by_parent.get(current.name, [])
            if not children:
                break
            index = next(i for i, l in enumerate(variant.links) if l.name == children[0].name)
            if len(children) > 1 or not children[0].joint.passive:
                raise EntryError(("links", index, "joint", "passive"),
                                    f"link '{children[0].name}' hangs from the passive joint of '{current.name}'; "
                                    "a passive chain must be a single line of passive joints (with an optional "
                                    "tool at its end)")  # fmt: skip
            current = children[0]
            chain.append(current)
        out.append(chain)
    return out


def kernel(chain, link_models, tool_model, prefix: str) -> Kernel:
    """The constraint solve for one chain; its results feed the links' ``ddq_r``."""
    first = chain[0]
    models = {m.name: m for m in link_models}
    forward = {link.name: _role(models[link.name], "forward") for link in chain}
    backward = {link.name: _role(models[link.name], "backward") for link in chain}
    inputs: list[tuple[str, ca.SX, object]] = []

    def symbol(owner_kernel: Kernel, name: str, tag: str):
        f = owner_kernel.function
        i = [f.name_in(k) for k in range(f.n_in())].index(name)
        sym = ca.SX.sym(f"{tag}_{name}", f.size1_in(i))
        inputs.append((f"{tag}_{name}", sym, owner_kernel.args[i]))
        return sym

    first_forward = forward[first.name]
    parent = {n: symbol(first_forward, n, "root") for n in ("V_parent", "V_r_parent", "dV_r_parent", "g_up_parent")}
    accelerations = ca.SX.sym("ddq", len(chain))
    kinematics, outs = parent, {}
    for i, link in enumerate(chain):
        kf = forward[link.name]
        given = {"V_parent": kinematics["V_parent"], "V_r_parent": kinematics["V_r_parent"],
                 "dV_r_parent": kinematics["dV_r_parent"], "g_up_parent": kinematics["g_up_parent"]}  # fmt: skip
        for name in [kf.function.name_in(k) for k in range(kf.function.n_in())]:
            if name in given or name in ("dq_r", "ddq_r"):
                continue
            given[name] = symbol(kf, name, link.name)
        given["dq_r"], given["ddq_r"] = given["dq"], accelerations[i]
        outs[link.name] = kf.function.call(given)
        o = outs[link.name]
        kinematics = {"V_parent": o["V"], "V_r_parent": o["V_r"], "dV_r_parent": o["dV_r"], "g_up_parent": o["g_up"]}
    child_sum = ca.SX.zeros(6)
    if tool_model is not None:
        tf, tb = _role(tool_model, "forward"), _role(tool_model, "backward")
        given = dict(kinematics)
        for name in [tf.function.name_in(k) for k in range(tf.function.n_in())]:
            if name not in given:
                given[name] = symbol(tf, name, tool_model.name)
        tool_out = tf.function.call(given)
        back_in = {"F_star_r": tool_out["F_star_r"], "origin_rotation": given["origin_rotation"],
                   "origin_translation": given["origin_translation"]}  # fmt: skip
        child_sum = tb.function.call(back_in)["to_parent"]
    torques = [None] * len(chain)
    for i in reversed(range(len(chain))):
        link = chain[i]
        kb, o = backward[link.name], outs[link.name]
        kf_inputs = {k: v for k, v in _named_symbols(inputs, link.name).items()}
        given = {"joint_rotation": o["joint_rotation"], "F_star_r": o["F_star_r"], "child_sum": child_sum,
                 "origin_rotation": kf_inputs["origin_rotation"],
                 "origin_translation": kf_inputs["origin_translation"]}  # fmt: skip
        if "q" in [kb.function.name_in(k) for k in range(kb.function.n_in())]:
            given["q"] = kf_inputs["q"]
        b = kb.function.call(given)
        torques[i], child_sum = b["tau_r"], b["to_parent"]
    tau = ca.vertcat(*torques)
    a = ca.jacobian(tau, accelerations)  # the chain's articulated inertia about its joints
    free = ca.substitute(tau, accelerations, ca.SX.zeros(len(chain)))
    solved = ca.solve(a, -free)  # P-I eq. 46: z^T F_r = 0 at every passive joint
    names = [n for n, _, _ in inputs]
    joints = [link.joint.name for link in chain]
    outputs = [solved[i] for i in range(len(chain))]
    function = kernel_function(f"{prefix}_{first.name}_passive_chain", [s for _, s, _ in inputs], outputs,
                               names, [f"ddq_r_{j}" for j in joints])  # fmt: skip
    results = tuple(ref_buffer(first.name, f"ddq_r_{j}") for j in joints)
    return Kernel("passive_chain", function, tuple(r for _, _, r in inputs), results)


def attach(variant, links, link_models, tool_model, prefix: str) -> dict[str, SubsystemModel]:
    """The link models that change: each chain's constraint solve inserted before its first
    link's forward kernel and the passive links' ``ddq_r`` wired to it (new models)."""
    models = {m.name: m for m in link_models}
    changed: dict[str, SubsystemModel] = {}
    for chain in chains(variant, links):
        tool = tool_model if tool_model is not None and variant.tool.parent == chain[-1].name else None
        solve = kernel(chain, [models[m.name] for m in link_models], tool, prefix)
        for link in chain:
            model = models[link.name]
            kernels = list(model.kernels)
            index = next(i for i, k in enumerate(kernels) if k.role == "forward")
            forward = kernels[index]
            names = [forward.function.name_in(i) for i in range(forward.function.n_in())]
            args = list(forward.args)
            args[names.index("ddq_r")] = ref_buffer(chain[0].name, f"ddq_r_{link.joint.name}")
            kernels[index] = dataclasses.replace(forward, args=tuple(args))
            if link.name == chain[0].name:
                kernels.insert(index, solve)
            models[link.name] = changed[link.name] = model.replace(kernels=tuple(kernels))
    return changed


def _named_symbols(inputs, tag: str) -> dict[str, ca.SX]:
    prefix = f"{tag}_"
    return {n[len(prefix):]: s for n, s, _ in inputs if n.startswith(prefix)}


def _role(model, role: str) -> Kernel:
    return next(k for k in model.kernels if k.role == role)
