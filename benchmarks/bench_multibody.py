"""Speed of the multi-body plant (a script, not a test): ``python benchmarks/bench_multibody.py``.

Measures, on one core:

1. raw physics: ``mujoco.mj_step(model, data, nstep=N)`` on the compiled vehicle in a
   steady turn at 22 m/s -- the loop over N steps runs inside the MuJoCo bindings (a
   tight native loop, no Python per step); the tires are part of it (they run in
   MuJoCo's passive-force callback), and the callback alone is timed through ctypes;
2. lkbench closed loop: ``lkbench.sim.loop.simulate`` of ``lane_change`` with the cubic
   controller (tires, speed control, sensors, controller, logging), plant build excluded;
3. overhead of (2) over (1, with tires), real-time factor of (2), and the Python time per
   control period of (2): its time less that of its own ``mj_step`` calls (timed in the
   loop, so this split does not depend on the state the raw figure is measured in);
4. the plant's own state checks (``lkbench.vehicle.validity``: loop closure, lift-off,
   travel and spin, once per control step, on the loop gap and the travels of the native
   state read), per control step and as a share of the closed loop's control step.

The numerical error of every metric at these settings is ``benchmarks/convergence.py``'s.
The machine's load (1-minute average, as ``uptime``) is printed with the figures.

Each timing is the best of ``--repeat`` runs of the process's CPU time
(``time.process_time``): on a shared machine wall time also counts the time the
process waits for a core. ``--wall`` uses wall-clock time instead. The raw and the
closed-loop runs alternate, so that both see the same load.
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


def raw_step_time(plant: MultibodyPlant, nstep: int, clock: Clock) -> Callable[[], float]:
    """A run of ``nstep`` mj_steps (tires included) in one call, no Python per step, from
    the same state each time: it returns seconds per step."""
    model, data = plant.model, plant.data
    start = (data.qpos.copy(), data.qvel.copy(), data.time)

    def run() -> float:
        data.qpos[:], data.qvel[:], data.time = start
        begin = clock()
        mujoco.mj_step(model, data, nstep=nstep)
        return (clock() - begin) / nstep

    return run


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


def closed_loop_time(clock: Clock) -> tuple[Callable[[], tuple[float, float]], int, float]:
    """A run of lane_change on multibody, which returns its seconds and the seconds of its
    mj_step calls; its physics steps and simulated seconds."""
    scenario = load_scenario("lane_change")
    setup = RunSetup(plant="multibody", controller="cubic", seed=0)
    simulate(scenario, setup)  # build and settle the plant once (cached)
    step = mujoco.mj_step
    physics = [0.0]

    def timed_step(model: mujoco.MjModel, data: mujoco.MjData, nstep: int = 1) -> None:
        begin = clock()
        step(model, data, nstep=nstep)
        physics[0] += clock() - begin

    def run() -> tuple[float, float]:
        physics[0] = 0.0
        mujoco.mj_step = timed_step
        try:
            begin = clock()
            simulate(scenario, setup)
            return clock() - begin, physics[0]
        finally:
            mujoco.mj_step = step

    timestep = MultibodyOptions(**scenario.spec.plants.get("multibody", {})).timestep_s
    duration = scenario.spec.duration_s
    return run, round(duration / timestep), duration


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
    raw_run = raw_step_time(plant, args.nstep, clock)
    tire_call = tire_time(plant, args.nstep, args.repeat, clock)
    checks = state_check_time(plant, args.nstep, args.repeat, clock)
    loop_run, steps, duration = closed_loop_time(clock)
    raws, loops = [], []
    for _ in range(args.repeat):  # alternating: both see the same load
        raws.append(raw_run())
        loops.append(loop_run())
    raw = min(raws)
    wall, in_loop_physics = min(loops)
    per_step = wall / steps
    periods = steps // round(0.01 / options.timestep_s)  # lane_change: 100 Hz
    per_control_step = wall / periods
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
        "python_us_per_control_step": 1e6 * (wall - in_loop_physics) / periods,
        "in_loop_mj_step_us": 1e6 * in_loop_physics / steps,
        "python_pct_of_in_loop_physics": 100.0 * (wall / in_loop_physics - 1.0),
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
