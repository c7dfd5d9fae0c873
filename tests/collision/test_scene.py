"""Scene files: what they hold, and one line naming the file, obstacle and problem otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from kinframe.collision import load_scene
from kinframe.exceptions import SceneError

GOOD = """\
name = "bench"
padding = 0.01

[[obstacles]]
name = "table"
shape = "halfspace"
normal = [0, 0, 2]
offset = 0.5
ignore = ["base_link"]

[[obstacles]]
name = "crate"
shape = "box"
size = [0.1, 0.2, 0.3]
xyz = [0.5, 0, 0.15]
rpy = [0, 0, 1.5707963267948966]
color = [1, 0, 0, 0.5]

[[obstacles]]
name = "post"
shape = "cylinder"
radius = 0.02
length = 0.4

[[obstacles]]
name = "bar"
shape = "capsule"
radius = 0.02
length = 0.4

[[obstacles]]
name = "ball"
shape = "sphere"
radius = 0.05
"""


def test_a_scene_file_reads_into_obstacles(scene_file):
    scene = load_scene(scene_file(GOOD))
    assert scene.name == "bench" and scene.padding == 0.01
    assert scene.names() == ["table", "crate", "post", "bar", "ball"]
    table = scene["table"]
    assert table.params["normal"] == (0.0, 0.0, 1.0) and table.params["offset"] == 0.25
    assert table.ignore == ("base_link",)
    crate = scene["crate"]
    assert np.allclose(crate.placement[:3, 3], [0.5, 0.0, 0.15])
    assert np.allclose(crate.placement[:3, 0], [0.0, 1.0, 0.0])
    assert crate.color == (1.0, 0.0, 0.0, 0.5)
    for obstacle in scene.obstacles:
        assert obstacle.geometry_object().name == obstacle.name
    with pytest.raises(KeyError, match="no obstacle 'chair'.*table, crate"):
        scene["chair"]


def test_a_mesh_obstacle_is_found_relative_to_the_scene_file(scene_file, tmp_path):
    (tmp_path / "block.stl").write_text(
        "solid b\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nendsolid b\n"
    )
    path = scene_file(
        '[[obstacles]]\nname = "block"\nshape = "mesh"\npath = "block.stl"\nscale = [2, 2, 2]\n'
    )
    (block,) = load_scene(path).obstacles
    assert block.params["path"] == tmp_path / "block.stl"
    assert block.geometry_object().geometry.num_vertices == 3


BAD = [
    ('[[obstacles]]\nname = "x"\nshape = "cone"\n', "x", "shape 'cone' is not one of box"),
    ('[[obstacles]]\nname = "x"\nshape = "box"\n', "x", "a box needs size"),
    ('[[obstacles]]\nname = "x"\nshape = "sphere"\nradius = -1\n', "x", "radius is a positive"),
    ('[[obstacles]]\nname = "x"\nshape = "sphere"\nradius = "big"\n', "x", "radius is a positive"),
    ('[[obstacles]]\nname = "x"\nshape = "box"\nsize = [1, 2]\n', "x", "size is a list of 3"),
    (
        '[[obstacles]]\nname = "x"\nshape = "halfspace"\nnormal = [0, 0, 0]\noffset = 0\n',
        "x",
        "normal is a non-zero vector",
    ),
    (
        '[[obstacles]]\nname = "x"\nshape = "halfspace"\nnormal = [0, 0, 1]\noffset = 0\n'
        "xyz = [0, 0, 1]\n",
        "x",
        "placed by normal and offset",
    ),
    ('[[obstacles]]\nname = "x"\nshape = "sphere"\nradius = 1\nsise = 2\n', "x", "unknown key"),
    ('[[obstacles]]\nname = "x"\nshape = "mesh"\npath = "nowhere.stl"\n', "x", "not found"),
    ('[[obstacles]]\nname = "x"\nshape = "sphere"\nradius = 1\nscale = [1, 1, 1]\n', "x", "meshes"),
    ('[[obstacles]]\nshape = "sphere"\nradius = 1\n', "obstacles[0]", "give it a name"),
    (
        '[[obstacles]]\nname = "x"\nshape = "sphere"\nradius = 1\nignore = "base"\n',
        "x",
        "ignore is a list of link names",
    ),
    (
        '[[obstacles]]\nname = "x"\nshape = "sphere"\nradius = 1\n'
        '[[obstacles]]\nname = "x"\nshape = "sphere"\nradius = 2\n',
        "x",
        "two obstacles share this name",
    ),
    ("padding = -1\n", "", "padding is a clearance"),
    ("obstacle = 1\n", "", "unknown key"),
    ("obstacles = 3\n", "", "write [[obstacles]]"),
    ("[[obstacles]\n", "", "not valid TOML"),
]


@pytest.mark.parametrize(("text", "name", "problem"), BAD)
def test_a_bad_scene_file_is_one_line_naming_file_obstacle_and_problem(
    scene_file, text, name, problem
):
    path = scene_file(text)
    with pytest.raises(SceneError) as error:
        load_scene(path)
    message = str(error.value)
    assert "\n" not in message
    assert message.startswith(f"scene {path}")
    assert problem in message
    if name:
        assert f"obstacle {name!r}" in message
        assert error.value.obstacle == name


def test_a_missing_scene_file_is_named(tmp_path):
    with pytest.raises(SceneError, match=r"nowhere\.toml: cannot read it"):
        load_scene(tmp_path / "nowhere.toml")
