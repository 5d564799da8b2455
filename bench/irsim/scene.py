"""Steps ir-sim's fig11.yaml headless for a fixed number of steps and prints one JSON line:
{"steps", "wall_s", "steps_per_second", "leader_final": [x, y]}.

The leader runs ir-sim's own `dash` behaviour along the waypoints; the two followers get velocity
commands from a go-to-slot controller here (their slots: a triangle of side a = 1 m behind the
leader), the cheapest stand-in for vrcsim's formation controller. The timed loop is env.step plus
that controller; building the environment is not timed.
"""

import argparse
import json
import math
import pathlib
import time

import irsim

# Slots in the leader's frame (x forward, y left), m: vrcsim's triangle with a = 1.
SLOTS = [(-math.sqrt(3) / 2, 0.5), (-math.sqrt(3) / 2, -0.5)]
MAX_V, MAX_W = 0.7, math.pi  # vrcsim's default robot.max_v (m/s) and robot.max_omega (rad/s)


def go_to_slot(leader, follower, slot):
    """[v, w] steering `follower` (x, y, theta) towards `slot` of `leader`."""
    lx, ly, lt = leader
    fx, fy, ft = follower
    tx = lx + math.cos(lt) * slot[0] - math.sin(lt) * slot[1]
    ty = ly + math.sin(lt) * slot[0] + math.cos(lt) * slot[1]
    dx, dy = tx - fx, ty - fy
    bearing = math.atan2(math.sin(math.atan2(dy, dx) - ft), math.cos(math.atan2(dy, dx) - ft))
    v = min(MAX_V, max(0.0, 1.5 * math.hypot(dx, dy) * math.cos(bearing)))
    w = min(MAX_W, max(-MAX_W, 3.0 * bearing))
    return [[v], [w]]


def pose(robot):
    s = robot.state
    return float(s[0, 0]), float(s[1, 0]), float(s[2, 0])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=15000, help="steps to time (default 15000 = 150 s)")
    args = ap.parse_args()

    world = pathlib.Path(__file__).with_name("fig11.yaml")
    env = irsim.make(str(world), headless=True, log_level="WARNING")
    robots = env.robot_list
    start = time.perf_counter()
    for _ in range(args.steps):
        leader = pose(robots[0])
        actions = [go_to_slot(leader, pose(robots[i + 1]), slot) for i, slot in enumerate(SLOTS)]
        env.step(actions, action_id=[1, 2])
    wall = time.perf_counter() - start
    env.end(0)
    print(json.dumps({
        "steps": args.steps,
        "wall_s": wall,
        "steps_per_second": args.steps / wall,
        "leader_final": list(pose(robots[0])[:2]),
        "ir_sim_version": irsim.__version__,
    }))


if __name__ == "__main__":
    main()
