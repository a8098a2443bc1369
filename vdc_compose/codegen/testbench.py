"""The self-contained C test bench of a generated folder (``compose --testbench SCENARIO``).

A closed-loop simulation of the scenario records, tick by tick, what the generated
controller received (sensors, references, with the parameters of that run) and what it
returned; the bench replays the inputs through the C code on the target and compares
every output and the status word with the recording.

Tolerances, per output signal ``i`` and tick ``k`` (``e`` expected, ``a`` actual, ``s_i``
the largest ``|e|`` of the signal over the recording):

    |a - e| <= RELATIVE |e| + floor s_i + ABSOLUTE_FLOOR

with ``floor`` = ``DOUBLE_FLOOR`` in double and ``FLOAT_FLOOR`` in float; the status word
must be equal in both. The floor of 1e-9 of full scale in double only matters where a
signal is near zero (roundoff there is ~1e-16 of its scale); the float bound is justified
in docs/plc.md by the float-against-double difference measured over the scenarios.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vdc_compose.codegen.layout import CLayout, c_real

DEFAULT_TICKS = 2000
RELATIVE = 1e-5
DOUBLE_FLOOR = 1e-9  # of the signal's full scale over the recording
FLOAT_FLOOR = 5e-3  # of the signal's full scale; measured float-vs-double: at most 1.1e-3
ABSOLUTE_FLOOR = 1e-15  # SI units: below every physical signal's 1e-5 (1/beta ~ 7e-10 included)


class TestbenchError(ValueError):
    """The test bench asked for does not fit the variant (unknown scenario, other variant)."""

    __test__ = False  # not a pytest class


@dataclass(frozen=True)
class TestbenchRequest:
    __test__ = False

    scenario: str  # a scenario name, or a scenario file until the pipeline resolves it
    ticks: int = DEFAULT_TICKS
    source: str = ""  # the scenario file the bench is recorded from (resolved by the pipeline)
    digest: str = ""  # sha256 of that file: a changed scenario file is a changed input


@dataclass(frozen=True)
class TestbenchFiles:
    __test__ = False

    request: TestbenchRequest
    files: dict[str, str]
    manifest: dict
    stem: str  # testbench_<scenario>


def _row(values) -> str:
    return "{" + ", ".join(c_real(v) for v in values) + "}"


def _split(table: np.ndarray) -> tuple[list[int], list[int]]:
    """Columns that change over the recording, and those that do not (at least one varies,
    so that no C array has zero columns)."""
    varying = [j for j in range(table.shape[1]) if np.any(table[:, j] != table[0, j])]
    if not varying:
        varying = [0]
    return varying, [j for j in range(table.shape[1]) if j not in varying]


def render(request: TestbenchRequest, recording, layout: CLayout, env, context: dict,
           parameters: list[dict]) -> TestbenchFiles:  # fmt: skip
    """The bench's three files and its manifest entry; ``parameters`` is the manifest list."""
    stem = f"testbench_{request.scenario}"
    ticks = recording.recorded
    inputs = np.array([s + r for s, r in zip(recording.sensors, recording.references)], dtype=float)
    outputs = np.array(recording.outputs, dtype=float)
    if not (np.all(np.isfinite(inputs)) and np.all(np.isfinite(outputs))):
        raise TestbenchError(f"scenario '{request.scenario}' recorded a non-finite value")
    in_names = recording.sensor_names + recording.reference_names
    c_field = {s.name: s.c_name for s in (*layout.sensors, *layout.references, *layout.outputs)}
    sensor_names = set(recording.sensor_names)
    if [c_field[n] for n in recording.output_names] != [s.c_name for s in layout.outputs]:
        raise TestbenchError("the recording's outputs are not the folder's outputs; compose again")
    in_varying, in_constant = _split(inputs)
    out_varying, _ = _split(outputs)
    column = {j: i for i, j in enumerate(out_varying)}
    fills = []
    for j, name in enumerate(in_names):
        target = f"{'in' if name in sensor_names else 'ref'}->{c_field[name]}"
        if j in in_varying:
            fills.append((target, f"row[{in_varying.index(j)}]", ""))
        else:
            fills.append((target, c_real(inputs[0, j]), " /* constant over the recording */"))
    signals = [
        {"name": name, "c_field": c_field[name], "column": column.get(i, -1),
         "constant": c_real(outputs[0, i]), "full_scale": c_real(float(np.max(np.abs(outputs[:, i]))))}
        for i, name in enumerate(recording.output_names)
    ]  # fmt: skip
    values = recording.parameters
    param_structs = []
    for struct in layout.param_structs:
        param_structs.append((struct.member, [(f.name, f.size, [c_real(v) for v in values[f"{struct.member}.{f.name}"]])
                                              for f in struct.fields]))  # fmt: skip
    bench = {
        **context, "scenario": request.scenario, "stem": stem, "ticks": ticks, "requested_ticks": request.ticks,
        "guard": f"{layout.upper}_{stem.upper()}", "relative": c_real(RELATIVE),
        "double_floor": c_real(DOUBLE_FLOOR), "float_floor": c_real(FLOAT_FLOOR),
        "absolute_floor": c_real(ABSOLUTE_FLOOR), "fills": fills, "signals": signals,
        "input_columns": len(in_varying), "output_columns": len(out_varying),
        "input_rows": [_row(inputs[k, in_varying]) for k in range(ticks)],
        "expected_rows": [_row(outputs[k, out_varying]) for k in range(ticks)],
        "status_rows": [", ".join(f"{s}u" for s in recording.status[k : k + 16]) for k in range(0, ticks, 16)],
        "bench_params": param_structs,
    }  # fmt: skip
    files = {
        f"{stem}.h": env.get_template("testbench.h.j2").render(bench),
        f"{stem}.c": env.get_template("testbench.c.j2").render(bench),
        f"{stem}_data.h": env.get_template("testbench_data.h.j2").render(bench),
    }
    manifest = {
        "scenario": request.scenario,
        "recorded_run": "the scenario's first run of the generated controller",
        "ticks": ticks,
        "files": sorted(files),
        "make_target": "testbench",
        "inputs_varying": len(in_varying),
        "outputs_varying": len(out_varying),
        "tolerance": {
            "rule": "|actual - expected| <= relative |expected| + floor full_scale + absolute; "
            "full_scale = the signal's largest |expected| over the recording; status word equal",
            "relative": RELATIVE,
            "floor_double": DOUBLE_FLOOR,
            "floor_float": FLOAT_FLOOR,
            "absolute": ABSOLUTE_FLOOR,
        },
        "parameters_changed_from_defaults": sorted(
            p["name"] for p in parameters if [float(v) for v in p["default"]] != values[p["name"]]
        ),
    }
    return TestbenchFiles(request, files, manifest, stem)
