"""Valve-controlled cylinder driving one joint through a transmission (one subsystem).

One ``control`` kernel per actuator: transmission (transmissions.py), then the
hydraulic control law and valve inverse (hydraulic_cylinder.py), then the projected
adaptation steps of the friction and cylinder parameter groups.
"""

from __future__ import annotations

import casadi as ca

from vdc_compose.subsystems import adaptation, hydraulic_cylinder
from vdc_compose.subsystems.protocol import (
    Kernel,
    OutputCopy,
    Ref,
    Signal,
    StateCommit,
    StateVar,
    StatusFlag,
    SubsystemModel,
    ref_buffer,
    ref_param,
    ref_signal,
    ref_state,
)
from vdc_compose.subsystems.transmissions import TRANSMISSIONS
from vdc_compose.variant.schema import Hydraulics, Link

SHARED_SENSORS = (("p_s", "supply pressure"), ("p_t", "tank pressure"))


def build(actuator, link: Link, hydraulics: Hydraulics, prefix: str, dt: float,
          filter_hz: float) -> SubsystemModel:
    name, joint = actuator.name, actuator.joint
    transmission = TRANSMISSIONS[actuator.kind]
    model = SubsystemModel(name, actuator.kind)
    model.params += transmission.params(actuator)
    model.params += hydraulic_cylinder.parameters(
        actuator.cylinder, actuator.valve, actuator.control, hydraulics, dt, filter_hz
    )
    model.state += [
        adaptation.adaptation_state("friction", 4, "piston friction parameters"),
        adaptation.adaptation_state("cylinder", 3, "cylinder parameters [1/beta, A_a, A_b]"),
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
    arg("dq_r", ref_buffer(link.name, "dq_r"))
    arg("ddq_r", ref_buffer(link.name, "ddq_r"))
    arg("tau_r", ref_buffer(link.name, "tau_r"))
    arg("p_a", ref_signal("sensor", f"p_a.{name}"))
    arg("p_b", ref_signal("sensor", f"p_b.{name}"))
    arg("p_s", ref_signal("sensor", "p_s"))
    arg("p_t", ref_signal("sensor", "p_t"))
    arg("primed", Ref("state", "", "primed"))
    arg("f_pr_previous", ref_state(name, "f_pr_previous"))
    arg("df_pr_previous", ref_state(name, "df_pr_previous"))
    adaptive = {"friction", "cylinder"}
    for param in model.params:
        if param.name in adaptive:
            arg(param.name, Ref("adaptive", name, param.name, param.size))
        else:
            arg(param.name, ref_param(name, param.name, param.size))

    motion = transmission.motion(sym)
    out = hydraulic_cylinder.control_law(motion, sym)
    result_sizes = {"flags": 4, "friction_next": 4, "cylinder_next": 3}
    results = [(key, ref_buffer(name, key, result_sizes.get(key, 1))) for key in out]
    function = ca.Function(
        f"{prefix}_{name}_control",
        [sym[k] for k, _ in args],
        [out[k] for k, _ in results],
        [k for k, _ in args],
        [k for k, _ in results],
        {"cse": True},
    )
    model.kernels.append(Kernel("control", function, tuple(r for _, r in args),
                                tuple(r for _, r in results)))  # fmt: skip
    model.commits += [
        StateCommit(ref_state(name, "friction_hat", 4), ref_buffer(name, "friction_next", 4)),
        StateCommit(ref_state(name, "cylinder_hat", 3), ref_buffer(name, "cylinder_next", 3)),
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
    for i, pname in enumerate(hydraulic_cylinder.FRICTION_NAMES):
        model.outputs.append(OutputCopy(
            Signal(f"theta_hat.{name}.{pname}", "N, N s/m", f"adapted friction {pname}"),
            ref_buffer(name, "friction_next", 4), i))  # fmt: skip
    for i, pname in enumerate(hydraulic_cylinder.CYLINDER_NAMES):
        model.outputs.append(OutputCopy(
            Signal(f"theta_hat.{name}.{pname}", "1/Pa, m^2", f"adapted cylinder {pname}"),
            ref_buffer(name, "cylinder_next", 3), i))  # fmt: skip
    return model
