"""A random-policy rollout of the Gymnasium environment (needs ``pip install "./python[gym]"``).

    python examples/python/gym_rollout.py [EPISODES]
"""

import sys

from vrcsim.gym import FormationEnv

env = FormationEnv("paper-fig11", residual=True)
for episode in range(int(sys.argv[1]) if len(sys.argv) > 1 else 3):
    obs, info = env.reset(seed=episode)
    total, steps, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total, steps, done = total + reward, steps + 1, terminated or truncated
    print(f"episode {episode}: {steps} steps, return {total:.1f}, ended {info['stop_reason']}, "
          f"{info['contacts']} contacts")
