"""A parameter sweep of vrcsim runs as tasks on Dask's distributed scheduler.

Each run (one grid point and seed) is one task; the scheduler spreads them over its workers, here a
``LocalCluster`` of two, and the same code runs unchanged on any Dask cluster (pass its scheduler's
address). The rows are the summaries ``vrcsim sweep --no-timing`` writes, in its order: the grid's first
key varying slowest, seeds innermost.

    python examples/python/cluster_sweep.py paper-fig11 formation.a=0.6,0.8,1.0 --seeds 2
    python examples/python/cluster_sweep.py paper-fig11 formation.a=0.6,0.8,1.0 --scheduler tcp://host:8786
"""

from __future__ import annotations

import argparse
import csv
import itertools
import sys
from typing import Any

import vrcsim

#: The summary keys that measure the wall clock, left out as ``vrcsim sweep --no-timing`` does.
TIMING_KEYS = ("wall_time_s", "steps_per_second")


def run_one(scenario: str, point: dict[str, Any], seed: int) -> dict[str, Any]:
    """One run to its end: its grid point, its seed and its summary without the timing keys."""
    world = vrcsim.World(scenario, seed=seed, overrides=point)
    world.run()
    summary = {k: v for k, v in world.summary().items() if k not in TIMING_KEYS and k != "seed"}
    return {**point, "seed": seed, **summary}


def runs(scenario: str, grid: dict[str, list[Any]], seeds: int) -> list[tuple[dict[str, Any], int]]:
    """Every (grid point, seed) in ``vrcsim sweep``'s order: the scenario's seed and the ones after it."""
    first = vrcsim.World(scenario).summary()["seed"]
    keys = list(grid)
    points = [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]
    return [(p, first + k) for p in points for k in range(seeds)]


def sweep(client, scenario: str, grid: dict[str, list[Any]], seeds: int = 1) -> list[dict[str, Any]]:
    """Submits every run to ``client`` (a ``dask.distributed.Client``) and gathers the rows in order."""
    jobs = runs(scenario, grid, seeds)
    futures = [client.submit(run_one, scenario, p, s, pure=False) for p, s in jobs]
    return client.gather(futures)


def parse_axis(spec: str) -> tuple[str, list[Any]]:
    """``KEY=V1,V2,...`` with numbers read as numbers, as ``vrcsim sweep --grid`` reads a list."""
    key, _, values = spec.partition("=")
    if not key or not values:
        raise SystemExit(f"grid {spec!r}: expected KEY=V1,V2,... (e.g. formation.a=0.6,0.8,1.0)")

    def value(v: str) -> Any:
        for kind in (int, float):
            try:
                return kind(v)
            except ValueError:
                pass
        return v

    return key, [value(v.strip()) for v in values.split(",")]


def main(argv: list[str] | None = None) -> None:
    from dask.distributed import Client, LocalCluster

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("grid", nargs="+", help="KEY=V1,V2,... (repeatable)")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--scheduler", help="a running scheduler's address; default: a local cluster of 2")
    args = ap.parse_args(argv)
    grid = dict(parse_axis(g) for g in args.grid)
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        client = Client(LocalCluster(n_workers=2, threads_per_worker=1, processes=True))
    with client:
        rows = sweep(client, args.scenario, grid, args.seeds)
    out = csv.DictWriter(sys.stdout, fieldnames=list(rows[0]))
    out.writeheader()
    for r in rows:
        out.writerow({k: cell(v) for k, v in r.items()})


def cell(v: Any) -> Any:
    """A summary value as ``vrcsim sweep`` writes its cell: lists joined by ``;``, booleans in lower
    case, None empty."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return ";".join(map(str, v))
    return "" if v is None else v


if __name__ == "__main__":
    main()
