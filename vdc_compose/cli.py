"""The ``vdc-compose`` command line: thin; parses, calls the library, prints.

Exit codes (DESIGN.md): 0 success, 1 a verification failed, 2 bad input (the message
names file, line and field). Nothing is written on exit 1 or 2.
"""

from __future__ import annotations

import errno
import json
import logging
import sys
import time
from collections.abc import Callable
from enum import StrEnum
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
    add_completion=True,
    pretty_exceptions_enable=False,
)


class Precision(StrEnum):
    """Floating-point type of a build of the generated C (``VDC_REAL``)."""

    double = "double"
    float = "float"


class PlantChoice(StrEnum):
    """Which implementation of the simulated plant integrates the scenario."""

    auto = "auto"
    compiled = "compiled"
    python = "python"


def _version(value: bool) -> None:
    if value:
        import casadi

        typer.echo(f"vdc-compose {__version__} (CasADi {casadi.__version__})")
        raise typer.Exit()


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="print the vdc-compose and CasADi versions and exit"
        ),
    ] = False,
    verbose: Annotated[
        int, typer.Option("--verbose", "-v", count=True, help="more notes on stderr (-v: progress notes, -vv: debug)")
    ] = 0,
    quiet: Annotated[bool, _flag("--quiet", "-q", help="errors only on stderr, no warnings")] = False,
) -> None:
    """Compose verified VDC controllers for hydraulic manipulators: YAML in, C99 out."""
    _configure_logging(logging.ERROR if quiet else (logging.DEBUG if verbose > 1 else
                       logging.INFO if verbose else logging.WARNING))  # fmt: skip


def _configure_logging(level: int) -> None:
    """The library logs under ``vdc_compose``; the CLI shows it on stderr as ``warning: ...``."""
    logger = logging.getLogger("vdc_compose")
    logger.setLevel(level)
    logging.getLogger("vdc_compose.input").setLevel(level)
    if not any(getattr(h, "_vdc_cli", False) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(tag)s: %(message)s"))
        handler.addFilter(_tag_level)
        handler._vdc_cli = True
        logger.addHandler(handler)


def _tag_level(record: logging.LogRecord) -> bool:
    record.tag = {"DEBUG": "debug", "INFO": "note", "WARNING": "warning"}.get(record.levelname, "error")
    return True


def _flag(*names: str, help: str, **extra):
    """An on/off switch: shown as ``--name`` with its help, no ``<bool>`` label or default."""
    return typer.Option(*names, help=help, show_default=False, metavar="", **extra)


VariantArg = Annotated[Path, typer.Argument(help="variant file, e.g. variants/hiab033_arm.yaml",
                                            show_default=False)]  # fmt: skip
StrictOption = Annotated[bool, _flag("--strict", help="treat implausible values (likely unit slips) as errors, exit 2")]


class _OncePerMessage(logging.Filter):
    """A variant loaded twice in one command (simulate) warns once."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if message in self.seen:
            return False
        self.seen.add(message)
        return True


def _print_input_warnings() -> None:
    """Warnings about the input (vdc_compose.input) go to stderr as ``warning: file:line: ...``."""
    logger = logging.getLogger("vdc_compose.input")
    if not logger.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("warning: %(message)s"))
        handler.addFilter(_OncePerMessage())
        logger.addHandler(handler)
        logger.propagate = False


def _fail(code: int, message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _refuse_overwriting(output: Path, source: Path, wrong_suffixes: tuple[str, ...], what: str) -> None:
    """Exit 2 before any work when ``output`` is the input file itself (through another spelling
    or a link too) or ends like an input of that command (a variant or module file for a URDF,
    a URDF for a skeleton): the write would replace a user's file with another format."""
    from vdc_compose.runtime.replay import same_file

    if same_file(output, source):
        _fail(EXIT_BAD_INPUT, f"{output}: is the input {source} (the same file); writing {what} would replace it: "
              "give another -o")  # fmt: skip
    if output.suffix.lower() in wrong_suffixes:
        _fail(EXIT_BAD_INPUT, f"{output}: a {output.suffix} name for {what} (would an input file be replaced?); "
              "give another -o")  # fmt: skip


def _guarded(action: Callable[[], None]) -> None:
    """Run ``action``; turn user mistakes into one-paragraph messages and exit codes."""
    from jinja2 import TemplateNotFound

    from vdc_compose.codegen.fused_step import FusedEmissionError
    from vdc_compose.codegen.stack_usage import StackUsageError
    from vdc_compose.codegen.testbench import TestbenchError
    from vdc_compose.codegen.writer import DiskWriteError, OutputFolderError
    from vdc_compose.pipeline import ProofRefuted
    from vdc_compose.prove import summary
    from vdc_compose.runtime.build import CacheSettingError, CompileError
    from vdc_compose.runtime.controller import GeneratedFolderError
    from vdc_compose.runtime.replay import ReplayInputError
    from vdc_compose.variant.loader import VariantError

    _print_input_warnings()
    try:
        action()
    except VariantError as exc:
        _fail(EXIT_BAD_INPUT, str(exc))
    except (GeneratedFolderError, ReplayInputError, TestbenchError, OutputFolderError, CacheSettingError) as exc:
        _fail(EXIT_BAD_INPUT, str(exc))
    except FusedEmissionError as exc:
        _fail(EXIT_BAD_INPUT, f"{exc}; compose it without --fuse")
    except ProofRefuted as exc:
        typer.echo(summary(exc.certificate), err=True)
        _fail(EXIT_VERIFICATION, "the stability certificate is refuted; no code was written")
    except (CompileError, StackUsageError) as exc:
        _fail(EXIT_VERIFICATION, str(exc))
    except DiskWriteError as exc:
        _fail(EXIT_VERIFICATION, f"{exc}; nothing was changed")
    except TemplateNotFound as exc:  # an OSError too: before it
        from vdc_compose.codegen.emit import TEMPLATES

        _fail(EXIT_VERIFICATION, f"broken installation: template '{exc.name}' not found in {TEMPLATES}; "
                                 "reinstall vdc-compose")  # fmt: skip
    except OSError as exc:
        _fail(_os_error_code(exc), _os_error_text(exc))


# errors of the machine, not of the user's input: exit 1
_MACHINE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.ENOMEM, errno.EMFILE, errno.ENFILE}


def _os_error_code(exc: OSError) -> int:
    return EXIT_VERIFICATION if exc.errno in _MACHINE_ERRNOS else EXIT_BAD_INPUT


def _os_error_text(exc: OSError) -> str:
    path = exc.filename if exc.filename is not None else "(the operating system named no path)"
    return f"{path}: {exc.strerror or exc}"


@app.command()
def compose(
    variant: VariantArg,
    out: Annotated[Path, typer.Option("-o", "--out", help="output root; writes OUT/<variant name>/")] = Path(
        "generated"
    ),
    force: Annotated[bool, _flag("--force", help="regenerate even if the input hash is unchanged")] = False,
    testbench: Annotated[
        str | None,
        typer.Option(
            "--testbench",
            metavar="SCENARIO",
            show_default=False,
            help="also write a C test bench recorded from this scenario (`make testbench`): a scenario file "
            "(FILE.yaml) or a shipped name, e.g. arm_tracking",
        ),
    ] = None,
    testbench_ticks: Annotated[
        int, typer.Option(min=1, help="ticks (1 ms each) of the scenario the test bench records")
    ] = 2000,  # codegen.testbench.DEFAULT_TICKS (not imported here: the CLI stays light)
    strict: StrictOption = False,
    fmu_file: Annotated[
        Path | None,
        typer.Option(
            "--fmu",
            metavar="X.fmu",
            show_default=False,
            help="also export the composed folder as an FMI 2.0 FMU (as `vdc-compose fmu`)",
        ),
    ] = None,  # fmt: skip
    as_json: Annotated[
        bool, _flag("--json", help="print what was written as JSON (target, files, hash, certificate)")
    ] = False,
    fuse: Annotated[
        bool,
        _flag(
            "--fuse",
            help="fused emission into OUT/<variant name>-fused/: every kernel of the step composed into one "
            "CasADi function (two with adaptation switches), common subexpressions shared across kernels. "
            "Trades the modularity of the C files (one file per subsystem, a kind's kernel text the same in "
            "every variant) for speed; same public C API, guards, status bits and safe state",
        ),
    ] = False,
) -> None:
    """Derive the controller and write C kernels, glue, wrapper and manifest.

    Example: vdc-compose compose variants/hiab033_arm.yaml -o generated
    Example: vdc-compose compose variants/hiab033_arm.yaml --testbench arm_tracking
    Example: vdc-compose compose variants/hiab033_arm.yaml --fmu hiab033_arm.fmu
    Example: vdc-compose compose variants/hiab033_arm.yaml --fuse -o /tmp/out
    """

    def run() -> None:
        from vdc_compose.pipeline import TestbenchRequest
        from vdc_compose.pipeline import compose as compose_variant

        if fmu_file is not None and fmu_file.suffix != ".fmu":
            _fail(EXIT_BAD_INPUT, f"--fmu {fmu_file}: an FMU file name ends in .fmu")
        request = TestbenchRequest(testbench, testbench_ticks) if testbench is not None else None
        start = time.perf_counter()
        result = compose_variant(variant, out, force=force, testbench=request, strict=strict, fuse=fuse)
        elapsed = time.perf_counter() - start
        if as_json:
            certificate = result.certificate.status if result.certificate is not None else None
            typer.echo(json.dumps({"target": str(result.target), "written": result.written, "files": result.files,
                                   "input_hash": result.input_hash, "certificate": certificate,
                                   "seconds": round(elapsed, 3)}, indent=2))  # fmt: skip
        elif result.written:
            typer.echo(f"wrote {result.files} files to {result.target}/ in {elapsed:.2f} s")
            if result.certificate is not None and result.certificate.status == "CHECKED":
                n = len(result.certificate.float_tests)
                typer.echo(f"certificate CHECKED, not PROVEN: {n} identit{'y' if n == 1 else 'ies'} decided "
                           f"by a floating-point test only (see {result.target}/proof.md)", err=True)  # fmt: skip
        else:
            typer.echo(f"{result.target}/ is up to date (input hash {result.input_hash[:12]})")
        if fmu_file is not None:
            from vdc_compose.runtime.fmu import write_fmu

            write_fmu(result.target, fmu_file)
            typer.echo(f"wrote {fmu_file}", err=as_json)

    _guarded(run)


@app.command()
def prove(
    variant: VariantArg,
    strict: StrictOption = False,
    as_json: Annotated[bool, _flag("--json", help="print the certificate as JSON")] = False,
) -> None:
    """Check the virtual-power-flow cancellation and print the certificate.

    Exit 0 proven or checked (an identity only by a floating-point test), 1 refuted or no
    certificate, 2 bad input. Example: vdc-compose prove variants/hiab033_arm.yaml --json
    """

    def run() -> None:
        from vdc_compose.pipeline import derive_variant
        from vdc_compose.prove import certificate_json, summary
        from vdc_compose.prove import prove as prove_derivation

        certificate = prove_derivation(derive_variant(variant, strict=strict))
        typer.echo(json.dumps(certificate_json(certificate), indent=2) if as_json else summary(certificate))
        if certificate.refuted or certificate.uncertified:
            raise typer.Exit(EXIT_VERIFICATION)

    _guarded(run)


@app.command()
def graph(
    variant: VariantArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="FILE.dot, FILE.svg, FILE.png or FILE.pdf")],
) -> None:
    """Draw the simple oriented graph (SOG) of subsystems and cutting points.

    DOT and SVG need nothing else; PNG and PDF are drawn with matplotlib (the `sim` extra).
    Example: vdc-compose graph variants/hiab033_arm.yaml -o arm.svg
    """

    def run() -> None:
        from vdc_compose.codegen.writer import write_file_atomically
        from vdc_compose.sog import build_sog
        from vdc_compose.sog.picture import to_dot, to_svg
        from vdc_compose.variant import load_variant

        writers = {".dot": to_dot, ".svg": to_svg}
        suffix = output.suffix.lower()
        if suffix not in (*writers, ".png", ".pdf"):
            _fail(EXIT_BAD_INPUT, f"{output}: the picture must end in .dot, .svg, .png or .pdf")
        sog = build_sog(load_variant(variant))
        if suffix in writers:
            content = writers[suffix](sog).encode()
        else:
            try:
                import matplotlib  # noqa: F401
            except ImportError:
                _fail(EXIT_BAD_INPUT, f"{output}: PNG and PDF pictures need matplotlib "
                      "(pip install 'vdc-compose[sim]'); .svg and .dot need nothing")  # fmt: skip
            from vdc_compose.sog.picture import image_bytes

            content = image_bytes(sog, suffix)
        write_file_atomically(output, content)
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
        from vdc_compose.codegen.writer import write_file_atomically
        from vdc_compose.sog import build_sog
        from vdc_compose.urdf import to_urdf
        from vdc_compose.variant import load_variant

        _refuse_overwriting(output, variant, (".yaml", ".yml"), "the URDF")
        model = load_variant(variant)
        build_sog(model)  # refuse graphs that are not trees before exporting them
        write_file_atomically(output, to_urdf(model).encode())
        typer.echo(f"wrote {output}")

    _guarded(run)


@app.command("from-urdf")
def from_urdf(
    urdf_file: Annotated[Path, typer.Argument(help="a URDF file, e.g. robot.urdf", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", help="the variant skeleton to write (YAML)")],
) -> None:
    """Write a variant skeleton from a URDF: links, joints, inertias, limits; actuators left to add.

    Needs the urdf extra (pip install "vdc-compose[urdf]").
    Example: vdc-compose from-urdf robot.urdf -o variants/robot.yaml
    """

    def run() -> None:
        try:
            import yourdfpy  # noqa: F401
        except ImportError:
            _fail(EXIT_BAD_INPUT, 'from-urdf reads URDF with yourdfpy: pip install "vdc-compose[urdf]"')
        from vdc_compose.codegen.writer import write_file_atomically
        from vdc_compose.urdf_import import read_urdf, skeleton_yaml

        if not urdf_file.is_file():
            _fail(EXIT_BAD_INPUT, f"{urdf_file}: no such file")
        _refuse_overwriting(output, urdf_file, (".urdf", ".xml", ".xacro"), "the variant skeleton")
        write_file_atomically(output, skeleton_yaml(read_urdf(urdf_file)).encode())
        typer.echo(f"wrote {output} (add the actuators listed at its top before composing)")

    _guarded(run)


@app.command()
def replay(
    generated_dir: Annotated[Path, typer.Argument(help="a generated folder, e.g. generated/hiab033_arm")],
    csv_in: Annotated[Path, typer.Argument(help="CSV, one row per 1 ms tick, columns = input signal names")],
    output: Annotated[Path, typer.Option("-o", "--output", help="output CSV: output signals per tick")],
    real: Annotated[Precision, typer.Option(help="build of the C code the rows run through")] = Precision.double,
    allow_nonfinite: Annotated[
        bool, _flag("--allow-nonfinite", help="accept cells spelled nan, inf or -inf (to replay sensor faults)")
    ] = False,
) -> None:
    """Run a logged CSV of sensor samples through the generated C controller.

    Example: vdc-compose replay generated/hiab033_arm log.csv -o commands.csv
    """

    def run() -> None:
        from vdc_compose.runtime.replay import replay as replay_csv

        summary = replay_csv(generated_dir, csv_in, output, real=real.value, allow_nonfinite=allow_nonfinite)
        typer.echo(f"replayed {summary['ticks']} ticks into {output} "
                   f"({summary['flagged']} with a non-zero status; units in {summary['units']})")  # fmt: skip

    _guarded(run)


@app.command()
def fmu(
    generated_dir: Annotated[Path, typer.Argument(help="a generated folder, e.g. generated/hiab033_arm")],
    output: Annotated[Path, typer.Option("-o", "--output", help="the FMU file to write, e.g. hiab033_arm.fmu")],
    binary: Annotated[
        bool,
        typer.Option(
            "--binary/--no-binary",
            help="also compile the binary of this platform (binaries/linux64/); else sources only",
        ),
    ] = True,
) -> None:
    """Export a generated controller as an FMI 2.0 co-simulation FMU (source code + binary).

    Every manifest signal is an input or output with its unit, every parameter element a
    tunable parameter, the control period (1 ms) the communication step.
    Example: vdc-compose fmu generated/hiab033_arm -o hiab033_arm.fmu
    """

    def run() -> None:
        from vdc_compose.runtime.fmu import write_fmu

        if output.suffix != ".fmu":
            _fail(EXIT_BAD_INPUT, f"{output}: an FMU file name ends in .fmu")
        write_fmu(generated_dir, output, binary=binary)
        typer.echo(f"wrote {output}")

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
             f"flags {counted['compiler_flags']}, adaptation {counted['adaptation']}):"]  # fmt: skip
    labels = (("step", "controller step"), ("rnea_param", "RNEA (params)"), ("rnea", "RNEA (constants)"),
              ("pinocchio_rnea", "Pinocchio rnea"))  # fmt: skip
    lines += [f"{label:18}{c[key]:10.0f}" for key, label in labels if key in c]
    lines.append(f"ratio step / RNEA (params): {counted['ratio_step_over_rnea_param']:.2f}, "
                 f"step / RNEA (constants): {counted['ratio_step_over_rnea']:.2f}"
                 + (f", step / Pinocchio rnea: {counted['ratio_step_over_pinocchio_rnea']:.2f}"
                    if "pinocchio_rnea" in c else ""))  # fmt: skip
    return lines


@app.command()
def bench(
    generated_dir: Annotated[Path, typer.Argument(help="a generated folder")],
    as_json: Annotated[bool, _flag("--json", help="print the figures as JSON")] = False,
    steps: Annotated[int, typer.Option(min=1000, help="steps to time")] = 100_000,
    instructions: Annotated[
        bool,
        _flag(
            "--instructions",
            help="count instructions per step with valgrind callgrind instead of timing "
            "(repeatable; 2000 steps unless --steps is given)",
        ),
    ] = False,
    adapt: Annotated[bool, _flag("--adapt", help="switch every adaptation group on (default: as composed)")] = False,
    pinocchio: Annotated[
        bool, _flag("--pinocchio", help="with --instructions: also count Pinocchio's native rnea on the URDF")
    ] = False,
) -> None:
    """Time the generated step beside a generated RNEA of the same arm (same binary).

    Example: vdc-compose bench generated/hiab033_arm --json
    Example: vdc-compose bench generated/hiab033_arm --instructions --adapt
    """

    def run() -> None:
        from vdc_compose.runtime.bench import count_instructions, run_bench

        if instructions:
            figures = count_instructions(generated_dir, 2000 if steps == 100_000 else steps, adapt=adapt,
                                         pinocchio=pinocchio)  # fmt: skip
            lines = _instruction_lines(figures)
        else:
            figures = run_bench(generated_dir, steps, adapt=adapt)
            lines = _timing_lines(figures)
        typer.echo(json.dumps(figures) if as_json else "\n".join(lines))

    _guarded(run)


def _scenario_help() -> str:
    from vdc_compose.scenario import shipped_scenarios

    names = ", ".join(shipped_scenarios())
    return f"scenario file (FILE.yaml) or the name of a shipped one ({names})"


class _Progress:
    """A progress bar on a terminal; one line per 10 % when stderr is piped or logged."""

    def __init__(self, label: str):
        self.label, self.tty, self.shown = label, sys.stderr.isatty(), 0
        self.bar = typer.progressbar(length=1000, label=label, file=sys.stderr) if self.tty else None

    def __enter__(self):
        if self.bar is not None:
            self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)

    def __call__(self, fraction: float) -> None:
        done = min(int(fraction * 1000), 1000)
        if self.bar is not None:
            if done > self.shown:
                self.bar.update(done - self.shown)
                self.shown = done
        elif done // 100 > self.shown // 100:
            self.shown = done
            typer.echo(f"{self.label}: {done // 10} %", err=True)


@app.command()
def simulate(
    variant: VariantArg,
    scenario: Annotated[str, typer.Option("--scenario", help=_scenario_help())],
    out: Annotated[Path, typer.Option("-o", "--out", help="folder for summary.json, trace.csv, *.png")] = Path(
        "sim_out"
    ),
    check: Annotated[
        bool,
        _flag(
            "--check",
            help="compare with tests/golden/<scenario> and require the scenario's "
            "acceptance; exit 1 on a regression or a failed acceptance",
        ),
    ] = False,
    update_golden: Annotated[
        bool, _flag("--update-golden", help="rewrite tests/golden/<scenario> deliberately")
    ] = False,
    golden: Annotated[Path, typer.Option(help="golden root folder")] = Path("tests/golden"),
    plant: Annotated[
        PlantChoice,
        typer.Option(
            help="auto and compiled: the plant compiled to C (one library per topology); python: the reference plant"
        ),
    ] = PlantChoice.auto,
    as_json: Annotated[bool, _flag("--json", help="print summary.json to stdout instead of the table")] = False,
    python_loop: Annotated[
        bool,
        _flag(
            "--python-loop",
            help="run every period in the Python reference loop instead of C blocks (slower, "
            "same traces; for debugging)",
        ),
    ] = False,
) -> None:
    """Close the loop around the generated controller on an independent plant.

    A scenario file names joints and signals only, so it runs on any variant that has them.
    Example: vdc-compose simulate variants/hiab033_arm.yaml --scenario arm_tracking -o out
    Example: vdc-compose simulate my_crane.yaml --scenario scenarios/lift_and_slew.yaml
    """

    def run() -> None:
        from vdc_compose.codegen.writer import user_files, write_folder_atomically
        from vdc_compose.pipeline import simulate as simulate_variant
        from vdc_compose.sim import golden as golden_files
        from vdc_compose.sim import report
        from vdc_compose.sim.closed_loop import LOOP_KIND

        user_files(out, "simulate")  # refuse a folder of the user's before simulating
        with _Progress(Path(scenario).stem) as progress:
            token = LOOP_KIND.set("python" if python_loop else "auto")  # not a compose input: set here
            try:
                done = simulate_variant(variant, scenario, plant.value, progress)
            finally:
                LOOP_KIND.reset(token)
        result = done.result
        if update_golden:
            user_files(golden / result.scenario, "golden")
        timing = {"simulated_s": round(done.simulated_s, 3), "wall_s": round(done.wall_s, 3),
                  "status_s": done.status_s}  # fmt: skip
        write_folder_atomically(out, report.files(result, **timing), command="simulate")
        if as_json:
            typer.echo(json.dumps(report.summary(result, **timing), indent=2))
        else:
            typer.echo(f"wrote {out}/ ({done.simulated_s:.1f} s simulated in {done.wall_s:.1f} s, "
                       f"{done.simulated_s / done.wall_s:.2f}x real time)")  # fmt: skip
            for name, value in sorted(result.metrics.items()):
                typer.echo(f"  {name:45} {value:.6g}")
            for run_name, bits in sorted(done.status_s.items()):  # what the controller flagged, and how long
                flagged = ", ".join(f"{bit} {seconds:.3g} s" for bit, seconds in bits.items())
                typer.echo(f"  flagged  {run_name}: {flagged}")
            for text, holds in result.acceptance.items():
                typer.echo(f"  {'PASS' if holds else 'FAIL'}  {text}")
        if update_golden:
            write_folder_atomically(golden / result.scenario, golden_files.golden_files(result), command="golden")
            typer.echo(f"rewrote {golden / result.scenario}/", err=as_json)
        elif check:
            problems = golden_files.compare(result, golden / result.scenario)
            problems += [f"acceptance failed: {text}" for text, holds in result.acceptance.items() if not holds]
            if problems:
                typer.echo("regression against the golden traces or the acceptance:", err=True)
                for line in problems:
                    typer.echo(f"  {line}", err=True)
                raise typer.Exit(EXIT_VERIFICATION)
            typer.echo(f"matches {golden / result.scenario}/", err=as_json)

    _guarded(run)


def _need_sweep_extra() -> None:
    """Exit 2 with the install line when Dask or pyarrow is missing."""
    import importlib.util

    missing = [name for name in ("distributed", "pyarrow") if importlib.util.find_spec(name) is None]
    if missing:
        _fail(EXIT_BAD_INPUT, f"sweeps need {' and '.join(missing)}: pip install \"vdc-compose[sweep]\"")


class _SweepProgress:
    """Runs done / total, rate, ETA and failures: one rewritten line on a terminal, else a
    line per 10 % of the runs."""

    def __init__(self):
        self.tty, self.shown = sys.stderr.isatty(), 0  # tenths shown

    def __call__(self, state) -> None:
        todo = state.total - state.skipped
        if state.done == 0:
            typer.echo(state.line(), err=True)
        elif self.tty:
            typer.echo(f"\r{state.line()}", err=True, nl=state.done == todo)
        elif (10 * state.done) // todo > self.shown:
            self.shown = (10 * state.done) // todo
            typer.echo(state.line(), err=True)


@app.command()
def sweep(
    sweep_file: Annotated[Path, typer.Argument(help="sweep file, e.g. lift_boom_spread.yaml", show_default=False)],
    out: Annotated[
        Path | None, typer.Option("-o", "--out", help="results folder (default: sweep_out/<sweep name>)")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            metavar="ADDRESS",
            help="an existing Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster on this machine)",
        ),
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", min=1, help="worker processes of the LocalCluster (default: cores)")
    ] = None,
    retry_failed: Annotated[bool, typer.Option(help="run again the runs recorded with an error")] = False,
) -> None:
    """Run variants x scenarios x perturbations on Dask; write Parquet results (resumable).

    Re-running the same sweep into the same folder runs only the missing runs.
    Example: vdc-compose sweep lift_boom_spread.yaml -o sweep_out/spread --workers 2
    """

    def run() -> None:
        _need_sweep_extra()
        from vdc_compose.sweep import load_sweep
        from vdc_compose.sweep.run import run_sweep

        if scheduler is not None and workers is not None:
            _fail(EXIT_BAD_INPUT, "--workers sets the size of the local cluster; with --scheduler the cluster "
                  "has its own workers")  # fmt: skip
        plan = load_sweep(sweep_file)
        folder = out if out is not None else Path("sweep_out") / plan.sweep.name
        try:
            done = run_sweep(plan, folder, scheduler, workers, _SweepProgress(), retry_failed)
        except KeyboardInterrupt:
            typer.echo(f"interrupted; the finished runs are in {folder}/runs/: run the same command again to "
                       "resume", err=True)  # fmt: skip
            raise typer.Exit(130) from None
        typer.echo(f"wrote {done.results} ({done.runs} runs: {done.ran} now, {done.skipped} before; "
                   f"{done.failed} failed) in {done.wall_s:.1f} s")  # fmt: skip
        typer.echo(f"report: vdc-compose sweep-report {folder}")

    _guarded(run)


@app.command("sweep-report")
def sweep_report(
    folder: Annotated[Path, typer.Argument(help="a sweep's results folder", show_default=False)],
    metric: Annotated[
        str | None,
        typer.Option(
            "--metric",
            help="rank worst cases by this metric (default: the left side of "
            "the scenario's first acceptance expression), e.g. rmse_deg.vdc.lift",
        ),
    ] = None,
    worst: Annotated[int, typer.Option(min=1, help="worst cases listed per variant x scenario")] = 3,
    plots: Annotated[bool, typer.Option(help="write the plots to DIR/report/")] = True,
) -> None:
    """Pass rate and worst cases per variant x scenario; plots of every metric.

    Example: vdc-compose sweep-report sweep_out/lift_boom_spread --metric rmse_deg.vdc.lift
    """

    def run() -> None:
        _need_sweep_extra()
        from vdc_compose.sweep.report import report

        lines, written = report(folder, metric, worst, plots)
        typer.echo("\n".join(lines))
        if written:
            typer.echo(f"wrote {len(written)} plots to {written[0].parent}/")

    _guarded(run)


@app.command()
def schema(
    resolved: Annotated[
        bool, _flag("--resolved", help="the schema of the model after includes are merged, not of the files")
    ] = False,
    scenario: Annotated[bool, _flag("--scenario", help="the schema of scenario files instead")] = False,
) -> None:
    """Print the JSON Schema of variant files as written (include: and overrides allowed).

    Point an editor's YAML language server at it to check files while typing, e.g. with a first
    line `# yaml-language-server: $schema=variant.schema.json`.
    Example: vdc-compose schema > variant.schema.json
    """
    from vdc_compose.variant.format import Variant
    from vdc_compose.variant.written_schema import as_written

    if scenario:
        from vdc_compose.scenario.schema import Scenario

        resolved_schema = Scenario.model_json_schema()
    else:
        resolved_schema = Variant.model_json_schema()
    typer.echo(json.dumps(resolved_schema if resolved else as_written(resolved_schema), indent=2))


@app.command()
def version() -> None:
    """Print the vdc-compose and CasADi versions."""
    import casadi

    typer.echo(f"vdc-compose {__version__} (CasADi {casadi.__version__})")


def main() -> None:
    app(prog_name="vdc-compose")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
