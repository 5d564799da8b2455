"""vrcsim.World against the CLI, and its arrays, commands, errors and determinism."""

import csv
import io
import json
import math
import subprocess

import numpy as np
import pytest
import vrcsim

TIMING = {"wall_time_s", "steps_per_second"}


def cli_json(cli, *args):
    out = subprocess.run([cli, "run", *args, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


# Every built-in by name, less the generated families' patterns (`swarm-N`, `maze-N`: a name, not a
# scenario) and `formation-100` (100 followers: slow here, and `vrcsim bench` runs it); `maze-6` stands
# for the maze family.
@pytest.mark.parametrize(
    "name", [n for n in vrcsim.scenarios() if not n.endswith("-N") and n != "formation-100"] + ["maze-6"]
)
def test_summary_equals_the_cli_json_for_every_builtin(cli, name):
    w = vrcsim.World(name)
    w.run()
    ours = {k: v for k, v in w.summary().items() if k not in TIMING}
    theirs = {k: v for k, v in cli_json(cli, "-s", name).items() if k not in TIMING}
    assert ours == theirs
    assert set(w.summary()) == set(cli_json(cli, "-s", name))


def test_seed_and_overrides_reach_the_run_as_the_cli_flags_do(cli):
    w = vrcsim.World("paper-fig7", seed=5, overrides={"formation.a": 0.8, "formation.method": "l-psi"})
    w.run()
    theirs = cli_json(cli, "-s", "paper-fig7", "--seed", "5", "--set", "formation.a=0.8",
                      "--set", "formation.method=l-psi")
    assert {k: v for k, v in w.summary().items() if k not in TIMING} == {
        k: v for k, v in theirs.items() if k not in TIMING
    }


def test_arrays_have_their_shapes_and_dtypes():
    w = vrcsim.World("two-teams")
    n = len(w)
    assert n == 6
    for a in (w.poses(), w.estimated_poses()):
        assert a.shape == (n, 3) and a.dtype == np.float64
    assert w.slots().shape == (n, 2)
    assert w.teams().dtype == np.int64 and list(w.teams()) == [0, 0, 0, 1, 1, 1]
    assert w.roles() == ["leader", "follower", "follower"] * 2
    assert w.formation_size().shape == (2,)
    assert w.clearances().shape == (n,)
    assert w.follower_observation().shape == (4, 5)
    w.step(10)
    assert w.steps == 10 and math.isclose(w.time, 10 * w.dt)
    assert not w.done and w.stop_reason is None


def test_telemetry_holds_the_csv_columns(cli, tmp_path):
    w = vrcsim.World("paper-fig7", telemetry=True)
    w.run()
    data = w.telemetry(as_frame=False)
    path = tmp_path / "run.csv"
    subprocess.run([cli, "run", "-s", "paper-fig7", "--csv", str(path)], check=True, capture_output=True)
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    assert len(data["t"]) == len(rows) == w.steps + 1
    for name in ("t", "r1_x", "r2_theta_e", "r0_v_cmd", "team0_a"):
        assert np.array_equal(data[name], np.array([float(r[name]) for r in rows])), name
    assignments = [[int(x) for x in r["team0_assignment"].split()] for r in rows]
    assert np.array_equal(data["team0_assignment"], np.array(assignments))
    assert set(rows[0]) == set(data)
    frame = w.telemetry()
    assert len(frame) == len(rows) and "team0_assignment_1" in frame


def test_set_command_drives_a_robot_where_told():
    w = vrcsim.World("paper-fig7")
    start = w.poses()[1].copy()
    for _ in range(100):
        w.set_command(1, 0.0, 1.0)
        w.step()
    end = w.poses()[1]
    assert np.hypot(*(end[:2] - start[:2])) < 0.05, "a robot told to turn on the spot stays put"
    assert abs(((end[2] - start[2]) - 1.0 + np.pi) % (2 * np.pi) - np.pi) < 0.1, "and turns by 1 rad"


def drive_follower_at_leader(governed: bool, steps: int = 1500) -> vrcsim.World:
    """Follower 1 of paper-fig7 steered straight at its standing leader, everyone else held still."""
    w = vrcsim.World("paper-fig7")
    for _ in range(steps):
        p = w.poses()
        dx, dy = p[0, :2] - p[1, :2]
        bearing = (np.arctan2(dy, dx) - p[1, 2] + np.pi) % (2 * np.pi) - np.pi
        w.set_command(0, 0.0, 0.0, governed=False)
        w.set_command(2, 0.0, 0.0, governed=False)
        w.set_command(1, 0.4, 4.0 * bearing, governed=governed)
        w.step()
    return w


def test_a_contact_an_ungoverned_command_causes_is_counted_and_the_governor_prevents_it():
    assert drive_follower_at_leader(governed=False).collisions > 0
    held = drive_follower_at_leader(governed=True)
    assert held.collisions == 0
    assert held.summary()["min_separation_m"] > 0.0


def test_bad_input_raises_value_error_with_the_cli_message():
    with pytest.raises(ValueError, match="no-such-scenario"):
        vrcsim.World("no-such-scenario")
    with pytest.raises(ValueError, match="formation.a"):
        vrcsim.World("paper-fig7", overrides={"formation.a": -1})
    with pytest.raises(ValueError, match="unknown field `nope`"):
        vrcsim.World("paper-fig7", overrides={"formation.nope": 1})
    with pytest.raises(ValueError, match="formation.method"):
        vrcsim.World("paper-fig7", overrides={"formation.method": "nope"})
    with pytest.raises(ValueError, match="seed"):
        vrcsim.World("paper-fig7", seed=-1)
    with pytest.raises(ValueError, match="scenario value"):
        vrcsim.World("paper-fig7", overrides={"formation.a": object()})
    with pytest.raises(ValueError):
        vrcsim.World("dt = 0.01\n[[teams]]\nleader = [0, 0]\n")
    w = vrcsim.World("paper-fig7")
    with pytest.raises(ValueError, match=r"needs shape \(2, 2\)"):
        w.set_commands([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"needs shape \(2, 2\)"):
        w.set_commands(np.zeros((3, 2)))
    with pytest.raises(IndexError, match="robots 0 to 2"):
        w.set_command(7, 0.1, 0.0)
    with pytest.raises(ValueError, match="finite"):
        w.set_command(1, float("nan"), 0.0)
    with pytest.raises(ValueError, match="telemetry=True"):
        w.telemetry()


def test_a_toml_string_and_a_toml_file_load_as_the_builtin_does(tmp_path):
    text = vrcsim.World("paper-fig11").to_toml()
    path = tmp_path / "s.toml"
    path.write_text(text)
    a, b, c = vrcsim.World("paper-fig11"), vrcsim.World(text), vrcsim.World(str(path))
    for w in (a, b, c):
        w.run()
    strip = lambda w: {k: v for k, v in w.summary().items() if k not in TIMING | {"scenario"}}
    assert strip(a) == strip(b) == strip(c)


def test_seeded_runs_repeat_exactly_and_another_seed_differs():
    runs = []
    for seed in (4, 4, 5):
        w = vrcsim.World("paper-fig11", seed=seed)
        w.step(2000)
        runs.append(w.poses())
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_retune_changes_a_gain_without_a_reset():
    w = vrcsim.World("paper-fig11")
    w.step(50)
    w.retune("control.k1", 3.5)
    assert w.steps == 50
    assert "k1 = 3.5" in w.to_toml()
    with pytest.raises(ValueError, match="control.k1"):
        w.retune("control.k1", -1.0)


def test_set_commands_drives_every_follower_and_nan_leaves_one_alone():
    w, plain = vrcsim.World("paper-fig7"), vrcsim.World("paper-fig7")
    before = w.poses()
    w.set_commands([[0.0, 2.0], [np.nan, np.nan]])
    w.step()
    plain.step()
    after = w.poses()
    assert after[1, 2] - before[1, 2] > 0.0, "follower 1 turned as told"
    assert np.array_equal(after[2], plain.poses()[2]), "follower 2 drove as its controller does"
    assert vrcsim.methods() == ["vrc", "l-psi", "consensus"]


def test_a_bad_row_of_commands_sets_none_of_them():
    w, plain = vrcsim.World("paper-fig7"), vrcsim.World("paper-fig7")
    with pytest.raises(ValueError, match="row 1"):
        w.set_commands([[0.0, 2.0], [0.1, np.inf]])
    with pytest.raises(ValueError, match="row 0"):
        w.set_commands([[np.nan, 0.0], [0.1, 0.0]])
    w.step()
    plain.step()
    assert np.array_equal(w.poses(), plain.poses())


def test_negative_indices_and_counts_raise_what_python_expects():
    w = vrcsim.World("paper-fig7")
    with pytest.raises(IndexError, match="robots 0 to 2"):
        w.set_command(-1, 0.0, 0.0)
    with pytest.raises(IndexError):
        w.add_command(3, 0.0, 0.0)
    with pytest.raises(ValueError, match="0 or more"):
        w.step(-1)
    assert w.step(0) is False and w.steps == 0


def test_the_example_notebook_runs_cell_by_cell(root):
    # The notebook's code cells, run in order in one namespace as a kernel would (no Jupyter needed).
    import matplotlib

    matplotlib.use("Agg")
    notebook = json.loads((root / "examples" / "python" / "quickstart.ipynb").read_text())
    namespace: dict = {}
    cells = [c for c in notebook["cells"] if c["cell_type"] == "code"]
    assert len(cells) >= 3
    for cell in cells:
        exec(compile("".join(cell["source"]), "quickstart.ipynb", "exec"), namespace)
    assert namespace["s"]["stop_reason"] == "goal_reached"
    assert [m for m, *_ in namespace["rows"]] == vrcsim.methods()
