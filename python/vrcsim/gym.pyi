from typing import Any, Mapping, Optional

import gymnasium
import numpy as np
import numpy.typing as npt

from . import World

OBSERVATION_COLUMNS: tuple[str, ...]

class FormationEnv(gymnasium.Env[npt.NDArray[np.float32], npt.NDArray[np.float32]]):
    world: World
    followers: int
    def __init__(
        self,
        scenario: str = "paper-fig11",
        *,
        overrides: Optional[Mapping[str, Any]] = None,
        frame_skip: int = 10,
        max_steps: Optional[int] = None,
        max_range: float = 2.0,
        contact_penalty: float = 10.0,
        residual: bool = False,
    ) -> None: ...
    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...
    def step(
        self, action: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]: ...
