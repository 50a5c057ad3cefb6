#!/usr/bin/env python3
"""The standard 30 s hover of `rflysat bench`, flown in RotorPy for a side-by-side speed figure.

RotorPy (PyPI `rotorpy`, not needed by the tests: `python3 -m pip install rotorpy`) is a Python
multirotor simulator with an SE(3) controller. This script flies its default quadrotor at 1 kHz
(the step rflysat uses) for 30 s of hover, repeats it, and prints the median as JSON in the form
`rflysat bench --json` uses, so the two can be compared line by line:

    python3 benches/rotorpy_hover.py            # {"hover": {"sim_s": 30.0, "wall_s": ..., ...}}
    cargo run --release -- bench --json

The two do not do the same work per step: RotorPy integrates the rigid body and rotor speeds with
its own controller and an ideal IMU and motion capture; rflysat adds sensor noise, a battery,
an estimator and PX4-like cascaded control. The figure says how fast each runs a closed-loop hover
on this machine, nothing more.
"""
import argparse
import json
import statistics
import sys
import time


def fly_once(sim_s: float, rate_hz: int) -> float:
    import numpy as np
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    hover_speed = np.sqrt(quad_params["mass"] * 9.81 / (quad_params["num_rotors"] * quad_params["k_eta"]))
    state = {
        "x": np.zeros(3),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(quad_params["num_rotors"], hover_speed),
    }
    env = Environment(
        vehicle=Multirotor(quad_params, initial_state=state),
        controller=SE3Control(quad_params),
        trajectory=HoverTraj(),
        sim_rate=rate_hz,
    )
    t0 = time.perf_counter()
    env.run(t_final=sim_s, terminate=False, plot=False, animate_bool=False, verbose=False)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-s", type=float, default=30.0, help="simulated seconds per flight")
    ap.add_argument("--rate-hz", type=int, default=1000, help="simulation step rate")
    ap.add_argument("--runs", type=int, default=3, help="flights; the median is printed")
    args = ap.parse_args()
    try:
        import rotorpy  # noqa: F401
    except ImportError:
        print("rotorpy is not installed: python3 -m pip install rotorpy", file=sys.stderr)
        return 2
    from importlib.metadata import version

    walls = [fly_once(args.sim_s, args.rate_hz) for _ in range(args.runs)]
    wall = statistics.median(walls)
    steps = args.sim_s * args.rate_hz
    print(json.dumps({
        "simulator": "rotorpy " + version("rotorpy"),
        "rate_hz": args.rate_hz,
        "hover": {
            "sim_s": args.sim_s,
            "wall_s": wall,
            "realtime_factor": args.sim_s / wall,
            "steps_per_s": steps / wall,
        },
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
