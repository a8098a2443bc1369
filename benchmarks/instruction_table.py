"""Instructions per step of every shipped generated folder, adaptation as composed and with
every group on, beside the generated RNEAs and Pinocchio's native rnea (callgrind).

    python benchmarks/instruction_table.py [--no-pinocchio] [FOLDER ...]

Prints a Markdown table (the one in docs/performance.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

from vdc_compose.runtime.bench import count_instructions

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    pinocchio = "--no-pinocchio" not in argv
    folders = [Path(a) for a in argv if not a.startswith("--")] or sorted(
        p.parent for p in (REPO / "generated").glob("*/manifest.json")
    )
    print("| variant | step | step, every adaptation group on | parametric RNEA | ratio (off / on) "
          "| Pinocchio rnea | step / Pinocchio |")
    print("|---|---|---|---|---|---|---|")
    for folder in folders:
        off = count_instructions(folder, pinocchio=pinocchio)
        on = count_instructions(folder, adapt=True)
        c_off, c_on = off["instructions_per_call"], on["instructions_per_call"]
        native = c_off.get("pinocchio_rnea")
        native_text = f"{native:,.0f} | {c_off['step'] / native:.2f}" if native else "- | -"
        print(f"| `{folder.name}` | {c_off['step']:,.0f} | {c_on['step']:,.0f} | {c_off['rnea_param']:,.0f} "
              f"| {c_off['step'] / c_off['rnea_param']:.2f} / {c_on['step'] / c_on['rnea_param']:.2f} "
              f"| {native_text} |", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
