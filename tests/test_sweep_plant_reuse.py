"""Sweep workers reuse one compiled plant library per topology across samples: masses,
supply pressures and plant factors are run-time parameters, so over several samples the
compile counter and the library count stay at one per topology (another substep count is
another topology: one more)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("pyarrow")
pytest.importorskip("pinocchio")

from vdc_compose.sim import compiled_plant  # noqa: E402
from vdc_compose.sweep.loader import load_sweep  # noqa: E402
from vdc_compose.sweep.run import execute_run, tasks  # noqa: E402

REPO = Path(__file__).resolve().parents[1]

SCENARIO = """
name: {name}
duration_s: 0.3
references:
  joint_waypoints:
    points:
      - {{t: 0.0, q: {{slew: 0.0, lift: 0.3, tilt: -0.5}}}}
      - {{t: 0.25, q: {{lift: 0.35}}}}
controllers: [vdc]
metrics: [rmse_deg]
plant:
  options: {{substeps: {substeps}}}
"""

SWEEP = f"""
name: reuse
variants: [{REPO}/variants/hiab033_arm.yaml]
scenarios: [ten.yaml, twelve.yaml]
samples: 3
seed: 4
perturb:
  links.lift_boom.mass: {{uniform: [300.0, 420.0]}}
  hydraulics.supply_pressure: {{uniform: [18.0e6, 21.0e6]}}
  plant.mass_scale: {{uniform: [0.9, 1.1]}}
"""


@pytest.mark.slow
def test_samples_share_one_plant_library_per_topology(tmp_path, monkeypatch):
    monkeypatch.setenv("VDC_COMPOSE_CACHE", str(tmp_path / "cache"))  # nothing compiled yet
    monkeypatch.setattr(compiled_plant, "_BY_TOPOLOGY", {})
    (tmp_path / "ten.yaml").write_text(SCENARIO.format(name="ten", substeps=10))
    (tmp_path / "twelve.yaml").write_text(SCENARIO.format(name="twelve", substeps=12))
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    rows = []
    for task in tasks(load_sweep(tmp_path / "sweep.yaml")):
        before = compiled_plant.COMPILES["count"]
        row, _ = execute_run(task)
        rows.append({**row, "plants_compiled": compiled_plant.COMPILES["count"] - before})
    assert len(rows) == 6 and not [row["error"] for row in rows if row.get("error_type")]
    for scenario in ("ten", "twelve"):
        mine = [row for row in rows if row["scenario"] == scenario]
        assert [row["plants_compiled"] for row in mine] == [1, 0, 0]  # the first sample compiles, the others load
        assert [row["plants_loaded"] for row in mine] == [1, 0, 0]
        assert len({row["metric.rmse_deg.vdc.lift"] for row in mine}) == 3  # the parameters reach the plant
    assert len(compiled_plant._BY_TOPOLOGY) == 2
