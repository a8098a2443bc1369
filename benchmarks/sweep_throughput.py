"""Sweep throughput: runs/s of a plain sequential loop, of Dask with 1 worker and with 2
workers, side by side in one run; memory per worker; the plant libraries compiled and
loaded (one per topology: the physical parameters are run-time inputs of the C).

    python benchmarks/sweep_throughput.py --runs 16 --duration 2
    python benchmarks/sweep_throughput.py --runs 200 --duration 8 --variants 4   # the issue's figure

Runs perturb the lift boom's mass, the supply pressure and the sensor seed; the four variants
differ in mass and pressure too, and all share one topology, so one plant library serves
every run. Caches (the composed controllers, the compiled plant) are warmed first in this
process; the workers load the plant from the build cache, once each.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MODULES = REPO / "variants" / "modules"

SCENARIO = """
name: bench_move
duration_s: {duration}
references:
  joint_waypoints:
    points:
      - {{t: 0.0, q: {{slew: 0.0, lift: 0.3, tilt: -0.5}}}}
      - {{t: {move}, q: {{slew: 0.3, lift: 0.5, tilt: -0.3}}}}
controllers: [vdc, p_baseline]
metrics: [rmse_deg, max_error_deg]
acceptance: [vdc.rmse_deg.lift < 0.5 * p_baseline.rmse_deg.lift]
"""

VARIANT = """
name: bench_crane_{k}
base: {{include: {modules}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: {pressure}, tank_pressure: 0.0}}
links:
  - {{include: {modules}/links/hiab033_column.yaml}}
  - {{include: {modules}/links/hiab033_lift_boom.yaml, inertial: {{mass: {mass}}}}}
  - {{include: {modules}/links/hiab033_tilt_boom.yaml}}
actuators:
  - include: {modules}/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: {modules}/actuators/hiab033_lift_cylinder.yaml
  - include: {modules}/actuators/hiab033_tilt_cylinder.yaml
"""


def _files(folder: Path, runs: int, duration: float, variants: int) -> Path:
    names = []
    for k in range(variants):
        (folder / f"crane_{k}.yaml").write_text(VARIANT.format(k=k, modules=MODULES, pressure=20.0e6 + 0.5e6 * k,
                                                               mass=307.3 + 20.0 * k))  # fmt: skip
        names.append(f"crane_{k}.yaml")
    (folder / "bench_move.yaml").write_text(SCENARIO.format(duration=duration, move=0.8 * duration))
    samples = max(1, runs // variants)
    (folder / "sweep.yaml").write_text(
        f"name: bench\nvariants: [{', '.join(names)}]\nscenarios: [bench_move.yaml]\nsamples: {samples}\n"
        "seed: 1\ntraces: true\nperturb:\n  sensors.seed: {integers: [1, 100000]}\n"
        "  links.lift_boom.mass: {uniform: [300.0, 420.0]}\n  hydraulics.supply_pressure: {uniform: [18.0e6, 21.0e6]}\n"
    )
    return folder / "sweep.yaml"


def _worker_memory(client) -> dict:
    import psutil

    return client.run(lambda: psutil.Process().memory_info().rss)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds per controller run")
    parser.add_argument("--variants", type=int, default=2)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    from vdc_compose.sim.compiled_plant import CompiledArmPlant
    from vdc_compose.sim.plant import PlantOptions
    from vdc_compose.sweep import load_sweep, sampling
    from vdc_compose.sweep.run import execute_run, run_sweep, tasks
    from vdc_compose.variant import load_variant

    with tempfile.TemporaryDirectory(prefix="vdc-sweep-bench-") as scratch:
        root = Path(scratch)
        os.environ.setdefault("VDC_COMPOSE_CACHE", str(root / "cache"))
        plan = load_sweep(_files(root, args.runs, args.duration, args.variants))
        every = tasks(plan)
        load = os.getloadavg()
        print(f"{len(every)} runs of a {args.duration:g} s scenario x 2 controllers over {args.variants} variants; "
              f"{os.cpu_count()} cores, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}")  # fmt: skip
        start = time.perf_counter()
        for variant_name in plan.variants:  # warm: compose every controller, build every plant
            execute_run(next(t for t in every if t.variant.name == variant_name))
        print(f"warm-up (compose + plant build per variant, this process): {time.perf_counter() - start:.1f} s")

        start = time.perf_counter()
        rows = [execute_run(task)[0] for task in every]
        sequential = time.perf_counter() - start
        assert not any(r.get("error_type") for r in rows), [r["error"] for r in rows if r.get("error_type")]
        simulated = sum(r["simulated_s"] for r in rows)
        loaded = sum(r["plants_loaded"] for r in rows)
        print(f"sequential loop      : {sequential:7.1f} s  {len(every) / sequential:6.2f} runs/s  "
              f"({simulated / sequential:.1f}x real time; plant libraries loaded {loaded})")  # fmt: skip
        figures = {"sequential": len(every) / sequential}
        for n in args.workers:
            up = time.perf_counter()
            with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
                with Client(cluster) as client:
                    started = time.perf_counter() - up
                    done = run_sweep(plan, root / f"out_{n}", scheduler=cluster.scheduler_address)
                    memory = _worker_memory(client)
            assert done.ran == len(every) and done.failed == 0
            import pyarrow.parquet as pq

            table = pq.read_table(done.results, columns=["plants_loaded"]).to_pydict()
            plants = f"plant libraries loaded {sum(table['plants_loaded'])}"
            rate = len(every) / done.wall_s
            figures[n] = rate
            rss = ", ".join(f"{v / 2**20:.0f}" for v in memory.values())
            print(f"dask, {n} worker(s)   : {done.wall_s:7.1f} s  {rate:6.2f} runs/s  (cluster start {started:.1f} s "
                  f"not included; worker RSS after the sweep: {rss} MiB; {plants})")  # fmt: skip
        if 1 in figures and 2 in figures:
            print(f"speed-up 1 -> 2 workers: {figures[2] / figures[1]:.2f}x; 2 workers / sequential: "
                  f"{figures[2] / figures['sequential']:.2f}x")  # fmt: skip

        # a perturbed variant is another parameter vector of the same library: no rebuild
        variant = load_variant(root / "crane_0.yaml")
        for mass in (351.25, 377.5):
            start = time.perf_counter()
            heavier = sampling.perturbed_variant(variant, {"links.lift_boom.mass": mass})
            plant = CompiledArmPlant(heavier, PlantOptions())
            print(f"plant for lift boom mass {mass} kg: ready in {time.perf_counter() - start:.3f} s "
                  f"(compiled now: {plant.compiled_now}, {plant.library_path.name})")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
