"""Speed of the multi-body plant (a script, not a test): ``python benchmarks/bench_multibody.py``.

Measures, on one core:

1. raw physics: ``mujoco.mj_step(model, data, nstep=N)`` on the compiled vehicle in a
   steady turn at 22 m/s -- the loop over N steps runs inside the MuJoCo bindings (a
   tight native loop, no Python per step); the tires are part of it (they run in
   MuJoCo's passive-force callback), and the callback alone is timed through ctypes;
2. lkbench closed loop: ``lkbench.sim.loop.simulate`` of ``lane_change`` with the cubic
   controller (tires, speed control, sensors, controller, logging), plant build excluded;
3. overhead of (2) over (1, with tires), real-time factor of (2);
4. the plant's own state checks (``lkbench.vehicle.validity``: loop closure, lift-off,
   travel and spin, once per control step, on the loop gap and the travels of the native
   state read), per control step and as a share of the closed loop's control step.

The numerical error of every metric at these settings is ``benchmarks/convergence.py``'s.
The machine's load (1-minute average, as ``uptime``) is printed with the figures.

Each timing is the best of ``--repeat`` runs of the process's CPU time
(``time.process_time``): on a shared machine wall time also counts the time the
process waits for a core. ``--wall`` uses wall-clock time instead.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import time
from collections.abc import Callable

import mujoco

from lkbench.interfaces import Pose
from lkbench.scenario.config import load_scenario
from lkbench.sim.loop import RunSetup, simulate
from lkbench.vehicle import tire
from lkbench.vehicle.multibody import MultibodyOptions, MultibodyPlant
from lkbench.vehicle.params import Perturbation
from lkbench.vehicle.vehicle_file import VehicleFile

Clock = Callable[[], float]


def best_of(repeat: int, function: Callable[[], object], clock: Clock) -> float:
    times = []
    for _ in range(repeat):
        start = clock()
        function()
        times.append(clock() - start)
    return min(times)


def driving_plant(options: MultibodyOptions) -> MultibodyPlant:
    """The plant after 1 s of a steady 1 deg left turn at 22 m/s."""
    plant = MultibodyPlant(VehicleFile(), Perturbation(), options)
    plant.reset(Pose(0.0, 0.0, 0.0), 22.0)
    for _ in range(100):
        plant.step(0.0175, 0.01)
    return plant


def raw_step_time(plant: MultibodyPlant, nstep: int, repeat: int, clock: Clock) -> float:
    """Seconds per mj_step (tires included), N steps in one call, no Python per step."""
    model, data = plant.model, plant.data
    start = (data.qpos.copy(), data.qvel.copy(), data.time)

    def run() -> None:
        data.qpos[:], data.qvel[:], data.time = start
        mujoco.mj_step(model, data, nstep=nstep)

    return best_of(repeat, run, clock) / nstep


def tire_time(plant: MultibodyPlant, ncall: int, repeat: int, clock: Clock) -> float:
    """Seconds per call of the tire callback (4 wheels) through ctypes (an upper bound)."""
    callback = tire.library().lk_tire_passive
    args = (ctypes.c_void_p(plant.model._address), ctypes.c_void_p(plant.data._address))
    mujoco.mj_forward(plant.model, plant.data)
    return best_of(repeat, lambda: [callback(*args) for _ in range(ncall)], clock) / ncall


def state_check_time(plant: MultibodyPlant, ncall: int, repeat: int, clock: Clock) -> float:
    """Seconds per control step of the state checks: ``validate`` (loop closure, lift-off,
    travel, spin) of the last state."""
    state = plant.step(0.0175, 0.01)

    def run() -> None:
        for _ in range(ncall):
            plant.validate(state)

    return best_of(repeat, run, clock) / ncall


def closed_loop_time(repeat: int, clock: Clock) -> tuple[float, int, float]:
    """Wall seconds, physics steps and simulated seconds of lane_change on multibody."""
    scenario = load_scenario("lane_change")
    setup = RunSetup(plant="multibody", controller="cubic", seed=0)
    simulate(scenario, setup)  # build and settle the plant once (cached)
    wall = best_of(repeat, lambda: simulate(scenario, setup), clock)
    timestep = MultibodyOptions(**scenario.spec.plants.get("multibody", {})).timestep_s
    duration = scenario.spec.duration_s
    return wall, round(duration / timestep), duration


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nstep", type=int, default=5000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--wall", action="store_true", help="time wall clock, not CPU")
    args = parser.parse_args()
    clock = time.perf_counter if args.wall else time.process_time

    options = MultibodyOptions()
    plant = driving_plant(options)
    raw = raw_step_time(plant, args.nstep, args.repeat, clock)
    tire_call = tire_time(plant, args.nstep, args.repeat, clock)
    checks = state_check_time(plant, args.nstep, args.repeat, clock)
    wall, steps, duration = closed_loop_time(args.repeat, clock)
    per_step = wall / steps
    per_control_step = per_step * round(0.01 / options.timestep_s)  # lane_change: 100 Hz
    results = {
        "clock": "wall" if args.wall else "cpu",
        "timestep_s": options.timestep_s,
        "solver": options.solver,
        "integrator": options.integrator,
        "jacobian": options.jacobian,
        "dof": plant.model.nv,
        "raw_mj_step_us": 1e6 * raw,
        "raw_mj_step_steps_per_s": 1.0 / raw,
        "tire_callback_us": 1e6 * tire_call,
        "lkbench_steps_per_s": 1.0 / per_step,
        "lkbench_overhead_pct": 100.0 * (per_step / raw - 1.0),
        "real_time_factor": duration / wall,
        "state_checks_us_per_control_step": 1e6 * checks,
        "state_checks_pct_of_control_step": 100.0 * checks / per_control_step,
        "python_us_per_control_step": 1e6 * (per_step - raw) * round(0.01 / options.timestep_s),
        "load_average_1min": os.getloadavg()[0],
    }
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for key, value in results.items():
        if isinstance(value, dict):
            for sub, v in value.items():
                print(f"{key}.{sub:38s} {v:12.6g}")
        else:
            print(
                f"{key:48s} {value:>12}" if isinstance(value, str) else f"{key:48s} {value:12.6g}"
            )


if __name__ == "__main__":
    main()
