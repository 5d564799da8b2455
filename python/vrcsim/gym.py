"""A Gymnasium environment on vrcsim: drive the followers of a formation (``pip install "./python[gym]"``).

The leader follows its path with vrcsim's own controller; the agent commands every follower's
(v, omega) each step, through the same speed governor, limits, plant and odometry as vrcsim's
controllers. ``residual=True`` instead adds the action to what vrcsim's own controller (the scenario's
formation method) asks: a residual policy starts from a formation that already holds.
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium
import numpy as np
from gymnasium import spaces

from . import World

__all__ = ["FormationEnv"]

#: Columns of one follower's row of the observation (see ``World.follower_observation``).
OBSERVATION_COLUMNS = ("along_m", "across_m", "heading_rad", "speed_m_s", "clearance_m")


class FormationEnv(gymnasium.Env):
    """Followers of a vrcsim formation as the agent's to drive.

    Observation: one row per follower, flattened (float32): its offset from its slot along and across
    the formation's heading (m), its heading relative to the formation's (rad), its speed (m/s) and its
    clearance to the nearest obstacle (m, capped at ``max_range``).

    Action: one (v, omega) per follower, flattened, each in [-1, 1] as a share of the robots' top speed
    and turn rate (``residual=False``), or of half of them added to vrcsim's own controller's command
    (``residual=True``).

    Reward: minus the followers' mean distance to their slots (m), minus ``contact_penalty`` per new
    contact. ``terminated`` when the goal is reached or a contact happens; ``truncated`` when the run
    ends otherwise (out of time, stalled, blocked) or after ``max_steps`` agent steps.

    ``frame_skip`` simulation steps of ``dt`` make one agent step. ``reset(seed=...)`` seeds the run's
    noise, so a seeded episode repeats exactly.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: str = "paper-fig11",
        *,
        overrides: Mapping[str, Any] | None = None,
        frame_skip: int = 10,
        max_steps: int | None = None,
        max_range: float = 2.0,
        contact_penalty: float = 10.0,
        residual: bool = False,
    ) -> None:
        super().__init__()
        if frame_skip < 1:
            raise ValueError(f"frame_skip {frame_skip} must be at least 1")
        self.scenario = scenario
        self.overrides = dict(overrides or {})
        self.frame_skip = int(frame_skip)
        self.max_steps = max_steps
        self.max_range = float(max_range)
        self.contact_penalty = float(contact_penalty)
        self.residual = bool(residual)
        self.world = World(scenario, overrides=self.overrides)
        self.followers = self.world.roles().count("follower")
        if self.followers == 0:
            raise ValueError(f"scenario {scenario!r} has no followers to drive")
        max_v, max_omega = self.world.limits()
        self._scale = np.array([max_v, max_omega]) * (0.5 if self.residual else 1.0)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2 * self.followers,), dtype=np.float32)
        n = self.followers * len(OBSERVATION_COLUMNS)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self._steps = 0
        self._contacts = 0

    def _observe(self) -> np.ndarray:
        return self.world.follower_observation(self.max_range).astype(np.float32).ravel()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        run_seed = int(self.np_random.integers(0, 2**63 - 1))
        self.world = World(self.scenario, seed=run_seed, overrides=self.overrides)
        self._steps = 0
        self._contacts = 0
        return self._observe(), {"time": self.world.time}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(self.followers, 2) * self._scale
        for _ in range(self.frame_skip):
            self.world.set_follower_commands(a, self.residual)
            if self.world.step():
                break
        self._steps += 1
        contacts = self.world.collisions
        new_contacts = contacts - self._contacts
        self._contacts = contacts
        reward = -self.world.formation_error() - self.contact_penalty * new_contacts
        reason = self.world.stop_reason
        terminated = reason == "goal_reached" or new_contacts > 0
        truncated = not terminated and (
            reason is not None or (self.max_steps is not None and self._steps >= self.max_steps)
        )
        info = {"time": self.world.time, "stop_reason": reason, "contacts": contacts}
        return self._observe(), float(reward), bool(terminated), bool(truncated), info
