"""Sweep throughput and parallel efficiency of the local pool and of a dask cluster.

    python benchmarks/bench_sweep.py [--runs N ...] [--json]

For each run count N (default 8 and 24) the same fresh sweep (multi-body plant, cubic
controller, circle_300 shortened to 10 s, N noise seeds) runs, each time into its own
scratch directory:

- ``serial``: in this process, after a warm-up sweep (so plant and design are built):
  the serial work, wall and CPU time;
- ``pool_cold``: a 2-worker local pool started for the sweep, as ``lkbench sweep``
  runs it (the time includes starting the workers and their first builds);
- ``pool_warm``: a 2-worker pool that already ran a warm-up sweep (as in ``lkbench
  reproduce``, whose workers serve all its sweeps and phases);
- ``dask_warm``: a 2-worker dask LocalCluster on loopback, likewise warmed up.

Parallel efficiency = serial CPU time / (2 x wall time). All timings come from this one
process, one after the other; report the machine's load (``uptime``) with them.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from lkbench.study.dask_backend import DaskSubmitter
from lkbench.study.sweep import Submitter, run_sweep, submitter
from lkbench.study.sweep_spec import Sweep, load_sweep
from lkbench.study.workers import WorkerPool

SWEEP = """
name = "{name}"
scenario = "circle_300"
plant = "multibody"
controllers = ["cubic"]
seeds = {seeds}
[set]
"duration_s" = 10.0
"metrics.steady_from_m" = 150.0
"noise.yaw_deg" = 1.0
"""
WORKERS = 2
WARM_UP_SEEDS = [1000, 1001]
"""One warm-up run per worker (seeds outside those timed)."""


def _sweep(root: Path, name: str, seeds: list[int]) -> Sweep:
    path = root / f"{name}.toml"
    path.write_text(SWEEP.format(name=name, seeds=seeds))
    return load_sweep(str(path), [])


def _timed(sweep: Sweep, folder: Path, workers: int, submit: Submitter | None = None
           ) -> float:
    start = time.perf_counter()
    outcome = run_sweep(sweep, folder, workers, submit=submit)
    elapsed = time.perf_counter() - start
    assert outcome.ran == len(sweep.runs) and outcome.failed == 0
    return elapsed


def _warm_then_timed(sweep: Sweep, warm: Sweep, root: Path, name: str,
                     submit: Submitter | None, workers: int) -> float:
    run_sweep(warm, root / f"{name}-warm-up", workers, submit=submit)
    return _timed(sweep, root / name, workers, submit)


def _pool_cold(sweep: Sweep, root: Path) -> float:
    start = time.perf_counter()
    with WorkerPool(WORKERS) as pool:
        _timed(sweep, root / "pool_cold", WORKERS, submitter(pool))
    return time.perf_counter() - start


def _pool_warm(sweep: Sweep, warm: Sweep, root: Path) -> float:
    with WorkerPool(WORKERS) as pool:
        return _warm_then_timed(sweep, warm, root, "pool_warm", submitter(pool), WORKERS)


def _dask_warm(sweep: Sweep, warm: Sweep, root: Path) -> float:
    from distributed import LocalCluster

    with LocalCluster(n_workers=WORKERS, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cluster:
        dask = DaskSubmitter(cluster.scheduler_address)
        try:
            return _warm_then_timed(sweep, warm, root, "dask_warm", dask, WORKERS)
        finally:
            dask.close()


def _serial(sweep: Sweep, warm: Sweep, root: Path) -> tuple[float, float]:
    """(wall, CPU) seconds of the sweep in this process, after a warm-up sweep."""
    run_sweep(warm, root / "serial-warm-up", 1)
    wall, cpu = time.perf_counter(), time.process_time()
    _timed(sweep, root / "serial", 1)
    return time.perf_counter() - wall, time.process_time() - cpu


def measure(runs: int) -> dict[str, Any]:
    """Seconds of each configuration for a sweep of ``runs`` runs, and the efficiencies
    (serial CPU seconds / (2 x wall seconds))."""
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        sweep = _sweep(root, "bench", list(range(runs)))
        warm = _sweep(root, "warm_up", WARM_UP_SEEDS)
        load = os.getloadavg()[0]
        serial_wall, serial_cpu = _serial(sweep, warm, root)
        seconds = {"pool_cold": _pool_cold(sweep, root),
                   "pool_warm": _pool_warm(sweep, warm, root),
                   "dask_warm": _dask_warm(sweep, warm, root)}
    return {
        "runs": runs,
        "load_average_1min": [load, os.getloadavg()[0]],
        "serial_s": {"wall": serial_wall, "cpu": serial_cpu},
        "seconds": seconds,
        "parallel_efficiency": {name: serial_cpu / (WORKERS * value)
                                for name, value in seconds.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, nargs="+", default=[8, 24])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = [measure(runs) for runs in args.runs]
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for result in results:
        before, after = result["load_average_1min"]
        serial = result["serial_s"]
        print(f"{result['runs']} runs (load {before:.2f} -> {after:.2f}): serial "
              f"{serial['wall']:.2f} s wall, {serial['cpu']:.2f} s CPU")
        for name, value in result["seconds"].items():
            print(f"  {name:10s} {value:6.2f} s  efficiency "
                  f"{result['parallel_efficiency'][name]:.2f}")


if __name__ == "__main__":
    main()
