"""Batch benchmark: runs per minute of the ci-smoke sweep scaled to 8 samples, with a process pool of 1 and 2
workers and a Dask LocalCluster of 2, in one call; the Dask overhead per task against the 2-worker pool.

    python bench/batch.py
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from soar.batch import run_batch  # noqa: E402

SWEEP = ROOT / "runs" / "sweeps" / "ci-smoke.toml"
SAMPLES = 8


def timed(sweep: Path, **executor) -> float:
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        run_batch(sweep, out, record="none", progress=False, **executor)
        return time.perf_counter() - started


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        sweep = Path(folder) / "bench.toml"
        sweep.write_text(SWEEP.read_text().replace("samples = 4", f"samples = {SAMPLES}").replace(
            'base = "../checks/one_thermal.toml"', f'base = "{ROOT / "runs" / "checks" / "one_thermal.toml"}"'))
        rows = [("pool, 1 worker", timed(sweep, workers=1)), ("pool, 2 workers", timed(sweep, workers=2)),
                ("Dask LocalCluster, 2 workers", timed(sweep, dask_local=2))]
    print(f"{SAMPLES} runs of {SWEEP.name} (one glider, one thermal, ~310 s simulated each), no recording, one call\n")
    print("| executor | wall s | runs per minute |")
    print("|---|---|---|")
    for name, wall in rows:
        print(f"| {name} | {wall:.2f} | {60 * SAMPLES / wall:.1f} |")
    print(f"\nDask LocalCluster overhead per task against the 2-worker pool: "
          f"{(rows[2][1] - rows[1][1]) / SAMPLES * 1000:.0f} ms (cluster start-up included)")


if __name__ == "__main__":
    main()
