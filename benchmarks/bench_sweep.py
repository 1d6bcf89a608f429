"""Sweep throughput: runs per minute of the local pool (1 and 2 workers) and of a
2-worker dask LocalCluster on loopback, and the parallel efficiency.

    python benchmarks/bench_sweep.py [--runs N] [--json]

Each configuration runs the same fresh sweep (multi-body plant, cubic controller,
circle_300 shortened to 10 s, N noise seeds) into its own scratch directory; the time
includes starting the workers, as a user would see it.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from lkbench.study.dask_backend import DaskSubmitter
from lkbench.study.sweep import run_sweep
from lkbench.study.sweep_spec import load_sweep

SWEEP = """
name = "bench"
scenario = "circle_300"
plant = "multibody"
controllers = ["cubic"]
seeds = {seeds}
[set]
"duration_s" = 10.0
"metrics.steady_from_m" = 150.0
"noise.yaw_deg" = 1.0
"""


def _timed(sweep, folder: Path, workers: int, submit=None) -> float:
    start = time.perf_counter()
    outcome = run_sweep(sweep, folder, workers, submit=submit)
    elapsed = time.perf_counter() - start
    assert outcome.ran == len(sweep.runs) and outcome.failed == 0
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        (root / "sweep.toml").write_text(SWEEP.format(seeds=list(range(args.runs))))
        sweep = load_sweep(str(root / "sweep.toml"), [])
        seconds = {
            "local_1_worker": _timed(sweep, root / "w1", 1),
            "local_2_workers": _timed(sweep, root / "w2", 2),
        }
        from distributed import LocalCluster

        with LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster:
            submitter = DaskSubmitter(cluster.scheduler_address)
            try:
                seconds["dask_2_workers"] = _timed(sweep, root / "dask", 2, submitter)
            finally:
                submitter.close()
    per_minute = {k: 60.0 * args.runs / v for k, v in seconds.items()}
    result = {
        "runs": args.runs,
        "seconds": seconds,
        "runs_per_minute": per_minute,
        "parallel_efficiency_local": per_minute["local_2_workers"]
        / (2 * per_minute["local_1_worker"]),
        "parallel_efficiency_dask": per_minute["dask_2_workers"]
        / (2 * per_minute["local_1_worker"]),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    for key, value in per_minute.items():
        print(f"{key:18s} {value:7.1f} runs/min  ({seconds[key]:.1f} s for {args.runs} runs)")
    print(
        f"parallel efficiency: local pool {result['parallel_efficiency_local']:.2f}, "
        f"dask {result['parallel_efficiency_dask']:.2f}"
    )


if __name__ == "__main__":
    main()
