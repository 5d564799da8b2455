"""Type stubs of vrcsim's native module (the Rust simulation core); use it through ``vrcsim``."""

from typing import Optional

import numpy as np
import numpy.typing as npt

__version__: str

def scenarios() -> list[tuple[str, str]]:
    """The built-in scenarios and generated families: (name, description) pairs."""

def methods() -> list[str]:
    """The formation methods ``formation.method`` may name."""

class World:
    """One run of a scenario (``vrcsim.World`` adds keyword arguments and Python types)."""

    def __new__(cls, scenario: str, overrides: list[str] = ..., telemetry: bool = ...) -> "World": ...
    def step(self, n: int = 1) -> bool:
        """Advances by ``n`` steps (fewer if the run ends); returns whether it has ended."""
    def run(self) -> None:
        """Runs to the end."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def steps(self) -> int:
        """Steps taken."""
    @property
    def dt(self) -> float:
        """The time step, s."""
    @property
    def done(self) -> bool:
        """Whether the run has ended."""
    @property
    def stop_reason(self) -> Optional[str]:
        """``goal_reached``, ``duration``, ``blocked``, ``stalled``, or None while running."""
    @property
    def stop_detail(self) -> Optional[str]:
        """Why the run ended short of its goal, in words."""
    @property
    def collisions(self) -> int:
        """Robot-robot plus robot-obstacle collisions so far."""
    def __len__(self) -> int: ...
    def poses(self) -> npt.NDArray[np.float64]:
        """True poses, shape (robots, 3): x m, y m, theta rad."""
    def estimated_poses(self) -> npt.NDArray[np.float64]:
        """Dead-reckoned poses, shape (robots, 3)."""
    def slots(self) -> npt.NDArray[np.float64]:
        """Each robot's place in its formation now, shape (robots, 2) (a leader's: its position)."""
    def formation_size(self) -> npt.NDArray[np.float64]:
        """Each team's formation size ``a``, m."""
    def formation_heading(self) -> npt.NDArray[np.float64]:
        """Each team's heading reference, rad."""
    def teams(self) -> npt.NDArray[np.int64]:
        """Each robot's team index."""
    def roles(self) -> list[str]:
        """Each robot's role, ``"leader"`` or ``"follower"``."""
    def clearances(self) -> npt.NDArray[np.float64]:
        """Each robot's distance to the nearest obstacle, m (inf on an empty map)."""
    def follower_observation(self, max_range: float = 2.0) -> npt.NDArray[np.float64]:
        """Per follower: offset from its slot along and across the heading, relative heading, speed,
        clearance (capped at ``max_range``); shape (followers, 5)."""
    def set_follower_commands(self, commands: npt.NDArray[np.float64], residual: bool = False) -> None:
        """(v, omega) per follower for the next step, shape (followers, 2), or added to vrcsim's own
        controller's with ``residual=True``; NaN rows are left alone."""
    def add_command(self, i: int, dv: float, domega: float) -> None:
        """Adds (dv, domega) to what robot ``i``'s own controller asks for the next step."""
    def formation_error(self) -> float:
        """The followers' mean distance to their slots now, m."""
    def limits(self) -> tuple[float, float]:
        """The robots' top speed (m/s) and turn rate (rad/s)."""
    def summary_json(self) -> str:
        """The ``vrcsim run --json`` summary as JSON text."""
    def telemetry_columns(
        self,
    ) -> Optional[tuple[list[str], list[npt.NDArray[np.float64]], list[npt.NDArray[np.int64]]]]:
        """Recorded columns: names, values, each team's assignments; None without telemetry."""
    def set_command(self, i: int, v: float, omega: float, governed: bool = True) -> None:
        """Drives robot ``i`` at (v, omega) for the next step; the governor applies unless
        ``governed=False``."""
    def retune(self, assignment: str) -> None:
        """Sets one tunable, ``"KEY=VALUE"``, without a reset."""
    def to_toml(self) -> str:
        """The scenario as TOML, every field written."""
