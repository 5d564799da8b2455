"""The Python package's speed targets on paper-fig11 (docs/BENCHMARKS.md, "From Python").

    python python/benchmarks/bench.py [--cli target/release/vrcsim] [--repeats 11]

Measured alternately, one round of every measure after another, and reported as medians:
- the CLI's own ``run --json`` ``steps_per_second`` (World::step only);
- ``World("paper-fig11").run()`` from Python: steps over the wall time of ``run()``;
- a Python loop of ``world.step()`` calls, one step each;
- the same loop with a Python go-to-slot law setting every follower's command each step (the work
  ``bench/irsim/scene.py`` does beside ir-sim's step);
- ``FormationEnv.step()`` with ``frame_skip=1`` (one simulation step per call) and fixed actions.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import time

import numpy as np
import vrcsim
from vrcsim.gym import FormationEnv

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_rate(cli: str) -> float:
    out = subprocess.run([cli, "run", "-s", "paper-fig11", "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["steps_per_second"]


def run_rate() -> float:
    w = vrcsim.World("paper-fig11")
    t = time.perf_counter()
    w.run()
    return w.steps / (time.perf_counter() - t)


def loop_rate() -> float:
    w = vrcsim.World("paper-fig11")
    step = w.step
    t = time.perf_counter()
    while not step():
        pass
    return w.steps / (time.perf_counter() - t)


def controller_rate() -> float:
    """A Python go-to-slot law for every follower each step (what ir-sim's scene runs beside its step)."""
    w = vrcsim.World("paper-fig11")
    followers = [i for i, r in enumerate(w.roles()) if r == "follower"]
    t = time.perf_counter()
    while not w.done:
        poses, slots = w.poses(), w.slots()
        for i in followers:
            dx, dy = slots[i] - poses[i, :2]
            bearing = (np.arctan2(dy, dx) - poses[i, 2] + np.pi) % (2 * np.pi) - np.pi
            w.set_command(i, float(np.hypot(dx, dy) * max(np.cos(bearing), 0.0)), float(4.0 * bearing))
        w.step()
    return w.steps / (time.perf_counter() - t)


def env_rate(steps: int = 5000) -> float:
    env = FormationEnv("paper-fig11", frame_skip=1)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, np.float32)
    n = 0
    t = time.perf_counter()
    while n < steps:
        _, _, terminated, truncated, _ = env.step(action)
        n += 1
        if terminated or truncated:
            env.reset(seed=n)
    return n / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default=os.environ.get("VRCSIM_BIN", str(ROOT / "target" / "release" / "vrcsim")))
    ap.add_argument("--repeats", type=int, default=11)
    args = ap.parse_args()
    measures = {"cli run": lambda: cli_rate(args.cli), "World.run()": run_rate,
                "world.step() loop": loop_rate, "Python controller": controller_rate, "env.step()": env_rate}
    got: dict[str, list[float]] = {k: [] for k in measures}
    for _ in range(args.repeats):
        for name, f in measures.items():
            got[name].append(f())
    load = " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    print(f"machine: {os.cpu_count()} cores, load average {load}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    med = {k: statistics.median(v) for k, v in got.items()}
    for name, v in got.items():
        print(f"{name:18} median {med[name]:>10.0f} steps/s  (range {min(v):.0f}-{max(v):.0f}, {len(v)} rounds)")
    print(f"World.run() / cli run: {med['World.run()'] / med['cli run']:.2f}")


if __name__ == "__main__":
    main()
