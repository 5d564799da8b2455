"""vrcsim from Python: multi-robot formation control around a Virtual Robot's Center.

The simulation core is vrcsim's Rust code (``vrcsim._core``); this module gives it Python's names and
types. A ``World`` is one run::

    import vrcsim
    w = vrcsim.World("paper-fig11", seed=3, overrides={"formation.a": 0.8})
    w.run()
    print(w.summary()["elapsed_s"])

Scenarios are the built-ins (``vrcsim.scenarios()``), a TOML file's path, or TOML text; every field is
described in the repository's ``docs/scenarios.md``. ``vrcsim.gym.FormationEnv`` is a Gymnasium
environment (``pip install "./python[gym]"``).
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np

from . import _core

__all__ = ["World", "scenarios", "methods", "toml_value", "__version__"]
__version__: str = _core.__version__


def scenarios() -> dict[str, str]:
    """The built-in scenarios and the generated families (``swarm-N``): name -> description."""
    return dict(_core.scenarios())


def methods() -> list[str]:
    """The formation methods ``formation.method`` may name: ``vrc``, ``l-psi``, ``consensus``."""
    return list(_core.methods())


def toml_value(value: Any) -> str:
    """``value`` written as the TOML value ``--set KEY=VALUE`` takes (bool, number, string, list)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise ValueError(
        f"cannot write {value!r} ({type(value).__name__}) as a scenario value: "
        "give a bool, a number, a string or a list of those"
    )


def _assignments(overrides: Mapping[str, Any] | None, seed: int | None) -> list[str]:
    out = []
    for key, value in (overrides or {}).items():
        if not isinstance(key, str) or not key:
            raise ValueError(f"override key {key!r} is not a dotted field name such as 'formation.a'")
        out.append(f"{key}={toml_value(value)}")
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed {seed!r} is not a whole number of at least 0")
        out.append(f"seed={int(seed)}")
    return out


class World(_core.World):
    """One run of a scenario.

    ``scenario`` is a built-in or generated name (``"paper-fig11"``, ``"swarm-100"``), a TOML file's
    path, or TOML text. ``seed`` replaces the scenario's seed; ``overrides`` maps dotted fields to
    values as ``vrcsim run --set`` takes them (``{"formation.a": 0.8, "formation.method": "l-psi"}``).
    ``telemetry=True`` records every step for :meth:`telemetry`. Bad input raises ``ValueError``
    with the message the CLI prints.
    """

    def __new__(
        cls,
        scenario: str,
        *,
        seed: int | None = None,
        overrides: Mapping[str, Any] | None = None,
        telemetry: bool = False,
    ) -> "World":
        if not isinstance(scenario, str):
            raise ValueError(
                f"scenario must be a name, a TOML file's path or TOML text, not {type(scenario).__name__}"
            )
        return super().__new__(cls, scenario, _assignments(overrides, seed), bool(telemetry))

    def summary(self) -> dict[str, Any]:
        """The run summary: exactly the keys and values of ``vrcsim run --json``."""
        return json.loads(self.summary_json())

    def telemetry(self, as_frame: bool | None = None):
        """Every recorded step's CSV columns (``vrcsim run --csv``): a dict of numpy arrays, or a
        pandas DataFrame when ``as_frame`` is true (by default when pandas is installed).

        Each team's assignment (``team{j}_assignment``) is an int array of shape (steps, followers) in
        the dict, and one column per follower (``team{j}_assignment_{k}``) in the DataFrame. Raises
        ``ValueError`` unless the world was built with ``telemetry=True``.
        """
        got = self.telemetry_columns()
        if got is None:
            raise ValueError("this world records no telemetry: build it with World(..., telemetry=True)")
        names, columns, assignments = got
        data: dict[str, np.ndarray] = dict(zip(names, columns))
        for j, a in enumerate(assignments):
            data[f"team{j}_assignment"] = a
        if as_frame is None:
            try:
                import pandas  # noqa: F401
            except ImportError:
                as_frame = False
            else:
                as_frame = True
        if not as_frame:
            return data
        import pandas as pd

        flat = {k: v for k, v in data.items() if v.ndim == 1}
        for j, a in enumerate(assignments):
            for k in range(a.shape[1]):
                flat[f"team{j}_assignment_{k}"] = a[:, k]
        return pd.DataFrame(flat)

    def set_commands(self, commands, *, residual: bool = False) -> None:
        """Drives every follower (robot order) at the (v, omega) of its row of ``commands``, shape
        (followers, 2), for the next step, or with ``residual=True`` adds each row to what vrcsim's own
        controller asks; a row of NaN leaves that follower to its controller."""
        a = np.ascontiguousarray(commands, dtype=np.float64)
        if a.ndim != 2:
            followers = self.roles().count("follower")
            raise ValueError(
                f"commands has shape {a.shape}; this world has {followers} followers, so it needs shape "
                f"({followers}, 2): one (v, omega) row per follower"
            )
        self.set_follower_commands(a, residual)

    def retune(self, key: str, value: Any) -> None:  # type: ignore[override]
        """Sets one tunable (``"control.k1"``, ``"potential.d0"``, ...) while the run goes on."""
        super().retune(f"{key}={toml_value(value)}")

    def __repr__(self) -> str:
        state = self.stop_reason or "running"
        return f"<vrcsim.World {len(self)} robots, t = {self.time:.2f} s, {state}>"
