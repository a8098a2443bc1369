"""The ``vdc-compose`` command line: thin; parses, calls the library, prints.

Exit codes (DESIGN.md): 0 success, 1 a verification failed, 2 bad input (the message
names file, line and field). Nothing is written on exit 1 or 2.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from vdc_compose import __version__

EXIT_OK, EXIT_VERIFICATION, EXIT_BAD_INPUT = 0, 1, 2

app = typer.Typer(
    name="vdc-compose",
    help="Compose verified Virtual Decomposition Control (VDC) controllers for hydraulic "
    "manipulators: YAML variant in, drop-in C99 for a 1 kHz PLC task out.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

VariantArg = Annotated[Path, typer.Argument(help="variant file, e.g. variants/hiab033_arm.yaml",
                                            show_default=False)]  # fmt: skip


def _fail(code: int, message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _guarded(action: Callable[[], None]) -> None:
    """Run ``action``; turn user mistakes into one-paragraph messages and exit codes."""
    from vdc_compose.codegen.stack_usage import StackUsageError
    from vdc_compose.codegen.testbench import TestbenchError
    from vdc_compose.pipeline import ProofRefuted
    from vdc_compose.prove import summary
    from vdc_compose.runtime.build import CompileError
    from vdc_compose.runtime.controller import GeneratedFolderError
    from vdc_compose.runtime.replay import ReplayInputError
    from vdc_compose.variant.loader import VariantError

    try:
        action()
    except VariantError as exc:
        _fail(EXIT_BAD_INPUT, str(exc))
    except (GeneratedFolderError, ReplayInputError, TestbenchError) as exc:
        _fail(EXIT_BAD_INPUT, str(exc))
    except ProofRefuted as exc:
        typer.echo(summary(exc.certificate), err=True)
        _fail(EXIT_VERIFICATION, "the stability certificate is refuted; no code was written")
    except (CompileError, StackUsageError) as exc:
        _fail(EXIT_VERIFICATION, str(exc))
    except OSError as exc:
        _fail(EXIT_BAD_INPUT, f"{exc.filename or ''}: {exc.strerror or exc}")


def _write_text_atomically(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@app.command()
def compose(
    variant: VariantArg,
    out: Annotated[
        Path, typer.Option("-o", "--out", help="output root; writes OUT/<variant name>/")
    ] = Path("generated"),
    force: Annotated[bool, typer.Option(help="regenerate even if the input hash is unchanged")] = False,
    testbench: Annotated[
        str | None,
        typer.Option(
            "--testbench",
            metavar="SCENARIO",
            show_default=False,
            help="also write a C test bench recorded from this scenario (`make testbench`), e.g. arm_tracking",
        ),
    ] = None,
    testbench_ticks: Annotated[
        int, typer.Option(min=1, help="ticks (1 ms each) of the scenario the test bench records")
    ] = 2000,  # codegen.testbench.DEFAULT_TICKS (not imported here: the CLI stays light)
) -> None:
    """Derive the controller and write C kernels, glue, wrapper and manifest.

    Example: vdc-compose compose variants/hiab033_arm.yaml -o generated
    Example: vdc-compose compose variants/hiab033_arm.yaml --testbench arm_tracking
    """

    def run() -> None:
        from vdc_compose.pipeline import TestbenchRequest
        from vdc_compose.pipeline import compose as compose_variant

        request = TestbenchRequest(testbench, testbench_ticks) if testbench is not None else None
        start = time.perf_counter()
        result = compose_variant(variant, out, force=force, testbench=request)
        elapsed = time.perf_counter() - start
        if result.written:
            typer.echo(f"wrote {result.files} files to {result.target}/ in {elapsed:.2f} s")
        else:
            typer.echo(f"{result.target}/ is up to date (input hash {result.input_hash[:12]})")

    _guarded(run)


@app.command()
def prove(variant: VariantArg) -> None:
    """Check the virtual-power-flow cancellation and print the certificate.

    Exit 0 proven, 1 refuted, 2 bad input. Example: vdc-compose prove variants/hiab033_arm.yaml
    """

    def run() -> None:
        from vdc_compose.pipeline import derive_variant
        from vdc_compose.prove import prove as prove_derivation
        from vdc_compose.prove import summary

        certificate = prove_derivation(derive_variant(variant))
        typer.echo(summary(certificate))
        if not certificate.proven:
            raise typer.Exit(EXIT_VERIFICATION)

    _guarded(run)


@app.command()
def graph(
    variant: VariantArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="FILE.dot or FILE.svg")],
) -> None:
    """Draw the simple oriented graph (SOG) of subsystems and cutting points.

    Example: vdc-compose graph variants/hiab033_arm.yaml -o arm.svg
    """

    def run() -> None:
        from vdc_compose.sog import build_sog
        from vdc_compose.sog.picture import to_dot, to_svg
        from vdc_compose.variant import load_variant

        writers = {".dot": to_dot, ".svg": to_svg}
        if output.suffix not in writers:
            _fail(EXIT_BAD_INPUT, f"{output}: the picture must end in .dot or .svg")
        sog = build_sog(load_variant(variant))
        _write_text_atomically(output, writers[output.suffix](sog))
        typer.echo(f"wrote {output}")

    _guarded(run)


@app.command()
def urdf(
    variant: VariantArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="FILE.urdf")],
) -> None:
    """Export the rigid-body model as URDF (joint and link names as in the YAML).

    Example: vdc-compose urdf variants/hiab033_arm.yaml -o arm.urdf
    """

    def run() -> None:
        from vdc_compose.sog import build_sog
        from vdc_compose.urdf import to_urdf
        from vdc_compose.variant import load_variant

        model = load_variant(variant)
        build_sog(model)  # refuse graphs that are not trees before exporting them
        _write_text_atomically(output, to_urdf(model))
        typer.echo(f"wrote {output}")

    _guarded(run)


@app.command()
def replay(
    generated_dir: Annotated[Path, typer.Argument(help="a generated folder, e.g. generated/hiab033_arm")],
    csv_in: Annotated[Path, typer.Argument(help="CSV, one row per 1 ms tick, columns = input signal names")],
    output: Annotated[Path, typer.Option("-o", "--output", help="output CSV: output signals per tick")],
    real: Annotated[str, typer.Option(help="double or float build of the C code")] = "double",
) -> None:
    """Run a logged CSV of sensor samples through the generated C controller.

    Example: vdc-compose replay generated/hiab033_arm log.csv -o commands.csv
    """

    def run() -> None:
        from vdc_compose.runtime.replay import replay as replay_csv

        if real not in ("double", "float"):
            _fail(EXIT_BAD_INPUT, f"--real must be 'double' or 'float', not '{real}'")
        summary = replay_csv(generated_dir, csv_in, output, real=real)
        typer.echo(f"replayed {summary['ticks']} ticks into {output} "
                   f"({summary['flagged']} with a non-zero status)")  # fmt: skip

    _guarded(run)


def _timing_lines(result: dict) -> list[str]:
    s = result["step_ns"]
    lines = [f"{result['steps']} steps, flags {result['compiler_flags']}, "
             f"timer overhead {result['timer_overhead_ns']:.0f} ns subtracted",
             f"{'':18}{'median':>10}{'p99':>10}{'max':>10}  [ns]",
             f"{'controller step':18}{s['median']:10.0f}{s['p99']:10.0f}{s['max']:10.0f}"]  # fmt: skip
    for key, label in (("rnea_param_ns", "RNEA (params)"), ("rnea_ns", "RNEA (constants)")):
        if key in result:
            v = result[key]
            lines.append(f"{label:18}{v['median']:10.0f}{v['p99']:10.0f}{v['max']:10.0f}")
    lines.append(f"ratio of medians (step / RNEA): {result['ratio_median']:.2f}")
    if "jitter_max_over_median" in result:
        lines.append(f"jitter of the step, max / median: {result['jitter_max_over_median']:.1f} "
                     "(the max is set by OS preemption on a non-isolated core)")  # fmt: skip
    return lines


def _instruction_lines(counted: dict) -> list[str]:
    c = counted["instructions_per_call"]
    lines = [f"instructions per call (valgrind callgrind, {counted['steps']} steps, "
             f"flags {counted['compiler_flags']}):"]  # fmt: skip
    for key, label in (("step", "controller step"), ("rnea_param", "RNEA (params)"), ("rnea", "RNEA (constants)")):
        lines.append(f"{label:18}{c[key]:10.0f}")
    lines.append(f"ratio step / RNEA (params): {counted['ratio_step_over_rnea_param']:.2f}, "
                 f"step / RNEA (constants): {counted['ratio_step_over_rnea']:.2f}")  # fmt: skip
    return lines


@app.command()
def bench(
    generated_dir: Annotated[Path, typer.Argument(help="a generated folder")],
    as_json: Annotated[bool, typer.Option("--json", help="print the figures as JSON")] = False,
    steps: Annotated[int, typer.Option(min=1000, help="steps to time")] = 100_000,
    instructions: Annotated[
        bool,
        typer.Option(
            "--instructions",
            help="count instructions per step with valgrind callgrind instead of timing "
            "(repeatable; 2000 steps unless --steps is given)",
        ),
    ] = False,
) -> None:
    """Time the generated step beside a generated RNEA of the same arm (same binary).

    Example: vdc-compose bench generated/hiab033_arm --json
    """

    def run() -> None:
        from vdc_compose.runtime.bench import count_instructions, run_bench

        if instructions:
            figures = count_instructions(generated_dir, 2000 if steps == 100_000 else steps)
            lines = _instruction_lines(figures)
        else:
            figures = run_bench(generated_dir, steps)
            lines = _timing_lines(figures)
        typer.echo(json.dumps(figures) if as_json else "\n".join(lines))

    _guarded(run)


@app.command()
def simulate(
    variant: VariantArg,
    scenario: Annotated[str, typer.Option("--scenario", help="scenario name, e.g. arm_tracking")],
    out: Annotated[Path, typer.Option("-o", "--out", help="folder for summary.json, trace.csv, *.png")] = Path(
        "sim_out"
    ),
    check: Annotated[bool, typer.Option(help="compare with tests/golden/<scenario>; exit 1 on regression")] = False,
    update_golden: Annotated[bool, typer.Option(help="rewrite tests/golden/<scenario> deliberately")] = False,
    golden: Annotated[Path, typer.Option(help="golden root folder")] = Path("tests/golden"),
    plant: Annotated[str, typer.Option(help="'auto' (compiled C where it reproduces the golden traces: arm, "
                                            "platform; Python for the gear gap), 'compiled' or 'python'")] = "auto",
) -> None:
    """Close the loop around the generated controller on an independent plant.

    Example: vdc-compose simulate variants/hiab033_arm.yaml --scenario arm_tracking -o out
    """

    def run() -> None:
        from vdc_compose.codegen.writer import write_folder_atomically
        from vdc_compose.pipeline import compose as compose_variant
        from vdc_compose.pipeline import run_scenario
        from vdc_compose.runtime.build import cache_dir
        from vdc_compose.sim import golden as golden_files
        from vdc_compose.sim import report
        from vdc_compose.sim.scenarios import PLANT_KIND, SCENARIOS
        from vdc_compose.variant import load_variant

        if plant not in ("auto", "compiled", "python"):
            _fail(EXIT_BAD_INPUT, f"--plant must be 'auto', 'compiled' or 'python', not '{plant}'")
        PLANT_KIND.set(plant)
        if scenario not in SCENARIOS:
            _fail(EXIT_BAD_INPUT, f"unknown scenario '{scenario}'; available: {', '.join(SCENARIOS)}")
        spec = SCENARIOS[scenario]
        model = load_variant(variant)
        if model.name != spec.variant:
            _fail(EXIT_BAD_INPUT, f"scenario '{scenario}' is written for variant '{spec.variant}', "
                                  f"not '{model.name}'")  # fmt: skip
        generated = compose_variant(variant, cache_dir() / "generated").target
        start = time.perf_counter()
        with typer.progressbar(length=1000, label=f"{scenario}", file=sys.stderr) as bar:
            done = [0]

            def progress(fraction: float) -> None:
                step = int(fraction * 1000) - done[0]
                if step > 0:
                    bar.update(step)
                    done[0] += step

            result = run_scenario(scenario, model, generated, progress)
        elapsed = time.perf_counter() - start
        write_folder_atomically(out, report.files(result))
        simulated = sum(trace.time[-1] + trace.time[1] for trace in result.runs.values())
        typer.echo(f"wrote {out}/ ({simulated:.1f} s simulated in {elapsed:.1f} s, "
                   f"{simulated / elapsed:.2f}x real time)")  # fmt: skip
        for name, value in sorted(result.metrics.items()):
            typer.echo(f"  {name:45} {value:.6g}")
        if update_golden:
            write_folder_atomically(golden / scenario, golden_files.golden_files(result))
            typer.echo(f"rewrote {golden / scenario}/")
        elif check:
            problems = golden_files.compare(result, golden / scenario)
            if problems:
                typer.echo("regression against the golden traces:", err=True)
                for line in problems:
                    typer.echo(f"  {line}", err=True)
                raise typer.Exit(EXIT_VERIFICATION)
            typer.echo(f"matches {golden / scenario}/")

    _guarded(run)


@app.command()
def schema() -> None:
    """Print the JSON Schema of the variant format.

    Example: vdc-compose schema > variant.schema.json
    """
    from vdc_compose.variant.format import Variant

    typer.echo(json.dumps(Variant.model_json_schema(), indent=2))


@app.command()
def version() -> None:
    """Print the vdc-compose and CasADi versions."""
    import casadi

    typer.echo(f"vdc-compose {__version__} (CasADi {casadi.__version__})")


def main() -> None:
    app(prog_name="vdc-compose")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
