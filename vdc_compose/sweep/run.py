"""Run a sweep on Dask distributed: one task per run (variant x scenario x sample), on a
LocalCluster of worker processes by default or on an existing scheduler. Each worker
composes (or finds) each controller once and reuses the compiled plant libraries; a run
that fails is recorded with its error and the sweep goes on. Finished runs are skipped.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import socket
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vdc_compose import __version__
from vdc_compose.runtime.controller import read_manifest
from vdc_compose.scenario.schema import Scenario
from vdc_compose.sweep import sampling
from vdc_compose.sweep.loader import SweepPlan
from vdc_compose.sweep.store import SweepFolder, run_key
from vdc_compose.variant.format import Variant


def _digest(*parts) -> str:
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def model_hash(model) -> str:
    """Hash of a variant's or scenario's resolved content."""
    return _digest(model.model_dump(mode="json", warnings=False))


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run (no shared file system needed)."""

    sweep: str
    variant: Variant  # nominal: the controller's model
    variant_file: str  # its file name (part of the composed controller's input hash)
    scenario: Scenario
    sample: sampling.Sample
    controller: str  # "nominal" or "follows"
    plant: str  # auto, compiled, python
    traces: bool
    seed: int

    @property
    def key(self) -> str:
        return run_key(self.variant.name, self.scenario.name, self.sample.index)

    def run_hash(self) -> str:
        """What the run's result depends on (resume refuses a folder where it changed)."""
        return _digest(model_hash(self.variant), self.variant_file, model_hash(self.scenario), self.sample.values,
                       self.controller, self.plant, __version__)  # fmt: skip


# -- worker side ------------------------------------------------------------------------
_COMPOSED: dict[str, tuple[Path, str]] = {}  # per worker process: controller key -> (folder, input hash)


def composed_controller(variant: Variant, file_name: str) -> tuple[Path, str]:
    """The generated folder of ``variant``: composed once per worker process, and once per
    machine (a folder per resolved variant under the build cache, guarded by a file lock)."""
    import casadi

    from vdc_compose.codegen.emit import source_fingerprint
    from vdc_compose.runtime.build import cache_dir

    key = _digest(variant.model_dump(mode="json", warnings=False), file_name, __version__, casadi.__version__,
                  source_fingerprint())[:24]  # fmt: skip
    if key in _COMPOSED:
        return _COMPOSED[key]
    root = cache_dir() / "sweep-controllers" / key
    ready = root / "ready.json"
    root.mkdir(parents=True, exist_ok=True)
    with open(root / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not ready.exists():
            import yaml

            from vdc_compose.pipeline import compose

            source = root / "variant" / file_name
            source.parent.mkdir(exist_ok=True)
            source.write_text(yaml.safe_dump(variant.model_dump(mode="json", warnings=False), sort_keys=False))
            result = compose(source, root / "generated")
            tmp = root / ".ready.tmp"
            tmp.write_text(json.dumps({"folder": result.target.name, "input_hash": result.input_hash}))
            os.replace(tmp, ready)
    done = json.loads(ready.read_text())
    _COMPOSED[key] = (root / "generated" / done["folder"], done["input_hash"])
    return _COMPOSED[key]


def trace_table(result):
    """Every run of a scenario result at full resolution, one row per tick and run."""
    import pyarrow as pa

    columns: dict[str, list] = {}
    for name, trace in result.runs.items():
        ticks = len(trace.time)
        block = {"run": np.array([name] * ticks, dtype=object), "t": trace.time}
        for j, joint in enumerate(trace.joint_names):
            block[f"q.{joint}"], block[f"q_d.{joint}"] = trace.q[:, j], trace.q_d[:, j]
        for k, actuator in enumerate(trace.actuator_names):
            block[f"u.{actuator}"] = trace.u[:, k]
            block[f"p_a.{actuator}"], block[f"p_b.{actuator}"] = (
                trace.pressures[:, 2 * k],
                trace.pressures[:, 2 * k + 1],
            )
        block["status"] = np.asarray(trace.status, dtype=np.int64)
        for column, values in block.items():
            columns.setdefault(column, []).append(values)
    return pa.table({c: np.concatenate(v) for c, v in columns.items()})


def execute_run(task: RunTask) -> tuple[dict, object]:
    """Run one sample on a worker: (row, trace table or None). Never raises for a failing run."""
    import casadi

    from vdc_compose.sim import compiled_plant
    from vdc_compose.sim.plant_choice import PLANT_KIND
    from vdc_compose.sim.scenario_run import run_scenario

    start = time.perf_counter()
    sample = task.sample
    row = {"sweep": task.sweep, "variant": task.variant.name, "scenario": task.scenario.name,
           "sample": sample.index, "grid_point": sample.grid_point, "draw": sample.draw, "run_key": task.key,
           "seed": task.seed, "controller": task.controller, "run_hash": task.run_hash(),
           "variant_hash": model_hash(task.variant), "vdc_compose_version": __version__,
           "casadi_version": casadi.__version__, "worker": f"{socket.gethostname()}:{os.getpid()}"}  # fmt: skip
    row.update({f"param.{path}": value for path, value in sample.values.items()})
    trace = None
    loaded = len(compiled_plant._LIBRARIES)
    try:
        plant_variant = sampling.perturbed_variant(task.variant, sample.values)
        scenario = sampling.perturbed_scenario(task.scenario, sample.values)
        row["plant_hash"], row["scenario_hash"] = model_hash(plant_variant), model_hash(scenario)
        row["sensor_seed"] = scenario.plant.sensors.seed
        controller_variant = plant_variant if task.controller == "follows" else task.variant
        generated, row["controller_hash"] = composed_controller(controller_variant, task.variant_file)
        token = PLANT_KIND.set(task.plant)
        try:
            from vdc_compose.pipeline import _companions, status_seconds  # _companions: the linear HSEA baseline

            result = run_scenario(scenario, controller_variant, generated, plant_variant=plant_variant,
                                  companions=_companions(scenario, controller_variant))  # fmt: skip
        finally:
            PLANT_KIND.reset(token)
        row["simulated_s"] = float(sum(t.time[-1] + t.time[1] for t in result.runs.values()))
        row.update({f"metric.{k}": float(v) for k, v in sorted(result.metrics.items())})
        # how long each status bit of a run's controller was set [s], as simulate's summary.json status_s
        flagged = status_seconds(result, read_manifest(generated))
        row.update({f"status_s.{run}.{bit}": seconds for run, bits in flagged.items() for bit, seconds in bits.items()})
        row["acceptance"] = [{"expression": e, "holds": bool(h)} for e, h in result.acceptance.items()]
        row["passed"] = all(result.acceptance.values()) if result.acceptance else None
        if task.traces:
            trace = trace_table(result)
    except Exception as error:  # a failing run is data: recorded, the sweep goes on
        row["error_type"] = type(error).__name__
        row["error"] = _message(error)
    row["plants_loaded"] = len(compiled_plant._LIBRARIES) - loaded
    row["wall_s"] = time.perf_counter() - start
    return row, trace


# -- driver side ------------------------------------------------------------------------
def tasks(plan: SweepPlan) -> list[RunTask]:
    """Every run of the sweep, in order: variant, scenario, sample."""
    s = plan.sweep
    drawn = sampling.samples(s)
    return [RunTask(s.name, variant, file.name, scenario, sample, s.controller, s.plant, s.traces, s.seed)
            for _, (file, variant) in plan.variants.items() for scenario in plan.scenarios.values()
            for sample in drawn]  # fmt: skip


@dataclass
class Progress:
    """What the sweep reports as runs finish."""

    total: int
    skipped: int = 0
    done: int = 0
    failed: int = 0
    started: float = field(default_factory=time.perf_counter)

    @property
    def rate(self) -> float:
        """Runs per second since the start."""
        return self.done / max(time.perf_counter() - self.started, 1e-9)

    @property
    def eta_s(self) -> float:
        return (self.total - self.skipped - self.done) / self.rate if self.done else float("nan")

    def line(self) -> str:
        """``done/total runs, rate, ETA, failures`` (before the first run: what is to do)."""
        if self.done == 0:
            return f"{self.total - self.skipped} runs to do ({self.skipped} finished before, skipped)"
        remaining = self.eta_s
        eta = "?" if remaining != remaining else f"{remaining:.0f} s"  # NaN: no rate yet
        return (f"{self.skipped + self.done}/{self.total} runs, {self.rate:.2f} runs/s, ETA {eta}, "
                f"{self.failed} failed")  # fmt: skip


@dataclass(frozen=True)
class SweepOutcome:
    folder: Path
    results: Path
    runs: int  # rows in the results table
    ran: int  # runs executed now
    skipped: int  # runs found finished
    failed: int  # of the rows, runs with an error
    wall_s: float


def _client(scheduler: str | None, workers: int | None):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           dashboard_address=None)  # fmt: skip
    return Client(cluster), cluster


def run_sweep(plan: SweepPlan, out_dir: str | Path, scheduler: str | None = None, workers: int | None = None,
              progress: Callable[[Progress], None] | None = None, retry_failed: bool = False,
              select: Callable[[RunTask], bool] | None = None) -> SweepOutcome:  # fmt: skip
    """Run every unfinished run of ``plan`` (``select``: only those it accepts) and write the
    results table. A worker that dies fails its run (recorded); the others go on."""
    from vdc_compose.sweep.store import SweepFolderError
    from vdc_compose.variant.loader import Location

    start = time.perf_counter()
    folder = SweepFolder(out_dir)
    folder.open({"name": plan.sweep.name, "definition_hash": plan.definition_hash(), "sweep_file": str(plan.file),
                 "vdc_compose_version": __version__})  # fmt: skip
    finished = folder.finished()
    todo, skipped, every = [], 0, tasks(plan)
    for task in every:
        stored = finished.get(task.key)
        if stored is not None and stored.get("run_hash") != task.run_hash():
            raise SweepFolderError(Location(folder.runs / f"{task.key}.parquet", 1), "run_hash",
                                   "this run was recorded with other inputs; give another -o DIR")  # fmt: skip
        if stored is not None and not (retry_failed and stored.get("error_type")):
            skipped += 1
        elif select is None or select(task):
            todo.append(task)
    state = Progress(total=skipped + len(todo), skipped=skipped)
    if progress:
        progress(state)
    if todo:
        from dask.distributed import as_completed

        client, cluster = _client(scheduler, workers)
        try:
            futures = {client.submit(execute_run, task, pure=False): task for task in todo}
            for future in as_completed(futures):
                task = futures.pop(future)
                try:
                    row, trace = future.result()
                except Exception as error:  # the worker died or the task could not be sent
                    row, trace = _lost(task, error), None
                folder.write_run(row, trace)
                state.done += 1
                state.failed += bool(row.get("error_type"))
                if progress:
                    progress(state)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    keys = {task.key for task in every}
    results, rows = folder.write_results(keys)
    failed = sum(1 for key, row in folder.finished().items() if key in keys and row.get("error_type"))
    return SweepOutcome(folder.root, results, rows, len(todo), skipped, failed, time.perf_counter() - start)


def _message(error: BaseException) -> str:
    """One line: a validation error as ``field: reason (got value)``, others as they say."""
    from pydantic import ValidationError

    if isinstance(error, ValidationError):
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        return f"{error.title}: {where}: {first['msg']} (got {first.get('input')!r})"
    return str(error) or traceback.format_exc(limit=1)


def _lost(task: RunTask, error: BaseException) -> dict:
    sample = task.sample
    row = {"sweep": task.sweep, "variant": task.variant.name, "scenario": task.scenario.name,
           "sample": sample.index, "grid_point": sample.grid_point, "draw": sample.draw, "run_key": task.key,
           "seed": task.seed, "controller": task.controller, "run_hash": task.run_hash(),
           "error_type": type(error).__name__, "error": str(error)}  # fmt: skip
    row.update({f"param.{path}": value for path, value in sample.values.items()})
    return row
