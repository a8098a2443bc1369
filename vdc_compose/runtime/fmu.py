"""Export a generated controller folder as an FMI 2.0 co-simulation FMU (source code + linux64).

The layout follows the modelica Reference-FMUs: ``modelDescription.xml`` (every manifest
signal with its unit and causality, every parameter element as a tunable parameter, the
control period as the communication step), ``sources/`` (the controller's C files, the
FMI glue ``<prefix>_fmu.c`` and the FMI 2.0 headers, the compiled ones listed under
``SourceFiles``) and ``binaries/linux64/<prefix>.so``. The generated folder is only read:
the PLC file set never holds FMI code.
"""

from __future__ import annotations

import math
import os
import platform
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import jinja2

from vdc_compose import __version__
from vdc_compose.package_data import templates_dir
from vdc_compose.runtime.build import STRICT_FLAGS, CompileError, compiler
from vdc_compose.runtime.controller import GeneratedFolderError, read_manifest

FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed entry times: the same folder gives the same bytes
BLOCKS = {"sensor": "VDC_FMU_SENSORS", "reference": "VDC_FMU_REFERENCES", "output": "VDC_FMU_OUTPUTS"}


@dataclass(frozen=True)
class FmuVariable:
    """One scalar of modelDescription.xml and, for Reals, its place in the C structs."""

    index: int  # 1-based position in ModelVariables
    vr: int
    name: str
    type: str  # Real or Integer
    causality: str
    variability: str
    initial: str | None
    start: str | None
    unit: str | None
    description: str
    block: str = ""  # C: which struct of the instance
    struct: str = ""  # C: its type
    member: str = ""  # C: the member designator inside it


def _xml_double(value: float) -> str:
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return repr(float(value))


def _guid(manifest: dict) -> str:
    digest = manifest["input_hash"]
    return "{" + "-".join((digest[:8], digest[8:12], digest[12:16], digest[16:20], digest[20:32])) + "}"


def fmu_variables(manifest: dict) -> list[FmuVariable]:
    """Inputs, outputs, status and parameter elements, value references 1.. in that order."""
    prefix = manifest["prefix"]
    rows: list[dict] = []
    for signal in manifest["inputs"]:
        kind = signal["kind"]
        rows.append({"name": signal["name"], "type": "Real", "causality": "input", "variability": "continuous",
                     "initial": None, "start": "0.0", "unit": signal["unit"], "description": signal["description"],
                     "block": BLOCKS[kind], "struct": f"{prefix}_{kind}s_t", "member": signal["c_field"]})  # fmt: skip
    status = None
    for signal in manifest["outputs"]:
        if signal["kind"] == "status":
            status = signal
            continue
        rows.append({"name": signal["name"], "type": "Real", "causality": "output", "variability": "discrete",
                     "initial": "calculated", "start": None, "unit": signal["unit"],
                     "description": signal["description"], "block": BLOCKS["output"],
                     "struct": f"{prefix}_outputs_t", "member": signal["c_field"]})  # fmt: skip
    for p in manifest["parameters"]:
        elements = [(p["name"], p["field"], p["default"][0])] if p["size"] == 1 else [
            (f"{p['name']}[{i + 1}]", f"{p['field']}[{i}]", v) for i, v in enumerate(p["default"])
        ]  # fmt: skip
        for name, field, default in elements:
            rows.append({"name": name, "type": "Real", "causality": "parameter", "variability": "tunable",
                         "initial": "exact", "start": _xml_double(default), "unit": p["unit"],
                         "description": p["description"], "block": "VDC_FMU_PARAMS",
                         "struct": f"{prefix}_params_t", "member": f"{p['subsystem']}.{field}"})  # fmt: skip
    if status is None:
        raise GeneratedFolderError(f"manifest of {prefix} has no status output")
    n_real = len(rows)
    rows.append({"name": status["name"], "type": "Integer", "causality": "output", "variability": "discrete",
                 "initial": "calculated", "start": None, "unit": None,
                 "description": "status word, 0 = all well; bits in the header"})  # fmt: skip
    variables = []
    for i, row in enumerate(rows):
        vr = i + 1 if i < n_real else n_real + 1
        variables.append(FmuVariable(index=i + 1, vr=vr, **row))
    return variables


def _environment() -> jinja2.Environment:
    from vdc_compose.escaping import FILTERS

    loader = jinja2.FileSystemLoader(str(templates_dir()))
    env = jinja2.Environment(loader=loader, undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True, autoescape=False)  # fmt: skip
    env.filters.update(FILTERS)  # free text through the escaping filter of its target (xml_text here)
    return env


def controller_files(folder: Path, manifest: dict) -> list[str]:
    """The controller's own .c and .h files (no bench, test bench or wrapper)."""
    prefix = manifest["prefix"]
    names = {*manifest["sources"], manifest["header"], f"{prefix}_config.h"}
    for subsystem in manifest["subsystems"]:
        names.update(subsystem["kernel_files"])
    for folded in manifest.get("folded_kernels", []):  # the glue's folded kernels (codegen/folding.py)
        names.update((folded["file"], folded["file"][: -len(".c")] + ".h"))
    missing = sorted(n for n in names if not (folder / n).is_file())
    if missing:
        raise GeneratedFolderError(f"{folder}: missing {', '.join(missing)}; recompose the variant")
    return sorted(names)


def fmu_files(folder: Path) -> dict[str, bytes]:
    """Every file of the FMU but the binary, keyed by its path in the archive."""
    folder = Path(folder).resolve()
    manifest = read_manifest(folder)
    prefix = manifest["prefix"]
    variables = fmu_variables(manifest)
    env = _environment()
    sample_time = repr(float(manifest["sample_time_s"]))
    context = {
        "prefix": prefix,
        "version": __version__,
        "guid": _guid(manifest),
        "description": manifest.get("description") or prefix,
        "sample_time": sample_time,
        "stop_time": repr(2000 * float(manifest["sample_time_s"])),
        "variables": variables,
        "reals": [v for v in variables if v.type == "Real"],
        "status_vr": next(v.vr for v in variables if v.type == "Integer"),
        "outputs": [v.index for v in variables if v.causality == "output"],
        "units": sorted({v.unit for v in variables if v.unit}),
        "sources": [*manifest["sources"], f"{prefix}_fmu.c"],
    }
    comment = {v.vr: v.name.replace("*/", "* /") for v in variables}  # names never close the C comment
    context["reals"] = [
        {"vr": v.vr, "block": v.block, "struct": v.struct, "member": v.member, "comment": comment[v.vr]}
        for v in context["reals"]
    ]
    files = {"modelDescription.xml": env.get_template("fmu_modelDescription.xml.j2").render(context).encode()}
    files[f"sources/{prefix}_fmu.c"] = env.get_template("fmu.c.j2").render(context).encode()
    for header in FMI_HEADERS:
        files[f"sources/{header}"] = (templates_dir() / "fmi2" / header).read_bytes()
    for name in controller_files(folder, manifest):
        files[f"sources/{name}"] = (folder / name).read_bytes()
    return files


def platform_folder() -> str | None:
    """The FMI 2.0 binaries folder of this machine (linux64, darwin64, win64), if known."""
    system, bits = platform.system(), 64 if platform.architecture()[0] == "64bit" else 32
    names = {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}
    machine = platform.machine().lower()
    if system not in names or machine not in ("x86_64", "amd64", "i386", "i686", "x86"):
        return None
    return f"{names[system]}{bits}"


def compile_binary(files: dict[str, bytes], prefix: str) -> bytes:
    """The FMU's shared library from its own ``sources/``, in double, with the strict flags."""
    cc = compiler()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for name, data in files.items():
            if name.startswith("sources/"):
                (root / Path(name).name).write_bytes(data)
        sources = [str(root / Path(n).name) for n in files if n.startswith("sources/") and n.endswith(".c")]
        out = root / f"{prefix}.so"
        cmd = [cc, "-O2", *STRICT_FLAGS, "-fPIC", "-shared", "-DVDC_REAL=double", "-I", str(root), *sorted(sources),
               "-o", str(out), "-lm"]  # fmt: skip
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            raise CompileError(f"compiling the FMU of {prefix} failed:\n{result.stderr.strip()}")
        return out.read_bytes()


def write_fmu(folder: Path, target: Path, binary: bool = True) -> Path:
    """Write ``target`` (.fmu) from the generated ``folder``; atomically, deterministic bytes."""
    files = fmu_files(folder)
    prefix = read_manifest(Path(folder))["prefix"]
    if binary:
        where = platform_folder()
        if where is None:
            raise CompileError(f"no FMI 2.0 binaries folder for {platform.system()} {platform.machine()}")
        suffix = {"win": ".dll", "linux": ".so", "darwin": ".dylib"}[where.rstrip("0123456789")]
        files[f"binaries/{where}/{prefix}{suffix}"] = compile_binary(files, prefix)
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, suffix=".fmu.tmp")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
            for name in sorted(files):
                info = zipfile.ZipInfo(name, ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                archive.writestr(info, files[name])
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
