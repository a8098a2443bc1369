"""P-II's backlash experiment over slew-bearing friction and gap size (benchmarks/p2_backlash.py):
the composed VDC with the adaptive backlash inverse against the same controller with it off, on
the P-II rig (hiab033_backlash with the gripper and its load). Tables and reasons in
docs/results.md; the acceptance of issue 14 as slow tests, strict xfail with the measured
figure where it does not hold."""

from __future__ import annotations

import functools
import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _benchmark():
    if "p2_backlash" not in sys.modules:
        spec = importlib.util.spec_from_file_location("p2_backlash", REPO / "benchmarks" / "p2_backlash.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules["p2_backlash"] = module
        spec.loader.exec_module(module)
    return sys.modules["p2_backlash"]


def test_a_sweep_cell_is_the_shipped_file_with_its_plant_and_rate(tmp_path):
    """Short check of the default run: a cell's scenario is backlash_3s.yaml as shipped but for the
    gap, the bearing friction and (if given) the offsets' adaptation rate of the compensated run;
    the baseline keeps the inverse off and gets no rate."""
    from vdc_compose.scenario import load_scenario
    from vdc_compose.sim.scenario_run import _plant_options

    bench = _benchmark()
    shipped = load_scenario(REPO / "scenarios" / "backlash_3s.yaml")
    path = bench.scenario_file(tmp_path, 3.0, 50.0, 0.0054, [0.0, 2.0e3], 1.3)
    cell = load_scenario(path)
    assert cell.references == shipped.references and cell.metrics == shipped.metrics
    options = _plant_options(cell.runs()[0], cell)
    assert (options.backlash_true, options.bearing_coulomb, options.bearing_stribeck_ratio) == (0.0054, 50.0, 1.3)
    compensated, baseline = cell.runs()
    assert compensated.params["references.backlash_slew_rate_dt"] == pytest.approx(
        [0.0, 2.0e3 * 0.005**2 * 1e-3, 2.0e3 * 0.005**2 * 1e-3]
    )
    assert not baseline.backlash_inverse and "references.backlash_slew_rate_dt" not in baseline.params
    row = bench.row({"friction": 50.0, "gap": 0.0054, "ss_comp": 0.02, "ss_base": 0.04, "ss_last_comp": 0.02,
                     "ss_last_base": 0.04, "rmse_comp": 0.05, "rmse_base": 0.1, "learned": 0.0027,
                     "per_cycle": [1e-3, 2e-3, 2.5e-3, 2.7e-3], "theta": (1.0, 0.00135, -0.00135),
                     "peak": 0.0027})  # fmt: skip
    assert row.startswith("| 50 | 5.40 | 0.91 | 1.82 | 0.50 | 0.50 | 0.0500 | 0.1000 | 2.700 | 0.50 |")


def test_the_experiment_options_change_what_they_say_in_both_runs(tmp_path):
    """Short check of the default run: ``--switch`` sets eta_c's width and offset of both runs (the
    baseline's c_k is zeroed when it runs), ``--bearing-feedforward`` adds the bearing's Coulomb
    torque over u_p to both controllers' piston Coulomb friction, ``--encoder-counts`` the plant's
    encoder; nothing else of the shipped file changes."""
    from vdc_compose.scenario import load_scenario

    bench = _benchmark()
    shipped = load_scenario(REPO / "scenarios" / "backlash_3s.yaml")
    path = bench.scenario_file(tmp_path, 3.0, 130.0, 0.0, None, 1.3, (0.001, 0.003), True, 65536)
    cell = load_scenario(path)
    assert cell.references == shipped.references and cell.metrics == shipped.metrics
    assert cell.plant.sensors.encoder_counts == 65536 and cell.plant.backlash.gap == 0.0
    for run in cell.runs():
        assert run.params["references.backlash_slew_switch"] == [0.001, 0.003, 1000.0, 0.0005]
        coulomb = run.params["slew_actuator.friction"]
        assert coulomb[:2] == pytest.approx([1500.0 + 130.0 / 0.09] * 2) and coulomb[2:] == [2000.0, 2000.0]
        assert all(u >= v for u, v in zip(run.params["slew_actuator.friction_upper"], coulomb))
    assert bench.row({"friction": 130.0, "gap": 0.0, "ss_comp": 0.02, "ss_base": 0.04, "ss_last_comp": 0.02,
                      "ss_last_base": 0.04, "rmse_comp": 0.05, "rmse_base": 0.1, "learned": 0.016,
                      "per_cycle": [0.011, 0.014, 0.015, 0.016], "theta": (1.0, 0.0086, -0.0078),
                      "peak": 0.017}).endswith("| inf | 11.00, 14.00, 15.00, 16.00 | [1, 0.0086, -0.0078] | 17.00 |")


@pytest.fixture(scope="module")
def cells():
    """The sweep's cells, run once per test session on demand: (friction, gap) -> metrics."""
    bench = _benchmark()
    found: dict[tuple[float, float], dict] = {}

    def get(friction: float, gap: float) -> dict:
        if (friction, gap) not in found:
            found[friction, gap] = bench.cell(3.0, friction, gap, None, 1.3)
        return found[friction, gap]

    return get


FRICTIONS = (0.0, 50.0, 100.0, 300.0)
GAPS = (0.0027, 0.0054)
# Measured on backlash_3s.yaml (rate 1e5 of the file, docs/results.md): compensated / baseline steady
# state [counts] and RMSE [deg], learned gap c_r - c_l [mrad] after four cycles.
MEASURED = {
    (0.0, 0.0027): (0.44, 0.37, 0.0362, 0.0234, 0.868),
    (50.0, 0.0027): (0.28, 0.97, 0.0328, 0.0830, 5.783),
    (100.0, 0.0027): (0.82, 2.56, 0.0532, 0.1559, 12.486),
    (300.0, 0.0027): (7.25, 23.24, 0.1322, 0.5426, 19.444),
    (0.0, 0.0054): (1.03, 0.89, 0.0420, 0.0239, 1.803),
    (50.0, 0.0054): (0.36, 1.23, 0.0317, 0.0820, 5.025),
    (100.0, 0.0054): (0.86, 2.58, 0.0545, 0.1546, 12.345),
    (300.0, 0.0054): (7.06, 23.24, 0.1284, 0.5427, 19.817),
}


def _params(test: str):
    out = []
    for (friction, gap), (ss_c, ss_b, rmse_c, rmse_b, learned) in MEASURED.items():
        marks = []
        if test == "below" and not (ss_c < ss_b and rmse_c < rmse_b):
            marks = [pytest.mark.xfail(strict=True, reason=(
                f"frictionless bearing: eta_c(0) = 0.45 keeps 0.45 (c_r + c_l) of the asymmetric offsets in v_bc at "
                f"rest, steady state {ss_c} vs {ss_b} counts, and the offsets move with the error within the moves, "
                f"RMSE {rmse_c} vs {rmse_b} deg (docs/results.md)"))]  # fmt: skip
        if test == "gap" and not abs(learned / (gap * 1e3) - 1) <= 0.3:
            marks = [pytest.mark.xfail(strict=True, reason=(
                f"the offsets learn the friction's stop-short error, not the gap: {learned} mrad against "
                f"{gap * 1e3:g} mrad true, about the same for both gaps and with no gap at all "
                f"(test_without_a_gear_gap_the_offsets_learn_as_much_at_p_ii_friction, docs/results.md)"))]  # fmt: skip
        out.append(pytest.param(friction, gap, marks=marks, id=f"friction{friction:g}-gap{gap * 1e3:g}"))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("friction", "gap"), _params("below"))
def test_compensated_below_baseline_on_both_errors(cells, friction, gap):
    c = cells(friction, gap)
    assert c["ss_comp"] < c["ss_base"] and c["rmse_comp"] < c["rmse_base"], c


@pytest.mark.slow
@pytest.mark.parametrize(("friction", "gap"), _params("gap"))
def test_learned_gap_within_30_percent_of_the_true_gap(cells, friction, gap):
    c = cells(friction, gap)
    assert abs(c["learned"] / gap - 1) <= 0.3, c


@functools.cache
def _shipped(ramp: float) -> dict:
    """The shipped file as it is (P-II's friction, 130 N m; its gap and rate), through the sweep."""
    return _benchmark().cell(ramp, 130.0, 0.0027, None, 1.3)


# backlash_3s / backlash_6s as shipped: steady state compensated / baseline over every hold and
# over the last cycle's four (tests/golden/backlash_*/summary.json)
@pytest.mark.slow
@pytest.mark.parametrize("ramp", [
    pytest.param(3.0, marks=pytest.mark.xfail(strict=True, reason=(
        "over all 16 holds 0.0238 vs 0.1015 deg, 0.234x: the offsets take the first cycles to learn "
        "(last cycle 0.0138 deg, 0.136x; docs/results.md)"))),
    pytest.param(6.0, marks=pytest.mark.xfail(strict=True, reason=(
        "over all 16 holds 0.0252 vs 0.0936 deg, 0.269x: the offsets take the first cycles to learn "
        "(last cycle 0.0172 deg, 0.184x; docs/results.md)"))),
])  # fmt: skip
def test_steady_state_at_most_a_fifth_of_the_baseline_at_p_ii_friction(ramp):
    c = _shipped(ramp)
    assert c["ss_comp"] <= 0.2 * c["ss_base"], c


@pytest.mark.slow
@pytest.mark.parametrize("ramp", [3.0, 6.0])
def test_last_cycle_steady_state_at_most_a_fifth_of_the_baseline(ramp):
    """Once the offsets have converged (the fourth cycle), as P-II compares after its adaptation."""
    c = _shipped(ramp)
    assert c["ss_last_comp"] <= 0.2 * c["ss_last_base"], c
    assert 0.08 <= c["ss_base"] <= 0.12  # the friction gives P-II's baseline, about 0.1 deg


@functools.cache
def _experiment(friction: float, gap: float, switch: tuple[float, float] | None = None) -> dict:
    """A cell of the experiments in docs/results.md (3 s file, the file's rate), compiled plant."""
    return _benchmark().cell(3.0, friction, gap, None, 1.3, switch, plant="compiled")


@pytest.mark.slow
def test_without_a_gear_gap_the_offsets_learn_as_much_at_p_ii_friction():
    """The experiment behind the learned-gap xfails: at 130 N m with no gear gap at all the offsets
    learn 16.4 mrad (15.4 with the 2.7 mrad gap) and the compensation still takes the steady state
    to 0.20x the baseline: it compensates the bearing's stop-short, not a gap (docs/results.md)."""
    none, gap = _experiment(130.0, 0.0), _experiment(130.0, 0.0027)
    assert none["learned"] > 0.010, none
    assert abs(none["learned"] - gap["learned"]) < 0.5 * 0.0027, (none, gap)
    assert none["ss_comp"] <= 0.25 * none["ss_base"], none


@pytest.mark.slow
def test_with_no_offset_at_rest_the_frictionless_steady_state_is_the_baseline():
    """At 0 N m the compensated run rests farther off than the baseline because eta_c(0) = 0.45 keeps
    0.45 (c_r + c_l) in v_bc at rest; with eta_c(0) = 0.002 (P-II eq. 51: no offset at rest, both
    runs) the offsets end near zero and the steady state is the baseline's (1.01x), while within
    the moves they still rise to about 2 mrad with the tracking error and the RMSE stays above the
    baseline's (docs/results.md)."""
    c = _experiment(0.0, 0.0027, (0.001, 0.003))
    assert c["learned"] < 2e-4 and c["peak"] > 1e-3, c
    assert 0.95 <= c["ss_comp"] / c["ss_base"] <= 1.05, c
    assert c["rmse_comp"] > c["rmse_base"], c


def test_the_drive_side_experiment_restores_the_plant_and_the_sensors():
    """Short check of the default run: ``--drive-side-position`` patches the compiled geared plant's
    sensed channels and the run's sensor options only while it lasts."""
    import vdc_compose.sim.scenario_run as scenario_run
    from vdc_compose.sim.compiled_gear_backlash import CompiledGearBacklashPlant

    bench = _benchmark()
    options, channels = scenario_run.SensorOptions, getattr(CompiledGearBacklashPlant, "sensed_channels", None)
    with bench.drive_side_position():
        assert scenario_run.SensorOptions(encoder_counts=16384).ideal
        assert "sensed_channels" in CompiledGearBacklashPlant.__dict__
    assert scenario_run.SensorOptions is options
    assert getattr(CompiledGearBacklashPlant, "sensed_channels", None) is channels


@pytest.mark.slow
def test_on_the_drive_side_the_learned_gap_grows_with_the_true_gap_over_an_offset():
    """The one experiment where the law sees the clearance (docs/results.md): slew position read on the
    rack's side of the gap, 6 s file (the friction holds the rack on one flank), the bearing's Coulomb
    friction known, sharp switch: the learned gap grows 1.06 mrad per mrad of true gap (2.03 -> 7.75
    mrad for 0 -> 5.4) over the 2 mrad it learns with no gap."""
    bench = _benchmark()
    with bench.drive_side_position():
        none, wide = (bench.cell(6.0, 130.0, gap, None, 1.3, (0.001, 0.003), True, plant="compiled")
                      for gap in (0.0, 0.0054))  # fmt: skip
    slope = (wide["learned"] - none["learned"]) / 0.0054
    assert 0.8 <= slope <= 1.3, (none, wide)
    assert none["learned"] > 1e-3, none
