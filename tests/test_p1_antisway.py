"""P-I's anti-sway experiment as P-I ran it (benchmarks/p1_antisway.py): the composed VDC
with P-I's anti-sway gain against P-I's baseline, the proportional tip controller, on the
grapple variant with its calibrated pin friction. Figures and sweeps in docs/results.md."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


def _benchmark():
    spec = importlib.util.spec_from_file_location("p1_antisway", REPO / "benchmarks" / "p1_antisway.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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


@pytest.mark.slow
@pytest.mark.parametrize("ramp", [1.8, 1.6])
def test_anti_sway_settles_as_p_i_within_10_percent(ramp):
    """P-I: with anti-sway the gripper settles in 3 s (1.8 s ramp) and 4 s (1.6 s)."""
    bench = _benchmark()
    run = bench.experiment(ramp, runs=("anti_sway",))["anti_sway"]
    paper = bench.PAPER[ramp]["anti_sway"]
    assert abs(run.settling_s - paper) <= 0.1 * paper, f"anti-sway settles in {run.settling_s:.2f} s"
