"""Every sensor outside its physical range raises sensor_range, through ``replay`` (issue 11,
item 6): absurd pressures, joint angles far past their limits, absurd carrier motion."""

from __future__ import annotations

import csv
import math

import pytest
from conftest import VARIANTS
from test_replay import run_replay, write_csv
from test_state_recovery import inputs_at_rest

FAR = 1e308


@pytest.fixture(scope="module")
def folders(composed_variants):
    return {name: composed_variants[name] for name in ("hiab033_arm", "hiab033_floating")}


def bad_rows(controller) -> list[tuple[str, dict[str, float]]]:
    """(what, sensor overrides) rows, each outside the physical range in one sensor."""
    limits = {link.joint.name: link.joint.limits for link in _variant(controller).links}
    rows = [("p_s = 1e308", {"p_s": FAR}), ("p_t = -1e308", {"p_t": -FAR})]
    for joint, lim in limits.items():
        if f"q.{joint}" not in controller.sensor_names:
            continue
        span = lim.upper - lim.lower
        for value in (2 * math.pi, -2 * math.pi, 1e3, -1e3, lim.upper + 10 * span, lim.lower - 10 * span):
            if lim.lower - 0.1 * span <= value <= lim.upper + 0.1 * span:
                continue  # +-2 pi inside the range of a joint that turns that far
            rows.append((f"q.{joint} = {value:g}", {f"q.{joint}": value}))
    for name in controller.sensor_names:
        if name.startswith(("v_base.", "dv_base.", "pose_base.")):
            rows += [(f"{name} = +1e308", {name: FAR}), (f"{name} = -1e308", {name: -FAR})]
    return rows


def _variant(controller):
    from vdc_compose.variant import load_variant

    return load_variant(VARIANTS / f"{controller.manifest['variant']}.yaml")


@pytest.mark.parametrize("variant", ["hiab033_arm", "hiab033_floating"])
def test_replayed_rows_outside_the_physical_range_raise_sensor_range(folders, variant, tmp_path):
    from vdc_compose import Controller

    controller = Controller(folders[variant])
    bit = controller.status_bits["sensor_range"]
    sensors, references = inputs_at_rest(controller)
    cases = bad_rows(controller)
    assert len(cases) >= 8
    rows = []
    for _, override in cases:  # each bad row after a good one
        rows += [{**sensors, **references}, {**sensors, **override, **references}]
    write_csv(tmp_path / "in.csv", rows, [*controller.sensor_names, *controller.reference_names])
    result = run_replay(folders[variant], tmp_path / "in.csv", tmp_path / "out.csv")
    assert result.returncode == 0, result.stderr
    with (tmp_path / "out.csv").open() as handle:
        out = list(csv.DictReader(handle))
    silent = [what for (what, _), row in zip(cases, out[1::2]) if not int(row["status"]) & bit]
    assert not silent, f"no sensor_range bit for: {silent}"
    assert all(int(row["status"]) & bit == 0 for row in out[0::2]), "sensor_range on an in-range row"
    for row in out:
        assert all(math.isfinite(float(v)) for k, v in row.items() if k != "status")


def test_manifest_states_each_sensor_range(folders):
    import json

    for folder in folders.values():
        manifest = json.loads((folder / "manifest.json").read_text())
        sensors = [s for s in manifest["inputs"] if s["kind"] == "sensor"]
        assert sensors and all(len(s["range"]) == 2 and s["range"][0] < s["range"][1] for s in sensors)
        header = (folder / f"{manifest['prefix']}.h").read_text()
        assert header.count("physical range [") >= len(sensors)
        assert f"{manifest['prefix'].upper()}_STATUS_SENSOR_RANGE" in header
