"""A two-joint test robot whose collision shapes have distances in closed form."""

from __future__ import annotations

import textwrap

import pytest

from kinframe import Robot

#: A ball of radius 0.05 m on a slider along world x (-2..2 m), and on the ball a revolute
#: joint about world z carrying a 0.4 × 0.02 × 0.1 m paddle whose centre is 0.3 m out along x.
SLIDER_URDF = textwrap.dedent(
    """\
    <?xml version="1.0"?>
    <robot name="slider">
      <link name="base_link"/>
      <joint name="slide" type="prismatic">
        <parent link="base_link"/><child link="ball"/>
        <origin xyz="0 0 0.5"/><axis xyz="1 0 0"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/>
      </joint>
      <link name="ball">
        <collision><geometry><sphere radius="0.05"/></geometry></collision>
      </link>
      <joint name="turn" type="revolute">
        <parent link="ball"/><child link="paddle"/>
        <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
      </joint>
      <link name="paddle">
        <collision>
          <origin xyz="0.3 0 0"/>
          <geometry><box size="0.4 0.02 0.1"/></geometry>
        </collision>
      </link>
      <joint name="tip_joint" type="fixed">
        <parent link="paddle"/><child link="tip"/><origin xyz="0.5 0 0"/>
      </joint>
      <link name="tip"/>
    </robot>
    """
)


@pytest.fixture(scope="module")
def slider(tmp_path_factory) -> Robot:
    path = tmp_path_factory.mktemp("slider") / "slider.urdf"
    path.write_text(SLIDER_URDF)
    return Robot.from_urdf(path, default_frame="tip")


@pytest.fixture
def scene_file(tmp_path):
    """``scene_file(text)``: a scene TOML file with ``text``."""

    def write(text: str, name: str = "scene.toml"):
        path = tmp_path / name
        path.write_text(textwrap.dedent(text))
        return path

    return write
