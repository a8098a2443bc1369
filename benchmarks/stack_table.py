"""Print the stack and memory table of docs/generated-folder.md from the committed manifests.

    python benchmarks/stack_table.py            # the table, Markdown
    python benchmarks/stack_table.py --check    # exit 1 if docs/generated-folder.md differs

Every figure is read from `generated/<variant>/manifest.json` (`stack_usage`, `sizes_bytes`),
which compose measures with gcc's `-fstack-usage -fcallgraph-info=su`; nothing is typed in.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOC = REPO / "docs" / "generated-folder.md"
BEGIN = "<!-- stack-table: begin (python benchmarks/stack_table.py) -->"
END = "<!-- stack-table: end -->"
ORDER = (
    "hiab033_arm",
    "hiab033_backlash",
    "hiab033_motor_slew",
    "hiab033_floating",
    "hiab033_telescope",
    "hiab033_grapple",
    "hiab033_wrist",
    "hsea_1dof",
    "hsea_1dof_linear",
    "chain_06",
    "chain_12",
    "chain_24",
)
HEADER = (
    "| variant | step frame (B) | step worst case (B) | deepest chain below step | state (B) "
    "| params (B) | sensors / references / outputs (B) | CasADi work in the state (B) "
    "| state / params in float (B) |\n"
    "|---|---|---|---|---|---|---|---|---|"
)


def _n(value: int) -> str:
    """Thousands with a thin space, as the docs write them."""
    return f"{value:,}".replace(",", " ")


def row(manifest: dict) -> str:
    """One table row of a manifest's stack and size figures."""
    prefix = manifest["prefix"]
    stack = manifest["stack_usage"]
    step = stack["entry_points"][f"{prefix}_step"]
    frames = {f["function"]: f["bytes"] for f in stack["functions"]}
    chain = [
        f"`{name.removeprefix(prefix + '_')}` ({_n(frames[name])})"
        for name in step["deepest_chain"][1:]
        if name in frames
    ]
    double, single = manifest["sizes_bytes"]["double"], manifest["sizes_bytes"]["float"]
    cells = [
        f"`{manifest['variant']}`",
        _n(step["frame_bytes"]),
        _n(step["worst_case_bytes"]),
        ", ".join(chain) or "none",
        _n(double["state"]),
        _n(double["params"]),
        f"{_n(double['sensors'])} / {_n(double['references'])} / {_n(double['outputs'])}",
        _n(double["casadi_work"]["total"]),
        f"{_n(single['state'])} / {_n(single['params'])}",
    ]
    return "| " + " | ".join(cells) + " |"


def table(generated: Path = REPO / "generated") -> str:
    """The whole table, shipped folders in a fixed order, any other folder after them."""
    names = [p.parent.name for p in sorted(generated.glob("*/manifest.json"))]
    ordered = [n for n in ORDER if n in names] + [n for n in names if n not in ORDER]
    rows = []
    for name in ordered:
        manifest = json.loads((generated / name / "manifest.json").read_text())
        if manifest.get("stack_usage", {}).get("entry_points"):
            rows.append(row(manifest))
    return "\n".join([HEADER, *rows])


def documented(text: str) -> str:
    """The table between the markers of docs/generated-folder.md."""
    start, stop = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[start:stop].strip()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with docs/generated-folder.md")
    parser.add_argument("--write", action="store_true", help="rewrite the table in docs/generated-folder.md")
    args = parser.parse_args()
    current = table()
    if args.check:
        if documented(DOC.read_text()) != current:
            print("docs/generated-folder.md: the stack table differs from the manifests; run with --write")
            return 1
        return 0
    if args.write:
        text = DOC.read_text()
        start, stop = text.index(BEGIN) + len(BEGIN), text.index(END)
        DOC.write_text(text[:start] + "\n" + current + "\n" + text[stop:])
        return 0
    print(current)
    return 0


if __name__ == "__main__":
    sys.exit(main())
