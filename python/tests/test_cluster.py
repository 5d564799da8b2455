"""examples/python/cluster_sweep.py on a two-worker Dask cluster gives `vrcsim sweep --no-timing`'s
rows, and examples/slurm/sweep.sbatch's shards concatenate to the whole sweep."""

import csv
import importlib.util
import io
import os
import subprocess

from dask import distributed


def load_example(root):
    spec = importlib.util.spec_from_file_location("cluster_sweep", root / "examples" / "python" / "cluster_sweep.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def cell(text):
    """A CSV cell of `vrcsim sweep` as the Python value of its summary key."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    if ";" in text:
        return [float(x) for x in text.split(";")]
    try:
        return float(text)
    except ValueError:
        return text


def value(x):
    """A summary value in the same terms (numbers as floats, one-element lists as their number)."""
    if isinstance(x, bool) or x is None:
        return x
    if isinstance(x, (int, float)):
        return float(x)
    if isinstance(x, list):
        return [float(v) for v in x] if len(x) != 1 else float(x[0])
    return x


def test_the_dask_sweep_gives_the_cli_sweeps_rows(cli, root):
    example = load_example(root)
    grid = {"formation.a": [0.6, 0.8, 1.0], "formation.method": ["vrc", "l-psi"]}
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    with cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        rows = example.sweep(client, "paper-fig11", grid, seeds=2)
    out = subprocess.run(
        [cli, "sweep", "-s", "paper-fig11", "--grid", "formation.a=0.6,0.8,1.0",
         "--grid", "formation.method=vrc,l-psi", "--seeds", "2", "--no-timing"],
        check=True, capture_output=True, text=True,
    )
    theirs = list(csv.DictReader(io.StringIO(out.stdout)))
    assert len(rows) == len(theirs) == 12
    for ours, row in zip(rows, theirs):
        assert set(ours) == set(row)
        for key in row:
            assert value(ours[key]) == cell(row[key]), key


def test_the_slurm_array_jobs_shards_concatenate_to_the_whole_sweep(cli, root, tmp_path):
    script = root / "examples" / "slurm" / "sweep.sbatch"
    for task in (1, 2, 3):
        env = dict(os.environ, VRCSIM=cli, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_COUNT="3",
                   SLURM_CPUS_PER_TASK="2")
        subprocess.run(["bash", str(script)], check=True, cwd=tmp_path, env=env, capture_output=True)
    shards = sorted(tmp_path.glob("sweep-shard-*.csv"))
    assert [p.name for p in shards] == ["sweep-shard-0001.csv", "sweep-shard-0002.csv", "sweep-shard-0003.csv"]
    joined = "".join(p.read_text() for p in shards)
    whole = subprocess.run(
        [cli, "sweep", "-s", "paper-fig11", "--grid", "formation.a=0.6:1.4:9",
         "--grid", "formation.method=vrc,l-psi,consensus", "--seeds", "4", "--no-timing"],
        check=True, capture_output=True, text=True,
    ).stdout
    assert joined == whole
