"""J-turn verification (paper Sec. 2.3, Fig. 3): open-loop steering ramp, every model.

The steering-wheel angle rises linearly from 0 at ``ramp_start_s`` to its final value
in ``ramp_time_s`` and is then held; the road-wheel command is that angle divided by
the steering ratio of the vehicle file. Metrics per model and case (definitions in
docs/model.md):

- ``yaw_rate_steady_deg_s``, ``ay_steady_m_s2``: means over the last
  ``steady_window_s`` of the run;
- ``yaw_rate_rise_time_s``: time for the yaw rate to go from 10 % to 90 % of its
  steady-state value (first crossings);
- ``yaw_rate_peak_deg_s``: the largest yaw rate.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd
from pydantic import Field, model_validator

from lkbench.errors import LkbenchError
from lkbench.maneuvers.open_loop import (
    ModelSpec,
    PlantOptions,
    ramp_step,
    simulate_open_loop,
    with_plant_options,
)
from lkbench.maneuvers.response import first_crossing
from lkbench.outputs import check_replaceable, write_directory_atomically
from lkbench.results import json_safe, write_json
from lkbench.scenario.config import SCENARIO_DIR
from lkbench.validation import StrictModel, read_toml, validate
from lkbench.vehicle.params import DEFAULT_VEHICLE_FILE, load_vehicle_params

Positive = Annotated[float, Field(gt=0)]


class JTurnSpec(StrictModel):
    """Schema of ``scenarios/jturn.toml``."""

    name: str = Field(min_length=1)
    description: str = ""
    speed_m_s: Positive
    steering_wheel_angles_deg: list[float] = Field(min_length=1)
    ramp_start_s: Annotated[float, Field(ge=0)] = 0.5
    ramp_time_s: Positive = 0.2
    duration_s: Positive
    sample_time_s: Positive = 0.01
    steady_window_s: Positive = 1.0
    vehicle_file: str | None = None
    reference: str
    models: list[ModelSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _consistent(self) -> JTurnSpec:
        labels = [m.label for m in self.models]
        if len(set(labels)) != len(labels):
            raise ValueError("model labels must be unique")
        if self.reference not in labels:
            raise ValueError(f"reference {self.reference!r} is not a model label")
        if self.ramp_start_s + self.ramp_time_s + self.steady_window_s > self.duration_s:
            raise ValueError("duration_s does not leave a steady window after the ramp")
        return self


def load_jturn(name_or_path: str = "jturn") -> tuple[JTurnSpec, Path]:
    """The validated J-turn file (a name in ``scenarios/`` or a path) and its path."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = SCENARIO_DIR / f"{name_or_path}.toml"
    return validate(JTurnSpec, read_toml(path), str(path)), path


def simulate(
    spec: JTurnSpec, model: ModelSpec, amplitude_deg: float, vehicle_file: Path, source: str
) -> pd.DataFrame:
    """One open-loop J-turn; a row per sample time."""
    return simulate_open_loop(
        model, vehicle_file, spec.speed_m_s,
        ramp_step(amplitude_deg, spec.ramp_start_s, spec.ramp_time_s),
        spec.duration_s, spec.sample_time_s, source,
    )  # fmt: skip


def metrics(spec: JTurnSpec, run: pd.DataFrame) -> dict[str, float]:
    """The J-turn metrics of one run (see the module docstring)."""
    steady = run[run["time_s"] > spec.duration_s - spec.steady_window_s - 1e-9]
    yaw = run["yaw_rate_deg_s"].to_numpy()
    t = run["time_s"].to_numpy()
    r_ss = float(steady["yaw_rate_deg_s"].mean())
    t10 = first_crossing(t, yaw, 0.1 * r_ss)
    t90 = first_crossing(t, yaw, 0.9 * r_ss)
    result = {
        "yaw_rate_steady_deg_s": r_ss,
        "ay_steady_m_s2": float(steady["ay_m_s2"].mean()),
        "yaw_rate_rise_time_s": t90 - t10,
        "yaw_rate_peak_deg_s": float(yaw.max() if r_ss >= 0 else yaw.min()),
        "steer_steady_deg": float(steady["steer_deg"].mean()),
        "speed_error_max_m_s": float((steady["vx_m_s"] - spec.speed_m_s).abs().max()),
    }
    if "loop_closure_max_m" in run:
        result["loop_closure_max_m"] = float(run["loop_closure_max_m"].max())
    return result


def run_study(
    name_or_path: str, out_dir: Path, plant_options: PlantOptions | None = None
) -> dict[str, Any]:
    """Run every model on every case; write ``out_dir`` atomically (``jturn.json``,
    Fig. 3 and the time series). ``plant_options`` add to the models' options, by plant."""
    spec, path = load_jturn(name_or_path)
    if plant_options:
        spec = spec.model_copy(update={"models": with_plant_options(spec.models,
                                                                    plant_options)})
    vehicle_file = path.parent / spec.vehicle_file if spec.vehicle_file else DEFAULT_VEHICLE_FILE
    check_replaceable(out_dir)
    summary: dict[str, Any] = {
        "speed_m_s": spec.speed_m_s,
        "steering_ratio": load_vehicle_params(vehicle_file).steering_ratio,
        "reference": spec.reference,
        "cases": {},
    }
    runs: dict[float, dict[str, pd.DataFrame]] = {}
    frames: dict[str, pd.DataFrame] = {}
    for amplitude in spec.steering_wheel_angles_deg:
        case = f"{amplitude:g}deg"
        runs[amplitude] = {}
        models = {}
        for model in spec.models:
            run = simulate(spec, model, amplitude, vehicle_file, str(path))
            frames[f"{case}_{model.label}.csv"] = run
            runs[amplitude][model.label] = run
            models[model.label] = json_safe(metrics(spec, run))
        reference = models[spec.reference]
        summary["cases"][case] = {
            "steering_wheel_angle_deg": amplitude,
            "models": models,
            "difference_to_reference_pct": {
                label: {
                    key: percent_difference(values[key], reference[key])
                    for key in ("yaw_rate_steady_deg_s", "ay_steady_m_s2")
                }
                for label, values in models.items()
                if label != spec.reference
            },
        }

    def fill(folder: Path) -> None:
        for name, frame in frames.items():
            frame.to_csv(folder / name, index=False)
        write_json(folder / "jturn.json", summary)
        plot(spec, runs, folder / "fig3_jturn.png")

    write_directory_atomically(out_dir, fill)
    return summary


def plot(spec: JTurnSpec, runs: dict[float, dict[str, pd.DataFrame]], path: Path) -> None:
    """Fig. 3: yaw rate and lateral acceleration over time, all models, one column per case."""
    cases = list(runs)
    fig, axes = plt.subplots(2, len(cases), figsize=(5.5 * len(cases), 6.5), squeeze=False)
    for col, amplitude in enumerate(cases):
        for label, run in runs[amplitude].items():
            style = "--" if label == spec.reference else "-"
            axes[0, col].plot(run["time_s"], run["yaw_rate_deg_s"], style, label=label)
            axes[1, col].plot(run["time_s"], run["ay_m_s2"], style, label=label)
        axes[0, col].set_title(f"J-turn, steering wheel {amplitude:g} deg, {spec.speed_m_s:g} m/s")
        axes[0, col].set_ylabel("yaw rate [deg/s]")
        axes[1, col].set_ylabel("lateral acceleration [m/s$^2$]")
        axes[1, col].set_xlabel("time [s]")
        for ax in axes[:, col]:
            ax.grid(True, alpha=0.3)
            ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def check_agreement(
    summary: dict[str, Any], tolerances_pct: dict[str, float], labels: list[str]
) -> list[str]:
    """Violations of ``tolerances_pct`` (case -> max |difference| [%]) by the ``labels``."""
    problems = []
    for case, limit in tolerances_pct.items():
        if case not in summary["cases"]:
            raise LkbenchError(f"J-turn case {case!r} was not run")
        differences = summary["cases"][case]["difference_to_reference_pct"]
        for label in labels:
            problems += [
                f"{case} {label} {key}: {value:+.2f} % (limit {limit} %)"
                for key, value in differences[label].items()
                if abs(value) > limit
            ]
    return problems


def percent_difference(value: float | None, reference: float | None) -> float | None:
    """100 (value / reference - 1) [%]; None where either is undefined (a NaN metric is
    written as null) or the reference is zero."""
    if value is None or reference is None or reference == 0.0:
        return None
    return 100.0 * (value / reference - 1.0)
