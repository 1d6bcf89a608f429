"""Why the default multi-body car keeps its rear in the sine with dwell where the simple
Magic Formula spins (docs/maneuvers/sine-with-dwell.md, "Limit balance").

1. Each axle's grip from the tire laws themselves (the C functions the simulation runs):
   the peak of F_y / F_z over the slip angle at the static load and with a share of it
   moved from the inner to the outer wheel.
2. The manoeuvre ``tire_laws.toml`` (6.5x and 7x delta_0.3g, left) on both cars and on
   the default car with one property of its tire taken out (``VARIANTS``); per run the
   largest front and rear axle slip angles, from the logged motion:
   alpha_f = delta - atan((v_y + a r) / v_x), alpha_r = -atan((v_y - b r) / v_x).

    python examples/sine_with_dwell/limit_balance.py [OUT]
"""

from __future__ import annotations

import math
import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import tomli_w

from lkbench.maneuvers.procedure import run_maneuver
from lkbench.validation import read_toml
from lkbench.vehicle import tire
from lkbench.vehicle.mjcf import tire_params
from lkbench.vehicle.params import DEFAULT_VEHICLE_FILE, GRAVITY, load_vehicle_params
from lkbench.vehicle.vehicle_file import VEHICLE_DIR, VehicleFile

HERE = Path(__file__).resolve().parent
SLIP_DEG = np.linspace(0.05, 25.0, 1000)
Law = Callable[[tire.TireParams, float, float], float]
LAWS: dict[str, Law] = {
    "pac2002": lambda p, fz, t: tire.pac2002(p.pac2002, p.unloaded_radius, fz, 0.0, t)[1],
    "magic_formula": lambda p, fz, t: tire.tire_law(tire.TireLaw.MAGIC, fz, 0.0, t, p)[1],
}


def peak(law: Law, params: tire.TireParams, fz: float) -> tuple[float, float]:
    """(largest |F_y| [N], its slip angle [deg]) of one tire at load ``fz`` [N]."""
    forces = [abs(law(params, fz, math.tan(math.radians(a)))) for a in SLIP_DEG]
    best = int(np.argmax(forces))
    return forces[best], float(SLIP_DEG[best])


def axle_grip() -> None:
    vehicle = load_vehicle_params(DEFAULT_VEHICLE_FILE)
    weight = vehicle.mass * GRAVITY / (2.0 * vehicle.wheelbase)
    loads = (weight * vehicle.b, weight * vehicle.a)  # per tire, front and rear [N]
    params = tire_params(VehicleFile(DEFAULT_VEHICLE_FILE), loads)
    print("axle grip: peak axle F_y over axle load, with a share of the load moved outward")
    print("| law | axle | static load [N/tire] | 0 % | 30 % | 60 % | slip at peak, static [deg] |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for name, law in LAWS.items():
        for axle, p, fz in (("front", params[0], loads[0]), ("rear", params[2], loads[1])):
            shares = [(peak(law, p, fz * (1 + s))[0] + peak(law, p, fz * (1 - s))[0]) / (2 * fz)
                      for s in (0.0, 0.3, 0.6)]
            print(f"| {name} | {axle} | {fz:.0f} | " + " | ".join(f"{g:.3f}" for g in shares)
                  + f" | {peak(law, p, fz)[1]:.1f} |")


def slip_angles(run: pd.DataFrame, a: float, b: float) -> tuple[float, float]:
    """Largest |alpha_f|, |alpha_r| [deg] of one logged run."""
    vx, vy = run["vx_m_s"].to_numpy(), run["vy_m_s"].to_numpy()
    r = np.radians(run["yaw_rate_deg_s"].to_numpy())
    delta = np.radians(run["steer_deg"].to_numpy())
    front = delta - np.arctan2(vy + a * r, vx)
    rear = -np.arctan2(vy - b * r, vx)
    return float(np.degrees(np.abs(front).max())), float(np.degrees(np.abs(rear).max()))


VARIANTS = {
    "pac2002_mu_flat": {"PDY2": 0.0},
    "pac2002_no_trail": {"QDZ1": 0.0, "QDZ2": 0.0},
}
"""The default car with one property of its tire taken out: mu_y independent of the load
(PDY2 = 0), no pneumatic trail and so no aligning moment (QDZ1 = QDZ2 = 0)."""


def variant_maneuver(folder: Path, label: str, changes: dict[str, float]) -> Path:
    """``tire_laws.toml`` on a copy of the default car whose ``.tir`` has ``changes``,
    PAC2002 only."""
    cars = folder / "vehicle"
    shutil.copytree(VEHICLE_DIR, cars, ignore=shutil.ignore_patterns("__init__.py", "__pycache__"))
    tir = cars / "sedan_215_55R17.tir"
    text = tir.read_text()
    for key, value in changes.items():
        text, count = re.subn(rf"^{key}(\s*)=\s*\S+", rf"{key}\g<1>= {value!r}", text,
                              flags=re.M)
        if count != 1:
            raise RuntimeError(f"{tir}: no single {key} line")
    tir.write_text(text)
    spec = read_toml(HERE / "tire_laws.toml") | {
        "name": label, "vehicle_file": str(cars / "vehicle.toml"),
        "models": [{"label": label, "plant": "multibody"}]}
    path = folder / f"{label}.toml"
    path.write_text(tomli_w.dumps(spec))
    return path


def runs(out: Path) -> None:
    vehicle = load_vehicle_params(DEFAULT_VEHICLE_FILE)
    print("\n| law | delta_0.3g [deg] | factor | YRR 1.0 s | spun out | largest |beta| [deg] "
          "| largest |alpha_f| [deg] | largest |alpha_r| [deg] |")
    print("| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: |")
    out.mkdir(parents=True, exist_ok=True)
    maneuvers = {"tire_laws": HERE / "tire_laws.toml"} | {
        label: variant_maneuver(out / label, label, changes)
        for label, changes in VARIANTS.items()}
    for name, maneuver in maneuvers.items():
        folder = out / name / "runs"
        summary = run_maneuver(str(maneuver), folder)
        for label, model in summary["models"].items():
            for index, row in enumerate(model["left"]["runs"]):
                run = pd.read_csv(folder / f"{label}_left_{index:02d}.csv")
                front, rear = slip_angles(run, vehicle.a, vehicle.b)
                ratio = row["yaw_rate_ratio_1_0"]
                shown = "–" if ratio is None else f"{ratio:.3f}"
                print(f"| {label} | {model['delta_0_3g_deg']} | {row['factor']:g} | {shown} | "
                      f"{row['spun_out']} | {run['sideslip_deg'].abs().max():.1f} | "
                      f"{front:.1f} | {rear:.1f} |")


if __name__ == "__main__":
    axle_grip()
    runs(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("runs"))
