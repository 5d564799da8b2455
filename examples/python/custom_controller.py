"""Your own follower controller in Python, driving vrcsim's robots through the speed governor.

Each step every follower gets a go-to-slot command (v, omega); the leader keeps vrcsim's controller.
    python examples/python/custom_controller.py [SCENARIO]
"""

import sys

import numpy as np
import vrcsim

world = vrcsim.World(sys.argv[1] if len(sys.argv) > 1 else "paper-fig11")
followers = [i for i, role in enumerate(world.roles()) if role == "follower"]
while not world.done:
    poses, slots = world.poses(), world.slots()
    for i in followers:
        dx, dy = slots[i] - poses[i, :2]
        bearing = np.arctan2(dy, dx) - poses[i, 2]
        bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
        world.set_command(i, 1.0 * np.hypot(dx, dy) * max(np.cos(bearing), 0.0), 4.0 * bearing)
    world.step()
s = world.summary()
print(f"{s['stop_reason']}: formation error RMS {s['formation_error_rms_m']:.3f} m, "
      f"{s['collisions_robot_robot'] + s['collisions_robot_obstacle']} collisions")
