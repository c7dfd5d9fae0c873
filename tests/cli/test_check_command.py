"""`kinframe check` (colliding pairs and the minimum distance at configurations; exit 0 free,
1 colliding, 2 on an error) and `kinframe ik --scene`, run as users run them: a real
``python -m kinframe`` subprocess and the in-process main."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from kinframe.cli import EXIT_ERROR, EXIT_UNREACHABLE, main
from kinframe.cli.check_commands import EXIT_COLLIDING

HOME = ["0", "0", "0", "0", "0"]  # the Rhino's arm joints (the gripper is held by default)
LOWERED = ["0", "0.75", "0", "0", "0"]  # the shoulder down: the tool 19 cm under the table top


def kinframe(*argv: str) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [sys.executable, "-m", "kinframe", *argv], capture_output=True, text=True, timeout=300
    )
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    return proc


def run(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own errors (a bad --padding) exit from parsing
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_the_rhino_at_home_in_its_workcell_is_free():
    proc = kinframe("check", "rhino_xr", "--q", *HOME, "--scene", "default")
    assert proc.returncode == 0, proc.stderr
    assert "free: no pair closer than the padding" in proc.stdout
    assert "rhino_xr workcell" in proc.stdout and "padding 5 mm" in proc.stdout
    assert "min distance" in proc.stdout


def test_the_tool_under_the_table_names_the_pair(capsys):
    code, out, err = run(capsys, "check", "rhino_xr", "--q", *LOWERED, "--scene", "default")
    assert code == EXIT_COLLIDING == 1, err
    assert "in collision:" in out
    assert "tool – table (scene" in out and "forearm – table (scene" in out
    proc = kinframe("check", "rhino_xr", "--q", *LOWERED, "--scene", "default")
    assert proc.returncode == EXIT_COLLIDING and proc.stdout == out


def test_json_schema(capsys):
    code, out, _ = run(capsys, "check", "rhino_xr", "--q", *LOWERED, "--scene", "default", "--json")
    assert code == EXIT_COLLIDING
    data = json.loads(out)
    assert data["robot"] == "rhino_xr"
    assert data["joint_names"] == ["waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll"]
    assert data["q"] == [0.0, 0.75, 0.0, 0.0, 0.0]
    assert data["scene"].endswith("rhino_xr_workcell.toml")
    assert data["padding"] == 0.005 and data["in_collision"] is True
    assert data["collisions"], "the pairs below the table"
    for c in data["collisions"]:
        assert set(c) == {"a", "b", "kind", "distance"}
        assert c["kind"] in ("self", "scene") and c["distance"] < data["padding"]
    pairs = [(c["a"], c["b"]) for c in data["collisions"]]
    assert ("tool", "table") in pairs and len(set(pairs)) == len(pairs)  # each pair once
    d = data["min_distance"]
    assert set(d) == {"distance", "a", "b", "kind", "point_a", "point_b"}
    assert d["distance"] == pytest.approx(data["collisions"][0]["distance"], abs=1e-9)
    closest = [
        (c["a"], c["b"]) for c in data["collisions"] if c["distance"] <= d["distance"] + 1e-9
    ]
    assert (d["a"], d["b"]) in closest  # the closest pair (ties in either order)
    # the table is the plane z = 0: its witness point is on it, the link's below it by the depth
    assert d["b"] == "table" and d["point_b"][2] == pytest.approx(0.0, abs=1e-9)
    assert d["point_a"][2] == pytest.approx(d["distance"], abs=1e-9)


def test_json_of_a_free_configuration(capsys):
    code, out, _ = run(capsys, "check", "ur5", "--q", "0", "-1.5", "0", "0", "0", "0", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["scene"] is None and data["obstacles"] == [] and data["padding"] == 0.0
    assert data["collisions"] == [] and data["in_collision"] is False
    d = data["min_distance"]
    gap = np.linalg.norm(np.subtract(d["point_b"], d["point_a"]))
    assert d["distance"] > 0 and gap == pytest.approx(d["distance"], rel=1e-6)


def test_a_padding_makes_a_near_miss_collide(capsys):
    code, out, _ = run(capsys, "check", "ur5", "--q", "0", "-1.5", "0", "0", "0", "0", "--json")
    gap = json.loads(out)["min_distance"]["distance"]  # about 14 mm, wrist 1 to wrist 3
    code, out, _ = run(
        capsys, "check", "ur5", "--q", "0", "-1.5", "0", "0", "0", "0",
        "--padding", repr(gap * 2), "--json",
    )  # fmt: skip
    assert code == EXIT_COLLIDING
    data = json.loads(out)
    assert data["padding"] == pytest.approx(gap * 2)
    assert data["collisions"][0]["distance"] == pytest.approx(gap, abs=1e-9)


def test_without_a_scene_only_self_collisions_are_checked(capsys):
    code, out, _ = run(capsys, "check", "rhino_xr", "--q", *LOWERED)
    assert code == 0  # the table is not implicitly there
    assert "scene: none, self-collisions only (--scene default adds obstacles)" in out


def test_many_configurations_from_a_file(capsys, tmp_path):
    text = tmp_path / "qs.txt"
    text.write_text(
        f"# home, then lowered\n{' '.join(HOME)}\n\n{','.join(LOWERED)}\nshoulder=0.75\n",
        encoding="utf-8",
    )
    code, out, _ = run(capsys, "check", "rhino_xr", "--q-file", str(text), "--scene", "default")
    assert code == EXIT_COLLIDING
    assert "3 configurations" in out and "(2 colliding)" in out
    assert "line 2:" in out and "line 4:" in out and "line 5:" in out
    code, out, _ = run(
        capsys, "check", "rhino_xr", "--q-file", str(text), "--scene", "default", "--json"
    )
    data = json.loads(out)
    assert data["labels"] == ["line 2", "line 4", "line 5"] and data["colliding"] == [1, 2]
    assert [c["in_collision"] for c in data["configurations"]] == [False, True, True]
    rows = tmp_path / "qs.npy"
    np.save(rows, np.array([[0.0] * 5, [0.0] * 5]))
    code, out, _ = run(capsys, "check", "rhino_xr", "--q-file", str(rows), "--scene", "default")
    assert code == 0 and "row 2:" in out


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["rhino_xr", "--q", "0", "0"], "takes 5 joint values"),
        (["no_such_robot"], "no_such_robot"),
        (["rhino_xr", "--scene", "missing.toml"], "missing.toml: cannot read it"),
        (["ur5", "--scene", "default"], "ur5 has no bundled workcell"),
        (["rhino_xr", "--padding", "-0.1"], "--padding is a clearance >= 0"),
        (["rhino_xr", "--q", *HOME, "--q-file", "x.txt"], "either --q or --q-file"),
    ],
)
def test_bad_input_is_one_line_and_a_nonzero_exit(capsys, argv, expected):
    code, _, err = run(capsys, "check", *argv)
    assert code == EXIT_ERROR
    assert expected in one_line(err)


def test_a_malformed_scene_names_the_file_and_the_obstacle(tmp_path):
    bad = tmp_path / "bench.toml"
    bad.write_text('[[obstacles]]\nname = "crate"\nshape = "box"\nsize = [1, 2]\n', "utf-8")
    proc = kinframe("check", "rhino_xr", "--scene", str(bad))
    assert proc.returncode == EXIT_ERROR
    line = one_line(proc.stderr)
    assert str(bad) in line and "obstacle 'crate'" in line and "size" in line


def test_a_bad_line_of_a_q_file_is_named(capsys, tmp_path):
    text = tmp_path / "qs.txt"
    text.write_text("0 0 0 0 0\n0 0 0\n", encoding="utf-8")
    code, _, err = run(capsys, "check", "rhino_xr", "--q-file", str(text))
    assert code == EXIT_ERROR
    assert f"--q-file {text} line 2" in one_line(err)


# -- kinframe ik --scene -----------------------------------------------------------------------
def test_ik_with_a_scene_drops_the_colliding_branches(capsys):
    # straight down above the table: one branch folds the hand back into the forearm
    argv = ["ik", "rhino_xr", "--target", "0.2", "0.05", "0.2", "--pitch", "pi/2", "--all"]
    code, out, _ = run(capsys, *argv, "--json")
    assert code == 0
    plain = json.loads(out)
    assert plain["collision"] is None  # no scene: nothing checked, none implied
    code, out, _ = run(capsys, *argv, "--scene", "default", "--json")
    data = json.loads(out)
    collision = data["collision"]
    assert collision["scene"].endswith("rhino_xr_workcell.toml")
    assert collision["dropped"] == len(collision["colliding"]) >= 1
    assert data["solution_count"] + collision["dropped"] == plain["solution_count"]
    kept = [q for q in plain["solutions"] if q in data["solutions"]]
    assert kept == data["solutions"]  # the same order
    for c in collision["colliding"]:
        assert c["q"] in plain["solutions"] and c["collisions"]
    assert collision["colliding"][0]["collisions"][0]["kind"] == "self"
    code, out, _ = run(capsys, *argv, "--scene", "default")
    assert f"collisions: {collision['dropped']} closed-form branch" in out


def test_ik_whose_every_solution_collides_is_exit_3_with_the_pair(capsys):
    argv = ["ik", "rhino_xr", "--target", "0.2", "0", "-0.05", "--pitch", "1.5"]
    code, out, err = run(capsys, *argv, "--scene", "default", "--json")
    assert code == EXIT_UNREACHABLE
    data = json.loads(out)
    assert data["reachable"] is False and data["reason_code"] == "in_collision"
    assert "table" in data["reason"] and data["collision"]["dropped"] >= 1
    assert "in collision" in one_line(err) and "table" in err
    code, _, _ = run(capsys, *argv)
    assert code == 0  # the same target without the workcell


def test_ik_family_refuses_a_scene(capsys):
    code, _, err = run(
        capsys, "ik", "panda", "--target", "0.4", "0.1", "0.5", "--family", "4",
        "--padding", "0.01",
    )  # fmt: skip
    assert code == EXIT_ERROR
    assert "--family" in one_line(err)
