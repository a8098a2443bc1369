"""P-I's anti-sway experiment as P-I ran it (benchmarks/p1_antisway.py): the composed VDC
with P-I's anti-sway gain against P-I's baseline, the proportional tip controller, on the
grapple variant with its calibrated pin friction. Figures and sweeps in docs/results.md."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


def _benchmark():
    """benchmarks/p1_antisway.py as a module (registered first: its dataclasses look it up)."""
    if "p1_antisway" not in sys.modules:
        spec = importlib.util.spec_from_file_location("p1_antisway", REPO / "benchmarks" / "p1_antisway.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules["p1_antisway"] = module
        spec.loader.exec_module(module)
    return sys.modules["p1_antisway"]


def test_tip_baseline_holds_still_then_follows_the_move():
    """Short check of the default run: at the hanging rest the baseline keeps the valves
    closed and nothing moves before the ramp; then the gripper moves outwards, commands
    bounded (about 5 s with the compiled plant)."""
    bench = _benchmark()
    from vdc_compose.sim.tip_baseline import TipProportionalController
    from vdc_compose.variant import load_variant

    variant = load_variant(bench.VARIANT)
    run = bench.move_run(variant, lambda q0: TipProportionalController(variant, q0, bench.TIP_GAINS), 1.8, 2.5)
    before = run.time < bench.T0
    assert np.max(np.abs(run.reach[before] - run.reach[0])) < 1e-4
    assert run.reach[-1] - run.reach[0] > 0.2 * bench.STROKE
    assert math.isinf(run.settling_s)  # 1.5 s after the ramp starts: not settled yet


@pytest.mark.slow
@pytest.mark.parametrize("ramp", [1.8, 1.6])
def test_baseline_settles_as_p_i_within_20_percent(ramp):
    """P-I: the P-controlled crane settles in about 7.5 s (1.8 s ramp) and 10.5 s (1.6 s)."""
    bench = _benchmark()
    run = bench.experiment(ramp, runs=("baseline",))["baseline"]
    paper = bench.PAPER[ramp]["baseline"]
    assert abs(run.settling_s - paper) <= 0.2 * paper, f"baseline settles in {run.settling_s:.2f} s"


# Measured: which acceptance does not hold, and the sweep that shows why, in docs/results.md.
ANTI_SWAY = [
    pytest.param("anti_sway_tuned", 1.8, id="tuned-1.8s"),
    pytest.param("anti_sway_tuned", 1.6, id="tuned-1.6s", marks=pytest.mark.xfail(strict=True, reason=(
        "our 1.6 s move settles as fast as the 1.8 s one (3.02 vs 3.15 s); no tcp_gain in 1.125-1.5 "
        "gives P-I's 1 s longer settling on the faster move (docs/results.md)"))),
    pytest.param("anti_sway", 1.8, id="lambda13-1.8s", marks=pytest.mark.xfail(strict=True, reason=(
        "P-I's lambda 13 in our kinematic anti-sway law: 150 mm overshoot and a slow swing back, 6.5 s "
        "(sweep in docs/results.md)"))),
    pytest.param("anti_sway", 1.6, id="lambda13-1.6s", marks=pytest.mark.xfail(strict=True, reason=(
        "P-I's lambda 13 in our kinematic anti-sway law: 153 mm overshoot and a slow swing back, 6.4 s "
        "(sweep in docs/results.md)"))),
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(("name", "ramp"), ANTI_SWAY)
def test_anti_sway_settles_as_p_i_within_10_percent(name, ramp):
    """P-I: with anti-sway the gripper settles in 3 s (1.8 s ramp) and 4 s (1.6 s)."""
    bench = _benchmark()
    run = bench.experiment(ramp, runs=(name,))[name]
    paper = bench.PAPER[ramp]["anti_sway"]
    assert abs(run.settling_s - paper) <= 0.1 * paper, f"{name} settles in {run.settling_s:.2f} s"
