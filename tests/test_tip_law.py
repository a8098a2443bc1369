"""P-I's tip baseline in C (sim/loop_block.c ``vdc_tip_law``, sim/block_loop.TipLaw) against
its reference, the Python ``TipProportionalController`` (sim/tip_baseline.py): the valve
commands on random poses, with the pseudo-inverse rank-deficient too, a closed-loop run in C
blocks against the Python loop, and the TCP path of a run by the same C forward kinematics
against Pinocchio's.

Tolerances: the C law computes the kinematics and the 3 x 3 pseudo-inverse by its own
operations (Pinocchio and LAPACK's SVD in the reference), so the commands agree to rounding,
|du| <= 1e-12 (measured: 1e-13 to 4e-13); over a closed-loop run the joints agree to
1e-10 rad or m (measured on the 20 s anti_sway_1_8s baseline run: 3.7e-14 rad, commands
6e-16, pressures 7e-6 Pa of 2e7) and the metrics to a relative 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import VARIANTS

from vdc_compose.sim.block_loop import TipLaw
from vdc_compose.sim.tip_baseline import TipProportionalController
from vdc_compose.variant import load_variant

COMMAND_ATOL = 1e-12
Q_ATOL = 1e-10
METRIC_RTOL = 1e-9
GAINS = {"lift": 2.0, "tilt": 1.0, "telescope": 3.0}  # the anti-sway scenarios' baseline gains
REST = np.array([0.0, 0.8, -1.7, 0.3, 0.9, 0.0])


def _random_commands(controller: TipProportionalController, law: TipLaw, rest: np.ndarray, samples: int = 300):
    rng = np.random.default_rng(13)
    x_rest = controller.kinematics.tcp(rest)
    worst, moved = 0.0, 0
    for _ in range(samples):
        q = rest + rng.normal(0.0, 0.4, rest.size)
        x_d = x_rest + rng.normal(0.0, 0.05, 3)
        expected = controller(q, None, None, x_d, None, None)[0]
        got = law.command(q, x_d)
        worst = max(worst, float(np.max(np.abs(expected - got))))
        moved += int(np.any(np.abs(expected) > 1e-3) and np.any(np.abs(expected) < 1.0))
    return worst, moved


@pytest.mark.parametrize("name, rest", [("hiab033_grapple", REST), ("hiab033_telescope", REST[:4])])
def test_c_law_gives_the_python_commands(name, rest):
    """The grapple (tip = pivot of the passive chain) and the telescope (tip = TCP, with its
    offset from the gripper frame): the same saturated commands on random poses and targets."""
    variant = load_variant(VARIANTS / f"{name}.yaml")
    controller = TipProportionalController(variant, rest, GAINS, default_gain=5.0)
    worst, moved = _random_commands(controller, TipLaw(controller.law_data()), rest)
    assert worst <= COMMAND_ATOL
    assert moved > 100  # most samples unsaturated and non-zero: the comparison sees the law


def test_c_law_cuts_the_rank_deficient_directions_as_lstsq():
    """Only lift and tilt actuated (a planar arm in a 3-D tip error): J W^-1 J^T has rank 2;
    both take the least-squares minimum-norm solution (lstsq's rcond 1e-12 in both)."""
    variant = load_variant(VARIANTS / "hiab033_grapple.yaml")
    controller = TipProportionalController(variant, REST, GAINS, default_gain=5.0)
    kin = controller.kinematics
    kin.active = [1, 2]
    controller.weights = np.array([2.0, 1.0])
    controller._w_inv = np.diag(1.0 / controller.weights)
    law = TipLaw(controller.law_data())
    worst, moved = _random_commands(controller, law, REST)
    assert worst <= COMMAND_ATOL and moved > 100
    q = REST.copy()
    x_d = kin.tcp(REST) + np.array([0.0, 0.05, 0.0])  # out of the arm's plane: nothing to do
    assert np.allclose(law.command(q, x_d), 0.0, atol=1e-12)


def test_c_law_refuses_short_inputs():
    variant = load_variant(VARIANTS / "hiab033_grapple.yaml")
    law = TipLaw(TipProportionalController(variant, REST, GAINS).law_data())
    with pytest.raises(ValueError, match="6 joint positions"):
        law.command(REST[:3], np.zeros(3))


SCENARIO = """name: tip_law_short
duration_s: 2.5
initial_q: {slew: 0.0, lift: 0.8, tilt: -1.7, telescope: 0.3}
initial_tcp:
  p: {x: 3.4, z: -0.3}
  solve: [lift, tilt]
references:
  tcp_waypoints:
    relative: true
    points:
      - {t: 0.3}
      - {t: 1.8, p: {x: 0.3, y: 0.1}}
controllers:
  - kind: p_tip_baseline
    name: baseline
    gains: {lift: 2.0, tilt: 1.0, telescope: 3.0}
    default_gain: 5.0
metrics: [sway_peak_deg]
"""


def test_block_loop_runs_the_tip_baseline_in_c_as_the_python_loop(tmp_path, monkeypatch):
    """The block loop takes the C law (the Python controller is never called back) and its
    trace is the Python loop's within the stated tolerances."""
    from vdc_compose import pipeline
    from vdc_compose.sim import scenario_run
    from vdc_compose.sim.closed_loop import LOOP_KIND

    path = tmp_path / "tip_law_short.yaml"
    path.write_text(SCENARIO)
    calls = {"python": 0}
    original = scenario_run._TipLoop.__call__

    def counted(self, *args):
        calls["python"] += 1
        return original(self, *args)

    monkeypatch.setattr(scenario_run._TipLoop, "__call__", counted)
    results = {}
    for kind in ("python", "auto"):
        calls["python"] = 0
        token = LOOP_KIND.set(kind)
        try:
            results[kind] = pipeline.simulate(VARIANTS / "hiab033_grapple.yaml", path).result
        finally:
            LOOP_KIND.reset(token)
        results[f"{kind}_calls"] = calls["python"]
    assert results["python_calls"] == 2500 and results["auto_calls"] == 0
    reference, fast = results["python"].runs["baseline"], results["auto"].runs["baseline"]
    assert np.max(np.abs(reference.u)) > 0.05  # the move drives the valves
    assert np.max(np.abs(reference.q - fast.q)) <= Q_ATOL
    assert np.max(np.abs(reference.u - fast.u)) <= Q_ATOL
    assert np.array_equal(reference.q_d, fast.q_d) and np.array_equal(reference.status, fast.status)
    for name, value in results["python"].metrics.items():
        assert abs(results["auto"].metrics[name] - value) <= METRIC_RTOL * abs(value) + 1e-15, name


@pytest.mark.parametrize("name", ["hiab033_grapple", "hiab033_telescope", "hiab033_arm", "hiab033_wrist"])
def test_tcp_path_in_c_is_pinocchios(name):
    """A run's TCP path (scenario_run._tcp_path) by the C forward kinematics, against
    Pinocchio's (TcpKinematics.positions, the reference) on random poses: within 1e-12 m
    (measured 4e-16 to 1.3e-15)."""
    from vdc_compose.sim.kinematics import TcpKinematics

    variant = load_variant(VARIANTS / f"{name}.yaml")
    reference = variant.reference
    link = getattr(reference, "tcp_link", None) or variant.links[-1].name
    offset = tuple(getattr(reference, "tcp_offset", (0.1, -0.2, 0.3)))
    kinematics = TcpKinematics(variant, link, offset)
    qs = np.random.default_rng(7).normal(0.0, 0.6, (400, len(variant.links)))
    expected = kinematics.positions(qs)
    assert np.max(np.abs(kinematics.path(qs) - expected)) <= 1e-12
    assert np.ptp(expected, axis=0).max() > 0.5  # the poses move the TCP
