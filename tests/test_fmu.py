"""``vdc-compose fmu``: the controller as an FMI 2.0 co-simulation FMU, checked with fmpy.

fmpy is the third-party client: its validator must find nothing, and 2000 ticks through
fmpy's FMI 2.0 slave must equal ``replay`` of the same inputs bit for bit (double).
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from conftest import REPO

fmpy = pytest.importorskip("fmpy", reason="fmpy is in the fmu and test extras")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from vdc_compose.runtime.replay import replay  # noqa: E402

TICKS = 2000


def inputs_row(names: list[str], k: int) -> dict[str, float]:
    """A varied, plausible tick: joints swinging, chamber pressures within (tank, supply)."""
    t = k * 1e-3
    row = {}
    for i, name in enumerate(names):
        phase = 0.7 * i
        if name.startswith(("p_a.", "p_b.")):
            row[name] = 8.0e6 + 5.0e6 * math.sin(3.0 * t + phase)
        elif name.startswith(("q.", "q_d.")):
            row[name] = 0.3 * math.sin(1.5 * t + phase) + (0.02 if name.startswith("q_d.") else 0.0)
        elif name.startswith(("dq.", "dq_d.")):
            row[name] = 0.45 * math.cos(1.5 * t + phase)
        elif name.startswith("ddq_d."):
            row[name] = -0.675 * math.sin(1.5 * t + phase)
        else:
            row[name] = 0.0
    row.update({"p_s": 20.0e6, "p_t": 0.2e6})
    return row


@pytest.fixture(scope="module")
def arm_fmu(arm_generated, tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("fmu") / "hiab033_arm.fmu"
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "fmu", str(arm_generated), "-o", str(target)],
                            cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 0, result.stderr
    return target


def run_through_fmpy(unzipdir: Path, rows: list[dict], parameters: dict[str, float] | None = None) -> list[dict]:
    """Step the FMU with fmpy's FMI 2.0 slave: set inputs, doStep(1 ms), read outputs."""
    md = fmpy.read_model_description(str(unzipdir))
    by_name = {v.name: v for v in md.modelVariables}
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    status = by_name["status"]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="arm")  # fmt: skip
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        for name, value in (parameters or {}).items():
            slave.setReal([by_name[name].valueReference], [value])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        step = float(md.defaultExperiment.stepSize)
        results = []
        for k, row in enumerate(rows):
            slave.setReal([v.valueReference for v in inputs], [row[v.name] for v in inputs])
            slave.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
            values = slave.getReal([v.valueReference for v in outputs])
            result = {v.name: value for v, value in zip(outputs, values)}
            result["status"] = slave.getInteger([status.valueReference])[0]
            results.append(result)
        slave.terminate()
    finally:
        slave.freeInstance()
    return results


def replayed(folder: Path, rows: list[dict], tmp_path: Path) -> list[dict]:
    with (tmp_path / "in.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    replay(folder, tmp_path / "in.csv", tmp_path / "out.csv")
    with (tmp_path / "out.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_fmpy_validates_the_fmu(arm_fmu):
    assert validate_fmu(str(arm_fmu)) == []


def test_fmpy_simulates_the_fmu_with_its_default_experiment(arm_fmu):
    """fmpy's own driver runs the linux64 binary at the declared 1 ms step."""
    result = fmpy.simulate_fmu(str(arm_fmu), stop_time=0.05, output=["u.lift_cylinder", "status"])
    assert len(result) == 51 and float(result["time"][1]) == pytest.approx(1e-3)
    assert result["status"][-1] != 0  # all inputs at their start value 0: no supply pressure, flagged


def test_model_description_has_every_signal_and_parameter(arm_fmu, arm_controller):
    md = fmpy.read_model_description(str(arm_fmu))
    variables = {v.name: v for v in md.modelVariables}
    for name in arm_controller.sensor_names + arm_controller.reference_names:
        assert variables[name].causality == "input" and variables[name].unit == arm_controller.units[name]
    for name in arm_controller.output_names:
        assert variables[name].causality == "output" and variables[name].unit == arm_controller.units[name]
    assert variables["status"].type == "Integer" and variables["status"].causality == "output"
    for p in arm_controller.manifest["parameters"]:
        names = [p["name"]] if p["size"] == 1 else [f"{p['name']}[{i + 1}]" for i in range(p["size"])]
        for name, default in zip(names, p["default"]):
            assert variables[name].causality == "parameter" and variables[name].variability == "tunable"
            assert float(variables[name].start) == default
    assert float(md.defaultExperiment.stepSize) == 1e-3
    assert md.coSimulation.canHandleVariableCommunicationStepSize is False
    (file_set,) = md.buildConfigurations[0].sourceFileSets
    assert set(file_set.sourceFiles) == {*arm_controller.manifest["sources"], "hiab033_arm_fmu.c"}


def test_fmu_sources_stay_out_of_the_generated_folder(arm_fmu, arm_generated):
    """The FMI glue and headers live in the FMU only: the PLC file set holds no FMI code."""
    names = zipfile.ZipFile(arm_fmu).namelist()
    assert "sources/hiab033_arm_fmu.c" in names and "binaries/linux64/hiab033_arm.so" in names
    for path in arm_generated.rglob("*"):
        if path.is_file() and path.suffix in (".c", ".h"):
            assert "fmi2" not in path.read_text(), path


def test_2000_ticks_through_fmpy_equal_replay(arm_fmu, arm_generated, arm_controller, tmp_path):
    names = arm_controller.sensor_names + arm_controller.reference_names
    rows = [inputs_row(names, k) for k in range(TICKS)]
    through_fmu = run_through_fmpy(Path(fmpy.extract(str(arm_fmu), str(tmp_path / "unzipped"))), rows)
    logged = replayed(arm_generated, rows, tmp_path)
    assert len(through_fmu) == len(logged) == TICKS
    for k, (fmu_row, replay_row) in enumerate(zip(through_fmu, logged)):
        for name in arm_controller.output_names:
            assert fmu_row[name] == float(replay_row[name]), (k, name)
        assert fmu_row["status"] == int(replay_row["status"]), k
    assert any(r["u.lift_cylinder"] != 0.0 for r in through_fmu)


def test_a_tunable_parameter_set_through_fmpy_acts_like_set_param(arm_fmu, arm_generated, tmp_path):
    from vdc_compose import Controller

    controller = Controller(arm_generated)
    names = controller.sensor_names + controller.reference_names
    rows = [inputs_row(names, k) for k in range(50)]
    gain = 2.0 * controller.get_param("lift_cylinder.force_gain")
    through_fmu = run_through_fmpy(Path(fmpy.extract(str(arm_fmu), str(tmp_path / "u"))), rows,
                                   {"lift_cylinder.force_gain": gain})  # fmt: skip
    controller.set_param("lift_cylinder.force_gain", gain)
    controller.reset()
    direct = [controller.step({n: r[n] for n in controller.sensor_names},
                              {n: r[n] for n in controller.reference_names}) for r in rows]  # fmt: skip
    assert through_fmu == direct


def test_refused_parameters_fail_initialization(arm_fmu, tmp_path):
    """exitInitializationMode runs init: a negative piston area is refused (fmi2Error)."""
    unzipdir = Path(fmpy.extract(str(arm_fmu), str(tmp_path / "u")))
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        run_through_fmpy(unzipdir, [], {"lift_cylinder.area_a": -1.0})


def test_tools_can_build_the_fmu_from_its_sources(arm_generated, arm_controller, tmp_path):
    """A sources-only FMU: fmpy builds the binary from SourceFiles (CMake) and it runs the same."""
    from fmpy.build import build_platform_binary

    target = tmp_path / "sources_only.fmu"
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "fmu", str(arm_generated), "-o", str(target),
                             "--no-binary"], cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert not any(n.startswith("binaries/") for n in zipfile.ZipFile(target).namelist())
    unzipdir = Path(fmpy.extract(str(target), str(tmp_path / "u")))
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "build")
    names = arm_controller.sensor_names + arm_controller.reference_names
    rows = [inputs_row(names, k) for k in range(100)]
    assert run_through_fmpy(unzipdir, rows) == [
        {**{n: float(v) for n, v in r.items() if n != "status" and n != "time"}, "status": int(r["status"])}
        for r in replayed(arm_generated, rows, tmp_path)
    ]


def test_fmu_command_refuses_a_folder_that_is_not_generated(tmp_path):
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "fmu", str(tmp_path), "-o", str(tmp_path / "x.fmu")],
                            cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 2 and "not a generated controller folder" in result.stderr
    assert not (tmp_path / "x.fmu").exists()


def test_compose_fmu_writes_the_same_bytes_as_the_fmu_command(arm_fmu, tmp_path):
    """`compose --fmu` exports what `fmu` does; the archive is deterministic (same folder, same bytes)."""
    target = tmp_path / "again.fmu"
    command = [sys.executable, "-m", "vdc_compose", "compose", str(REPO / "variants" / "hiab033_arm.yaml"),
               "-o", str(tmp_path / "g"), "--fmu", str(target)]  # fmt: skip
    result = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert target.read_bytes() == arm_fmu.read_bytes()
