"""Peak memory of ``vdc-compose replay`` on a large CSV (issue 11, item 12).

Composes the flagship variant into a scratch folder, writes a CSV of SIZE_MB megabytes
(nominal rows), replays it in a child process and prints the child's peak RSS, beside the
same replay of a 30-row file. Run: ``python benchmarks/replay_memory.py [SIZE_MB]``.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
_MEASURE = (
    "import json, resource, subprocess, sys\n"
    "done = subprocess.run(sys.argv[1:], capture_output=True, text=True)\n"
    "print(json.dumps({'code': done.returncode, 'stderr': done.stderr,\n"
    "                  'rss_mb': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))\n"
)


def _rss_mb(generated: Path, csv_in: Path, csv_out: Path) -> tuple[float, float]:
    command = [sys.executable, "-c", _MEASURE, sys.executable, "-m", "vdc_compose", "replay", str(generated),
               str(csv_in), "-o", str(csv_out)]  # fmt: skip
    start = time.perf_counter()
    result = json.loads(subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=True).stdout)
    if result["code"] != 0:
        raise SystemExit(result["stderr"])
    return result["rss_mb"], time.perf_counter() - start


def main(size_mb: float = 200.0) -> None:
    from vdc_compose import Controller
    from vdc_compose.pipeline import compose

    with tempfile.TemporaryDirectory(prefix="vdc-replay-bench-") as scratch:
        work = Path(scratch)
        generated = compose(REPO / "variants" / "hiab033_arm.yaml", work / "generated").target
        controller = Controller(generated)
        columns = ["time", *controller.sensor_names, *controller.reference_names]
        values = {name: 5.0e6 for name in controller.sensor_names} | {"p_s": 20.0e6, "p_t": 0.0}
        row = ",".join(repr(float(values.get(c, 0.1))) for c in columns) + "\n"
        header = ",".join(columns) + "\n"
        (work / "small.csv").write_text(header + row * 30)
        rows = int(size_mb * 1e6 / len(row))
        with (work / "large.csv").open("w") as handle:
            handle.write(header)
            for _ in range(rows // 1000):
                handle.write(row * 1000)
        size = (work / "large.csv").stat().st_size / 1e6
        small, _ = _rss_mb(generated, work / "small.csv", work / "small_out.csv")
        large, seconds = _rss_mb(generated, work / "large.csv", work / "large_out.csv")
        own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024
        print(json.dumps({"csv_mb": round(size, 1), "rows": rows // 1000 * 1000, "rss_mb_30_rows": round(small, 1),
                          "rss_mb_large": round(large, 1), "seconds_large": round(seconds, 1),
                          "bench_process_rss_mb": own}))  # fmt: skip


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 200.0)
