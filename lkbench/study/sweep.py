"""Running a sweep: every run in parallel, one JSON-lines record each, resumable.

Records are appended by this process only, one line per finished run, flushed and
fsync'ed, so an interrupted sweep keeps every run that finished; re-running the sweep
skips the run ids already recorded. The aggregate table is rebuilt from the records
in the sweep's own order, so it does not depend on completion order or interruptions.
One sweep at a time writes an output folder (``lkbench.outputs.OutputLock``); its
worker processes end with it (``lkbench.study.workers``). A line of ``runs.jsonl`` that
is not a complete record is ignored and counted, and its run is done again.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pandas as pd

from lkbench.errors import WriteFailed
from lkbench.outputs import OutputLock, atomic_file, make_folder, open_no_follow, output_path
from lkbench.registry import default_plant
from lkbench.results import json_safe, versions
from lkbench.sim.metrics import STEADY_METRICS, TRACKING_METRICS
from lkbench.study.sweep_spec import Sweep, SweepRun
from lkbench.study.workers import MAX_ATTEMPTS as MAX_ATTEMPTS  # re-exported
from lkbench.study.workers import Died, Job, Runner, local_runner

ProgressCallback = Callable[[int, int], None]
Submitter = Callable[[list[SweepRun], int], Iterator[dict[str, Any]]]
"""Maps runs and a worker count to an iterator of their records, as they finish."""
RECORDS_FILE = "runs.jsonl"
OUTPUT_FILES = (RECORDS_FILE, "aggregate.csv", "aggregate.parquet")
"""What a sweep writes into its folder."""
METRIC_ORDER = (*TRACKING_METRICS, *STEADY_METRICS)
CPU_S_PER_SIMULATED_S = {"multibody": 0.04, "single_track": 0.002}
"""Estimated CPU time of a run per second simulated, by plant [s/s] (a plant not named
here counts as the multi-body one): the costliest runs start first."""


def execute_run(run: SweepRun) -> dict[str, Any]:
    """Run one sweep point in this process and return its record.

    A run that fails is a record with its reason; only a time series that the system
    refuses to store (``WriteFailed``: a full disk) raises, so that the sweep stops and a
    later resume runs it again instead of keeping it as failed.
    """
    from lkbench.scenario.config import scenario_from_dict
    from lkbench.sim.loop import resolve_setup
    from lkbench.sim.runner import run_one

    start = time.perf_counter()
    record = _identity(run)
    try:
        scenario = scenario_from_dict(run.scenario_data, run.source, Path(run.base_dir))
        setup = resolve_setup(scenario, run.controller, run.plant, run.seed)
        result = run_one(scenario, setup)
        record.update(plant=setup.plant, status="ok", error="",
                      metrics=json_safe(result.metrics), tuning=result.tuning)
    except Exception as exc:  # a failed run is a result of the sweep, not a crash of it
        record.update(plant=run.plant, status="failed", error=f"{type(exc).__name__}: {exc}",
                      metrics={})
    else:
        if run.timeseries_file is not None:
            save_parquet_atomically(result.timeseries, Path(run.timeseries_file))
    record.update(wall_time_s=round(time.perf_counter() - start, 4), versions=versions())
    return record


def _identity(run: SweepRun) -> dict[str, Any]:
    return {"run_id": run.run_id, "point_index": run.point_index, "point": run.point,
            "controller": run.controller, "seed": run.seed}


@dataclass
class SweepOutcome:
    """What a sweep invocation did: runs in the sweep, skipped as done, run now, failed."""

    total: int
    skipped: int
    ran: int
    failed: int
    folder: Path
    ignored: int = 0
    """Lines of ``runs.jsonl`` that were not complete records (their runs were redone)."""


RECORD_FIELDS: dict[str, type | tuple[type, ...]] = {
    "run_id": str, "status": str, "error": str, "metrics": dict, "plant": (str, type(None))}
"""What a usable record has (``aggregate_table`` reads these)."""


def is_record(value: Any) -> bool:
    """Whether a decoded line of ``runs.jsonl`` is a record this version can use."""
    return (isinstance(value, Mapping)
            and all(isinstance(value.get(k, ...), t) for k, t in RECORD_FIELDS.items())
            and value["status"] in ("ok", "failed"))


def load_records(path: Path) -> tuple[dict[str, dict[str, Any]], int]:
    """(run_id -> record, number of lines ignored): a line that is not a record (edited, of
    another program) is ignored and counted; a torn last line (a kill mid-write) is ignored
    without counting; the last record of a run wins."""
    records: dict[str, dict[str, Any]] = {}
    ignored = 0
    try:
        with open_no_follow(path, "rb") as file:
            data = file.read()
    except FileNotFoundError:
        return records, 0
    lines = data.splitlines()
    if lines and not data.endswith(b"\n"):
        lines.pop()
    for line in lines:
        try:
            record = json.loads(line)
        except ValueError:  # also UnicodeDecodeError
            record = None
        if is_record(record):
            records[record["run_id"]] = record
        elif line.strip():
            ignored += 1
    return records, ignored


def read_records(path: Path) -> dict[str, dict[str, Any]]:
    """run_id -> record of ``runs.jsonl`` (see :func:`load_records`)."""
    return load_records(path)[0]


class RecordWriter:
    """Appends records as whole lines, each flushed to disk before the next one.

    A link at ``path`` is refused, not followed (``open_no_follow``).
    """

    def __init__(self, path: Path) -> None:
        make_folder(path.parent)
        self.path = path
        self._file = open_no_follow(path, "ab+")
        self._repair()

    def _repair(self) -> None:
        """Drop a torn last line so that the next record starts on a line of its own."""
        self._file.seek(0)
        data = self._file.read()
        if data and not data.endswith(b"\n"):
            self._file.truncate(data.rfind(b"\n") + 1)

    def write(self, record: dict[str, Any]) -> None:
        data = memoryview((json.dumps(record, sort_keys=True) + "\n").encode())
        try:
            while data:
                data = data[self._file.write(data) or 0:]
            os.fsync(self._file.fileno())
        except OSError as exc:
            raise WriteFailed(f"{self.path}: cannot write ({exc.strerror})") from None

    def close(self) -> None:
        self._file.close()


def sweep_folder(sweep: Sweep, out_dir: Path) -> Path:
    """``out_dir/sweeps/<name>/``."""
    return output_path(out_dir, "sweeps", sweep.name)


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    workers: int,
    progress: ProgressCallback | None = None,
    submit: Submitter | None = None,
) -> SweepOutcome:
    """Run every run of ``sweep`` not yet recorded, then write the aggregate table."""
    return run_sweeps([sweep], out_dir, workers, progress, submit)[0]


def run_sweeps(
    sweeps: list[Sweep],
    out_dir: Path,
    workers: int,
    progress: ProgressCallback | None = None,
    submit: Submitter | None = None,
) -> list[SweepOutcome]:
    """Run the runs of several sweeps in one pool; a run shared by sweeps runs once.

    ``submit`` maps the runs to an iterator of records as they finish; the default is
    a local process pool of ``workers`` processes (``workers`` = 1 runs in-process).
    ``out_dir`` is locked for the whole call: another sweep there is refused.
    """
    with OutputLock(out_dir):
        return _run_sweeps(sweeps, out_dir, workers, progress, submit)


def _run_sweeps(
    sweeps: list[Sweep],
    out_dir: Path,
    workers: int,
    progress: ProgressCallback | None,
    submit: Submitter | None,
) -> list[SweepOutcome]:
    folders = [sweep_folder(sweep, out_dir) for sweep in sweeps]
    for folder in folders:  # a link where an output goes is an error now, not after the runs
        for name in OUTPUT_FILES:
            output_path(folder, name)
    loaded = [_usable_records(sweep, folder, out_dir) for sweep, folder in zip(sweeps, folders,
                                                                                strict=True)]
    done = [records for records, _ in loaded]
    known = {run_id: record for records in done for run_id, record in records.items()}
    todo: dict[str, SweepRun] = {}
    copies: list[list[dict[str, Any]]] = [[] for _ in sweeps]
    for sweep, records, copied in zip(sweeps, done, copies, strict=True):
        for run in sweep.runs:
            if run.run_id in records:
                continue
            if run.run_id in known:  # finished in another sweep: copy, do not re-run
                records[run.run_id] = known[run.run_id]
                copied.append(known[run.run_id])
            else:
                saved = timeseries_path(out_dir, run.run_id) if sweep.spec.save_timeseries else None
                if run.run_id not in todo or saved is not None:
                    todo[run.run_id] = replace(
                        run, timeseries_file=str(saved) if saved is not None else None)
    writers = [RecordWriter(output_path(folder, RECORDS_FILE)) for folder in folders]
    needs = [{run.run_id for run in sweep.runs} for sweep in sweeps]
    failed = [0] * len(sweeps)
    total = len(known) + len(todo)
    try:
        for writer, copied in zip(writers, copies, strict=True):
            for record in copied:
                writer.write(record)
        finished = total - len(todo)
        if progress is not None:
            progress(finished, total)
        for record in (submit or run_local)(list(todo.values()), workers):
            for k, writer in enumerate(writers):
                if record["run_id"] in needs[k]:
                    writer.write(record)
                    done[k][record["run_id"]] = record
                    failed[k] += record["status"] != "ok"
            finished += 1
            if progress is not None:
                progress(finished, total)
    finally:
        for writer in writers:
            writer.close()
    outcomes = []
    for sweep, folder, records, n_failed, (_, ignored) in zip(
            sweeps, folders, done, failed, loaded, strict=True):
        write_aggregate(sweep, records, folder)
        ran = sum(run.run_id in todo for run in sweep.runs)
        outcomes.append(SweepOutcome(len(sweep.runs), len(sweep.runs) - ran, ran, n_failed,
                                     folder, ignored))
    return outcomes


def timeseries_path(out_dir: Path, run_id: str) -> Path:
    """Time series are stored once per run id, shared by every sweep that has the run."""
    return output_path(out_dir, "timeseries", f"{run_id}.parquet")


def _usable_records(
    sweep: Sweep, folder: Path, out_dir: Path
) -> tuple[dict[str, dict[str, Any]], int]:
    """Recorded runs, less those whose time series this sweep needs but cannot find; and
    the number of lines ignored (:func:`load_records`)."""
    records, ignored = load_records(output_path(folder, RECORDS_FILE))
    if not sweep.spec.save_timeseries:
        return records, ignored
    return {run_id: record for run_id, record in records.items()
            if record["status"] != "ok" or timeseries_path(out_dir, run_id).exists()}, ignored


def save_parquet_atomically(frame: pd.DataFrame, path: Path) -> None:
    """``frame`` as a parquet file at ``path``, written atomically (``atomic_file``)."""
    with atomic_file(path) as staging:
        frame.to_parquet(staging, index=False)


def run_job(run: SweepRun) -> Job:
    """The job of one run (:func:`execute_run`), its cost estimated from the simulated
    time and the plant, its builds named by plant configuration and controller design."""
    data = run.scenario_data
    plant = run.plant or data.get("plant") or default_plant()
    where = [data.get("vehicle_file"), run.base_dir if data.get("vehicle_file") else None]
    built = json.dumps([plant, *where, data.get("perturbation"), data.get("plants")],
                       sort_keys=True)
    designed = json.dumps([run.controller, *where, data.get("speed_m_s"), data.get("control"),
                           data.get("controllers")], sort_keys=True)
    cost = float(data.get("duration_s", 10.0)) * CPU_S_PER_SIMULATED_S.get(
        plant, CPU_S_PER_SIMULATED_S["multibody"])
    return Job(run.run_id, execute_run, (run,), cost, (f"plant {built}", f"design {designed}"))


def run_record(run: SweepRun, value: dict[str, Any] | Died) -> dict[str, Any]:
    """The record of a finished run job: its value, or a failed record if it died."""
    return failed_record(run, value.reason) if isinstance(value, Died) else value


def submitter(runner: Runner) -> Submitter:
    """A ``Submitter`` that runs the runs on ``runner`` (whose workers stay warm from one
    sweep to the next)."""

    def submit(runs: list[SweepRun], workers: int) -> Iterator[dict[str, Any]]:
        jobs = {run.run_id: run for run in runs}
        for run in runs:
            runner.submit(run_job(run))
        for job, value in runner.results():
            yield run_record(jobs[job.key], value)

    return submit


def run_local(runs: list[SweepRun], workers: int) -> Iterator[dict[str, Any]]:
    """Records of ``runs`` as they finish, from a pool of ``workers`` processes started
    for them (``lkbench.study.workers``); ``workers`` = 1 runs them in this process."""
    with local_runner(workers) as runner:
        yield from submitter(runner)(runs, workers)


def failed_record(run: SweepRun, reason: str) -> dict[str, Any]:
    """The record of a run that could not be completed by any worker."""
    return _identity(run) | {"plant": run.plant, "status": "failed", "error": reason,
                             "metrics": {}, "wall_time_s": 0.0, "versions": versions()}


def aggregate_table(sweep: Sweep, records: dict[str, dict[str, Any]]) -> pd.DataFrame:
    """One row per recorded run, in the sweep's order: grid values, controller, seed, metrics."""
    rows = []
    for run in sweep.runs:
        record = records.get(run.run_id)
        if record is None:
            continue
        row: dict[str, Any] = {"sweep": sweep.name, **dict.fromkeys(sweep.grid_keys)}
        row.update(run.point)
        row.update(controller=run.controller, plant=record["plant"], seed=run.seed,
                   status=record["status"], error=record["error"])
        metrics = record["metrics"]
        row.update({k: (float("nan") if v is None else v) for k, v in metrics.items()})
        rows.append(row)
    table = pd.DataFrame(rows)
    known = [name for name in METRIC_ORDER if name in table.columns]
    return table[[c for c in table.columns if c not in METRIC_ORDER] + known] if rows else table


def write_aggregate(sweep: Sweep, records: dict[str, dict[str, Any]], folder: Path) -> None:
    """``aggregate.csv`` and ``aggregate.parquet``, each replaced atomically."""
    table = aggregate_table(sweep, records)
    csv, parquet = (output_path(folder, name) for name in OUTPUT_FILES[1:])
    with atomic_file(csv) as staging:
        table.to_csv(staging, index=False)
    save_parquet_atomically(table, parquet)

