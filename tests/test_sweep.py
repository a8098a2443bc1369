"""Sweeps on Dask distributed: a LocalCluster of two worker processes runs 2 variants x 2
scenarios x 3 samples into Parquet, resumes after an interruption with only the missing runs,
records a failing run without stopping, reproduces its draws and metrics; bad sweep files
exit 2 naming file, line and field."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pa = pytest.importorskip("pyarrow")
import pyarrow.dataset as ds  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

from vdc_compose.sweep import SweepError, load_sweep, sampling  # noqa: E402
from vdc_compose.sweep.run import execute_run, run_sweep, tasks  # noqa: E402
from vdc_compose.sweep.store import SweepFolderError  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
MODULES = REPO / "variants" / "modules"

# a second crane from the shipped modules with other link names (joints as the scenarios name them)
OTHER_CRANE = f"""
name: crane_b
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: 21.0e6, tank_pressure: 0.0}}
links:
  - {{include: {MODULES}/links/hiab033_column.yaml, name: mast}}
  - {{include: {MODULES}/links/hiab033_lift_boom.yaml, name: main_boom, parent: mast}}
  - {{include: {MODULES}/links/hiab033_tilt_boom.yaml, name: jib, parent: main_boom}}
actuators:
  - include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: {MODULES}/actuators/hiab033_lift_cylinder.yaml
  - include: {MODULES}/actuators/hiab033_tilt_cylinder.yaml
"""

SHORT = """
name: {name}
duration_s: 1.0
references:
  joint_waypoints:
    points:
      - {{t: 0.0, q: {{slew: 0.0, lift: 0.3, tilt: -0.5}}}}
      - {{t: 0.8, q: {start}}}
controllers: [vdc, p_baseline]
metrics: [rmse_deg, max_error_deg]
acceptance:
  - vdc.rmse_deg.lift < 0.5 * p_baseline.rmse_deg.lift
"""

# pressure noise ~ normal(300, 700) Pa: with seed 2, draw 2 is negative, so those runs fail
# (recorded: a validation error of the scenario's sensor options) and the others run; the
# sensor options leave the compiled plant alone (one plant per variant, built once)
SWEEP = f"""
name: small_spread
variants: [{REPO}/variants/hiab033_arm.yaml, crane_b.yaml]
scenarios: [short_lift.yaml, short_slew.yaml]
samples: 3
seed: 2
perturb:
  sensors.pressure_noise_std: {{normal: [300.0, 700.0]}}
  sensors.seed: {{integers: [1, 1000]}}
"""


def _write(folder: Path) -> Path:
    (folder / "crane_b.yaml").write_text(OTHER_CRANE)
    (folder / "short_lift.yaml").write_text(SHORT.format(name="short_lift", start="{lift: 0.4}"))
    (folder / "short_slew.yaml").write_text(SHORT.format(name="short_slew", start="{slew: 0.15, tilt: -0.4}"))
    (folder / "sweep.yaml").write_text(SWEEP)
    return folder / "sweep.yaml"


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The sweep interrupted (sample 0 never ran), then resumed, on one LocalCluster of two
    worker processes given as a scheduler address, kept up for the module's tests:
    (plan, folder, first, second, stamps, address)."""
    from dask.distributed import LocalCluster

    folder = tmp_path_factory.mktemp("sweep")
    plan = load_sweep(_write(folder))
    out = folder / "out"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        first = run_sweep(plan, out, scheduler=address, select=lambda task: task.sample.index != 0)
        stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.parquet")}
        (out / "runs" / ".crane_b__short_lift__000000.parquet.1234.tmp").write_bytes(b"half-written")  # killed
        second = run_sweep(plan, out, scheduler=address)
        yield plan, out, first, second, stamps, address


def test_table_has_a_row_per_run_with_every_column(swept):
    plan, out, first, second, *_ = swept
    table = pq.read_table(out / "results.parquet")
    assert table.num_rows == 2 * 2 * 3 == second.runs
    columns = set(table.column_names)
    fixed = {"sweep", "variant", "scenario", "sample", "passed", "acceptance", "error_type", "error", "wall_s",
             "run_hash", "variant_hash", "plant_hash", "scenario_hash", "controller_hash", "vdc_compose_version",
             "casadi_version", "param.sensors.pressure_noise_std", "param.sensors.seed"}  # fmt: skip
    assert fixed <= columns
    for run in ("vdc", "p_baseline"):
        for joint in ("slew", "lift", "tilt"):
            assert {f"metric.rmse_deg.{run}.{joint}", f"metric.max_error_deg.{run}.{joint}"} <= columns
    assert sorted(set(table["variant"].to_pylist())) == ["crane_b", "hiab033_arm"]
    assert sorted(set(table["scenario"].to_pylist())) == ["short_lift", "short_slew"]


def test_draws_are_reproducible_from_the_seed(swept):
    plan, out, *_ = swept
    rows = pq.read_table(out / "results.parquet").to_pylist()
    expected = {s.index: s.values for s in sampling.samples(plan.sweep)}
    for row in rows:
        values = expected[row["sample"]]
        assert row["param.sensors.pressure_noise_std"] == values["sensors.pressure_noise_std"]
        assert row["param.sensors.seed"] == values["sensors.seed"]
        if not row["error_type"]:
            assert row["sensor_seed"] == values["sensors.seed"]
    # common random numbers: the same draw for every variant and scenario; another seed, other draws
    assert len({(r["sample"], r["param.sensors.pressure_noise_std"]) for r in rows}) == 3
    assert len({r["worker"] for r in rows if r["worker"]}) == 2  # both worker processes ran runs
    other = plan.sweep.model_copy(update={"seed": 3})
    assert sampling.samples(other)[1].values != sampling.samples(plan.sweep)[1].values


def test_a_failing_run_is_recorded_and_the_others_finish(swept):
    _, out, _, second, *_ = swept
    rows = pq.read_table(out / "results.parquet").to_pylist()
    failed = [r for r in rows if r["error_type"]]
    assert failed and all(r["param.sensors.pressure_noise_std"] < 0 and r["sample"] == 2 for r in failed)
    assert all(r["error_type"] == "ValidationError" and "pressure_noise_std" in r["error"] for r in failed)
    assert all(r["metric.rmse_deg.vdc.lift"] is None and r["passed"] is None for r in failed)
    ok = [r for r in rows if not r["error_type"]]
    assert len(ok) == 8 and all(r["metric.rmse_deg.vdc.lift"] > 0 and r["passed"] is not None for r in ok)
    assert second.failed == len(failed) == 4
    traces = ds.dataset(out / "traces", partitioning="hive").to_table()
    assert len({(v, s, k) for v, s, k in zip(*(traces[c].to_pylist() for c in ("variant", "scenario", "sample")))}) == 8
    one = pq.read_table(out / "traces" / "variant=crane_b" / "scenario=short_lift" / "sample=1" / "part-0.parquet")
    assert one.num_rows == 2 * 1000 and {"q.lift", "q_d.lift", "u.lift_cylinder", "p_a.lift_cylinder"} <= set(
        one.column_names
    )


def test_resume_runs_only_the_missing_runs(swept):
    _, out, first, second, stamps, _ = swept
    assert (first.ran, first.skipped, first.runs) == (8, 0, 8)
    assert (second.ran, second.skipped, second.runs) == (4, 8, 12)
    for name, stamp in stamps.items():  # the finished runs were not written again
        assert (out / "runs" / name).stat().st_mtime_ns == stamp
    assert (out / "runs" / ".crane_b__short_lift__000000.parquet.1234.tmp").exists()  # not ours to delete
    again = run_sweep(load_sweep(out.parent / "sweep.yaml"), out, workers=1)
    assert (again.ran, again.skipped) == (0, 12)


def test_retry_failed_runs_only_the_failed_runs_again(swept):
    plan, out, *_, address = swept
    before = pq.read_table(out / "results.parquet").to_pylist()
    retried = run_sweep(plan, out, scheduler=address, retry_failed=True)
    assert (retried.ran, retried.skipped, retried.failed) == (4, 8, 4)
    after = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["error"] for r in after] == [r["error"] for r in before]


def test_a_run_again_gives_byte_identical_metrics(swept):
    plan, out, *_ = swept
    stored = {r["run_key"]: r for r in pq.read_table(out / "results.parquet").to_pylist()}
    task = next(t for t in tasks(plan) if t.key == "crane_b__short_slew__000001")
    row, _ = execute_run(task)  # in this process, not a worker: nothing but the seed is shared
    metrics = {k: v for k, v in row.items() if k.startswith("metric.")}
    assert metrics and all(stored[task.key][k] == v for k, v in metrics.items())


def test_an_unrelated_folder_is_refused(tmp_path):
    plan = load_sweep(_write(tmp_path))
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(SweepFolderError, match="not empty"):
        run_sweep(plan, tmp_path / "mine", workers=1)
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep me"
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["notes.txt"]


def test_grid_crossed_with_draws():
    from vdc_compose.sweep.schema import Sweep

    sweep = Sweep.model_validate({"name": "g", "variants": ["v.yaml"], "scenarios": ["s"], "samples": 4, "seed": 1,
                                  "perturb": {"links.lift_boom.mass": {"uniform": [300.0, 420.0]},
                                              "hydraulics.supply_pressure": {"grid": [18.0e6, 20.0e6]}}})  # fmt: skip
    drawn = sampling.samples(sweep)
    assert [s.index for s in drawn] == list(range(8))
    assert [s.values["hydraulics.supply_pressure"] for s in drawn] == [18.0e6] * 4 + [20.0e6] * 4
    masses = [s.values["links.lift_boom.mass"] for s in drawn]
    assert masses[:4] == masses[4:] and len(set(masses)) == 4 and all(300 <= m <= 420 for m in masses)


def test_the_issue_example_loads_as_written(tmp_path):
    (tmp_path / "variants").symlink_to(REPO / "variants")
    (tmp_path / "lift_boom_spread.yaml").write_text(ISSUE_EXAMPLE)
    plan = load_sweep(tmp_path / "lift_boom_spread.yaml")
    task = tasks(plan)[5]
    variant = sampling.perturbed_variant(task.variant, task.sample.values)
    lift_boom = next(link for link in variant.links if link.name == "lift_boom")
    assert lift_boom.inertial.mass == task.sample.values["links.lift_boom.mass"] != 307.30
    assert variant.hydraulics.supply_pressure == 20.0e6 and len(tasks(plan)) == 8


ISSUE_EXAMPLE = """name: lift_boom_spread
variants: [variants/hiab033_arm.yaml]
scenarios: [arm_tracking]
samples: 4
seed: 1
perturb:
  links.lift_boom.mass: {uniform: [300.0, 420.0]}
  hydraulics.supply_pressure: {grid: [18.0e6, 20.0e6]}
"""

BAD = [
    ("  links.boom.mass: {uniform: [300.0, 420.0]}", 7, "perturb.links.boom.mass", "'boom' is not in links"),
    ("  hydraulics.supply: {grid: [1.0e7]}", 7, "perturb.hydraulics.supply", "not a field"),
    ("  links.lift_boom.mass: {uniform: [420.0, 300.0]}", 7, "perturb.links.lift_boom.mass", "low < high"),
    ("  links.lift_boom.mass: {normal: [300.0, 0.0]}", 7, "perturb.links.lift_boom.mass", "must be > 0"),
    ("  links.lift_boom.mass: {beta: [1, 2]}", 7, "perturb.links.lift_boom.mass", "a perturbation is one of"),
    ("  links.lift_boom.mass: {grid: [300.0, -5.0]}", 7, "perturb.links.lift_boom.mass", "greater than 0"),
    ("  links.lift_boom.inertial: {grid: [1.0]}", 7, "perturb.links.lift_boom.inertial", "a group of values"),
    ("  plant.friction: {uniform: [0.8, 1.2]}", 7, "perturb.plant.friction", "not an option"),
    ("  sensors.seed: {uniform: [1, 9]}", 7, "perturb.sensors.seed", "is an integer"),
    ("  Links.Lift: {grid: [1.0]}", 7, "perturb.Links.Lift", "dotted lower-case"),
]


@pytest.mark.parametrize(("line", "number", "field", "message"), BAD, ids=[b[2] + ":" + b[3][:12] for b in BAD])
def test_bad_perturbations_exit_2_naming_file_line_field(tmp_path, line, number, field, message):
    (tmp_path / "variants").symlink_to(REPO / "variants")
    text = ISSUE_EXAMPLE.replace("  hydraulics.supply_pressure: {grid: [18.0e6, 20.0e6]}\n", "")
    text = text.replace("  links.lift_boom.mass: {uniform: [300.0, 420.0]}", line)
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(SweepError) as caught:
        load_sweep(tmp_path / "bad.yaml")
    assert caught.value.location.line == number and caught.value.field_path == field
    assert message in caught.value.message


def test_cli_exit_2_for_bad_sweep_files(tmp_path):
    (tmp_path / "variants").symlink_to(REPO / "variants")
    cases = {
        "glob.yaml": (ISSUE_EXAMPLE.replace("variants/hiab033_arm.yaml", "variants/nothing_*.yaml"), 2, "variants[0]"),
        "key.yaml": (ISSUE_EXAMPLE + "sample: 3\n", 9, "sample"),
        "scenario.yaml": (ISSUE_EXAMPLE.replace("[arm_tracking]", "[no_such_scenario]"), 3, "scenarios[0]"),
        # 10^7 grid points: refused from the file's figures, before the grid is formed
        "huge_grid.yaml": (ISSUE_EXAMPLE + "".join(f"  control.rate_hz: {{grid: {list(range(1000, 1010))}}}\n"
                                                   .replace("control.rate_hz", path)
                                                   for path in ("control.rate_hz", "sensors.seed",
                                                                "hydraulics.tank_pressure", "links.column.mass",
                                                                "links.tilt_boom.mass", "sensors.pressure_noise_std",
                                                                "links.lift_boom.joint.limits.effort")), 7, "perturb"),
        "huge_samples.yaml": (ISSUE_EXAMPLE.replace("samples: 4", "samples: 1000000")
                              .replace("scenarios: [arm_tracking]", "scenarios: [arm_tracking, payload_pickup]"), 7,
                              "perturb"),
    }
    for name, (text, line, field) in cases.items():
        (tmp_path / name).write_text(text)
        done = subprocess.run([sys.executable, "-m", "vdc_compose", "sweep", name, "-o", "out"], cwd=tmp_path,
                              capture_output=True, text=True)  # fmt: skip
        assert done.returncode == 2, done.stderr
        assert done.stderr.startswith(f"error: {name}:{line}: {field}: "), done.stderr
        assert "Traceback" not in done.stderr and not (tmp_path / "out").exists()
        if name.startswith("huge"):
            assert "runs (" in done.stderr and "at most 1,000,000 in one sweep" in done.stderr, done.stderr


def test_run_scenario_on_a_plant_variant_other_than_the_controllers(tmp_path, arm_generated, arm_variant):
    from vdc_compose.scenario import load_scenario
    from vdc_compose.sim.scenario_run import run_scenario

    (tmp_path / "s.yaml").write_text(SHORT.format(name="short_lift", start="{lift: 0.4}").replace("1.0\n", "0.5\n", 1)
                                     .replace("t: 0.8", "t: 0.4"))  # fmt: skip
    scenario = load_scenario(tmp_path / "s.yaml")
    heavier = sampling.perturbed_variant(arm_variant, {"links.lift_boom.mass": 420.0})
    nominal = run_scenario(scenario, arm_variant, arm_generated)
    mismatch = run_scenario(scenario, arm_variant, arm_generated, plant_variant=heavier)
    assert mismatch.metrics["rmse_deg.vdc.lift"] != nominal.metrics["rmse_deg.vdc.lift"]
    assert mismatch.metrics["rmse_deg.vdc.slew"] == pytest.approx(nominal.metrics["rmse_deg.vdc.slew"], rel=0.5)
    renamed = OTHER_CRANE.replace("hiab033_lift_cylinder.yaml", "hiab033_lift_cylinder.yaml\n    name: boom_ram")
    (tmp_path / "c.yaml").write_text(renamed)
    from vdc_compose.variant import load_variant

    with pytest.raises(ValueError, match="other joints or actuators"):
        run_scenario(scenario, arm_variant, arm_generated, plant_variant=load_variant(tmp_path / "c.yaml"))


def test_controller_follows_composes_the_perturbed_variant_once(tmp_path):
    from vdc_compose.sweep import run as sweep_run

    _write(tmp_path)
    text = SWEEP.replace("crane_b.yaml]", "]").replace("short_lift.yaml, short_slew.yaml", "short_lift.yaml")
    text = text.replace("samples: 3", "samples: 1\ncontroller: follows").replace(
        "  sensors.pressure_noise_std: {normal: [300.0, 700.0]}", "  hydraulics.supply_pressure: {grid: [19.0e6]}"
    )
    (tmp_path / "follows.yaml").write_text(text)
    follows = tasks(load_sweep(tmp_path / "follows.yaml"))[0]
    nominal = tasks(load_sweep(tmp_path / "sweep.yaml"))[0]
    row, _ = execute_run(follows)
    assert not row.get("error_type"), row.get("error")
    nominal_folder, nominal_hash = sweep_run.composed_controller(nominal.variant, nominal.variant_file)
    assert row["controller_hash"] != nominal_hash  # composed from the perturbed variant
    composed = len(sweep_run._COMPOSED)
    again, _ = execute_run(follows)
    assert len(sweep_run._COMPOSED) == composed and again["controller_hash"] == row["controller_hash"]
    assert {k: v for k, v in again.items() if k.startswith("metric.")} == {
        k: v for k, v in row.items() if k.startswith("metric.")
    }


def test_report_gives_pass_rates_worst_cases_and_plots(swept):
    from vdc_compose.sweep.report import report

    _, out, *_ = swept
    rows = pq.read_table(out / "results.parquet").to_pylist()
    lines, plots = report(out, worst=2)
    for variant in ("crane_b", "hiab033_arm"):
        for scenario in ("short_lift", "short_slew"):
            group = [r for r in rows if r["variant"] == variant and r["scenario"] == scenario]
            passed = sum(1 for r in group if r["passed"])
            assert f"{variant} x {scenario}: 3 runs, 1 failed, {passed}/3 passed" in "\n".join(lines)
            worst = max(r["metric.rmse_deg.vdc.lift"] for r in group if not r["error_type"])
            head = lines.index(next(line for line in lines if line.startswith(f"{variant} x {scenario}:")))
            assert lines[head + 1] == "  worst by rmse_deg.vdc.lift:"  # the first acceptance's left side
            assert lines[head + 2].startswith("    sample ") and f": {worst:.6g}" in lines[head + 2]
    names = {p.name for p in plots}
    assert "dist_rmse_deg.vdc.lift.png" in names and "rmse_deg.vdc.lift_vs_sensors.pressure_noise_std.png" in names
    assert all(p.stat().st_size > 1000 for p in plots)
    done = subprocess.run([sys.executable, "-m", "vdc_compose", "sweep-report", str(out), "--metric", "nope",
                           "--no-plots"], capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 2 and "--metric: no metric 'nope'" in done.stderr and "Traceback" not in done.stderr


def test_progress_prints_a_line_per_tenth_when_piped(capsys):
    from vdc_compose.cli import _SweepProgress
    from vdc_compose.sweep.run import Progress

    show, state = _SweepProgress(), Progress(total=25, skipped=5)
    show(state)
    for k in range(20):
        state.done, state.failed = k + 1, (k + 1) // 7
        show(state)
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0] == "20 runs to do (5 finished before, skipped)"
    assert len(lines) == 11 and lines[-1].startswith("25/25 runs, ") and lines[-1].endswith(", 2 failed")
    assert all(" runs/s, ETA " in line for line in lines[1:])


@pytest.mark.slow
def test_the_issue_example_runs_as_written_from_the_command_line(tmp_path):
    (tmp_path / "variants").symlink_to(REPO / "variants")
    (tmp_path / "lift_boom_spread.yaml").write_text(ISSUE_EXAMPLE)
    done = subprocess.run([sys.executable, "-m", "vdc_compose", "sweep", "lift_boom_spread.yaml", "--workers", "2"],
                          cwd=tmp_path, capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    table = pq.read_table(tmp_path / "sweep_out" / "lift_boom_spread" / "results.parquet")
    assert table.num_rows == 8 and not any(table["error_type"].to_pylist())
    assert sorted(set(table["param.hydraulics.supply_pressure"].to_pylist())) == [18.0e6, 20.0e6]
    report = subprocess.run([sys.executable, "-m", "vdc_compose", "sweep-report", "sweep_out/lift_boom_spread"],
                            cwd=tmp_path, capture_output=True, text=True)  # fmt: skip
    assert report.returncode == 0 and "hiab033_arm x arm_tracking: 8 runs, 0 failed" in report.stdout


def test_without_the_sweep_extra_the_commands_exit_2_with_the_install_line(monkeypatch, tmp_path):
    import importlib.util

    from typer.testing import CliRunner

    from vdc_compose.cli import app

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "distributed" else real(name, *a))
    for args in (["sweep", str(tmp_path / "s.yaml")], ["sweep-report", str(tmp_path)]):
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 2 and 'pip install "vdc-compose[sweep]"' in result.stderr


def test_every_row_has_every_fixed_column():
    from vdc_compose.sweep.store import FIXED, row_table

    table = row_table({"sweep": "s", "variant": "v", "metric.rmse_deg.vdc.lift": 0.1, "param.sensors.seed": 3})
    assert set(FIXED) <= set(table.column_names) and table["error_type"].to_pylist() == [None]
    assert table.schema.field("param.sensors.seed").type == pa.int64()
