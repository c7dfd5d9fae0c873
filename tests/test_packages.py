"""Finding a URDF's meshes: package:// URIs by the usual rules, and one-line errors when missing."""

import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from kinframe import KinframeError, Robot
from kinframe.exceptions import MeshNotFoundError, MeshOutsideFoldersError
from kinframe.packages import (
    load_visual_model,
    mesh_roots,
    package_search_dirs,
    resolve_mesh_uri,
    visual_mesh_uris,
)

ARM = """<?xml version="1.0"?>
<robot name="mesh_arm">
  <link name="base_link">
    <visual><origin xyz="0 0 0.05"/><geometry><mesh filename="{base}"/></geometry></visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="upper_arm"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="upper_arm">
    <visual{attributes}>
      <origin xyz="0.2 0 0"/>
      <geometry><mesh filename="{arm}" scale="2 1 1"/></geometry>
    </visual>
    <collision><geometry><mesh filename="package://not_loaded/collision.stl"/></geometry></collision>
  </link>
</robot>
"""


def write_triangle_obj(path: Path) -> Path:
    """A one-triangle Wavefront OBJ spanning x, y ∈ [0, 0.3] [m]."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("v 0 0 0\nv 0.3 0 0\nv 0 0.3 0\nf 1 2 3\n")
    return path


def write_arm(path: Path, base: str, arm: str, *, undeclared_prefix: bool = False) -> Path:
    """The two-link URDF above with the given mesh filenames for its two visuals."""
    path.parent.mkdir(parents=True, exist_ok=True)
    attributes = ' drake:accepting_renderer="vtk"' if undeclared_prefix else ""
    path.write_text(ARM.format(attributes=attributes, base=base, arm=arm), encoding="utf-8")
    return path


def mesh_extent(geom: pin.GeometryObject) -> np.ndarray:
    """Size of the loaded mesh's bounding box in its own frame [m] (the loader applies scale)."""
    geom.geometry.computeLocalAABB()
    return np.asarray(geom.geometry.aabb_local.max_) - np.asarray(geom.geometry.aabb_local.min_)


@pytest.fixture(autouse=True)
def no_ros_environment(monkeypatch):
    """Each test sets the ROS variables it needs; the machine's own never leak in."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


@pytest.fixture
def workspace(write_cube_stl, tmp_path):
    """ws/src/arm_description/{urdf/arm.urdf, meshes/base.stl (10 cm), meshes/arm.stl (4 cm)}."""
    package = tmp_path / "ws" / "src" / "arm_description"
    write_cube_stl(package / "meshes" / "base.stl", 0.05)
    write_cube_stl(package / "meshes" / "arm.stl", 0.02)
    urdf = write_arm(
        package / "urdf" / "arm.urdf",
        "package://arm_description/meshes/base.stl",
        "package://arm_description/meshes/arm.stl",
    )
    return package, urdf


def build(urdf: Path, extra_dirs=()) -> pin.GeometryModel:
    return load_visual_model(pin.buildModelFromUrdf(str(urdf)), urdf, extra_dirs)


def test_search_folders_are_user_then_ros_then_the_urdf_and_its_ancestors(tmp_path, monkeypatch):
    urdf = tmp_path / "a" / "b" / "robot.urdf"
    ros1, ros2, ament = tmp_path / "ros1", tmp_path / "ros2", tmp_path / "install"
    monkeypatch.setenv("ROS_PACKAGE_PATH", os.pathsep.join([str(ros1), "", str(ros2)]))
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(ament))
    dirs = package_search_dirs(urdf, [tmp_path / "mine", tmp_path / "a"])
    expected = [tmp_path / "mine", tmp_path / "a", ros1, ros2, ament / "share"]
    assert dirs[:5] == expected
    # Then the URDF's folder and every ancestor, each once (tmp_path/a came first already).
    ancestors = [tmp_path / "a" / "b", *(tmp_path / "a" / "b").parents]
    assert dirs[5:] == [d for d in ancestors if d != tmp_path / "a"]
    assert len(set(dirs)) == len(dirs)


def test_a_urdf_inside_its_package_finds_its_meshes(workspace):
    package, urdf = workspace
    geometry = build(urdf)
    assert geometry.ngeoms == 2
    base, arm = geometry.geometryObjects
    assert Path(base.meshPath) == package / "meshes" / "base.stl"
    assert Path(arm.meshPath) == package / "meshes" / "arm.stl"
    # The meshes Pinocchio loaded are those files, placed and scaled as the URDF says.
    np.testing.assert_allclose(mesh_extent(base), [0.1, 0.1, 0.1], atol=1e-7)
    np.testing.assert_allclose(mesh_extent(arm), [0.08, 0.04, 0.04], atol=1e-7)  # scale 2 1 1
    np.testing.assert_allclose(arm.meshScale, [2, 1, 1])
    np.testing.assert_allclose(base.placement.translation, [0, 0, 0.05])
    np.testing.assert_allclose(arm.placement.translation, [0.2, 0, 0])


def test_ros_package_path_finds_a_package_elsewhere(workspace, tmp_path, monkeypatch):
    package, urdf = workspace
    moved = write_arm(tmp_path / "elsewhere" / "arm.urdf", *visual_mesh_uris(urdf))
    with pytest.raises(MeshNotFoundError):
        build(moved)
    monkeypatch.setenv(
        "ROS_PACKAGE_PATH", os.pathsep.join([str(tmp_path / "nope"), str(package.parent)])
    )
    assert [Path(g.meshPath) for g in build(moved).geometryObjects] == [
        package / "meshes" / "base.stl",
        package / "meshes" / "arm.stl",
    ]


def test_user_folders_come_before_ros_package_path(
    write_cube_stl, workspace, tmp_path, monkeypatch
):
    package, urdf = workspace
    other = tmp_path / "overlay" / "arm_description"
    write_cube_stl(other / "meshes" / "base.stl", 0.25)
    write_cube_stl(other / "meshes" / "arm.stl", 0.25)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(package.parent))
    assert mesh_extent(build(urdf).geometryObjects[0])[0] == pytest.approx(0.1)
    overlaid = build(urdf, [other.parent]).geometryObjects[0]
    assert Path(overlaid.meshPath) == other / "meshes" / "base.stl"
    assert mesh_extent(overlaid)[0] == pytest.approx(0.5)


def test_a_package_dir_may_be_the_package_itself_or_a_checkout_with_package_xml(
    write_cube_stl, tmp_path
):
    urdf = write_arm(
        tmp_path / "robots" / "arm.urdf",
        "package://arm_description/meshes/base.stl",
        "package://arm_description/meshes/arm.stl",
    )
    named = tmp_path / "pkgs" / "arm_description"
    checkout = tmp_path / "arm_description-main"
    for folder in (named, checkout):
        write_cube_stl(folder / "meshes" / "base.stl", 0.05)
        write_cube_stl(folder / "meshes" / "arm.stl", 0.05)
    (checkout / "package.xml").write_text(
        '<?xml version="1.0"?>\n<package format="3">\n  <name>arm_description</name>\n'
        "  <version>1.0.0</version>\n</package>\n"
    )
    for folder in (named, checkout):
        paths = [Path(g.meshPath) for g in build(urdf, [folder]).geometryObjects]
        assert paths == [folder / "meshes" / "base.stl", folder / "meshes" / "arm.stl"]


def test_relative_paths_and_file_uris(write_cube_stl, tmp_path):
    obj = write_triangle_obj(tmp_path / "robot" / "meshes" / "tri.obj")
    stl = write_cube_stl(tmp_path / "shared" / "cube.stl", 0.05)
    urdf = write_arm(tmp_path / "robot" / "arm.urdf", "meshes/tri.obj", f"file://{stl}")
    # The absolute file:// mesh is outside the URDF's folder: readable once its folder is given.
    base, arm = build(urdf, [tmp_path / "shared"]).geometryObjects
    assert (Path(base.meshPath), Path(arm.meshPath)) == (obj, stl)
    np.testing.assert_allclose(mesh_extent(base)[:2], [0.3, 0.3], atol=1e-7)
    # An absolute path, a relative file:// path, and a relative path found in a package folder.
    assert resolve_mesh_uri(str(stl), urdf, [tmp_path / "shared"]) == stl
    assert resolve_mesh_uri("file://meshes/tri.obj", urdf, []) == obj
    assert resolve_mesh_uri("cube.stl", urdf, [tmp_path / "shared"]) == stl


def test_a_missing_mesh_is_one_line_naming_uri_urdf_folders_and_the_options(workspace):
    package, urdf = workspace
    (package / "meshes" / "base.stl").unlink()
    (package / "meshes" / "arm.stl").unlink()
    with pytest.raises(MeshNotFoundError) as caught:
        build(urdf)
    error = caught.value
    message = str(error)
    assert isinstance(error, KinframeError) and "\n" not in message
    assert error.uri == "package://arm_description/meshes/base.stl"
    assert f"mesh 'package://arm_description/meshes/base.stl' of {urdf}" in message
    assert "no package folder 'arm_description' holding meshes/base.stl" in message
    assert str(package.parent) in error.searched and f"{package.parent}, " in message
    assert "(and 1 other mesh(es) missing)" in message
    assert "--package-dir DIR" in message and "--no-visuals" in message


def test_missing_files_of_every_kind_say_what_was_looked_for(tmp_path):
    urdf = tmp_path / "r.urdf"
    cases = {
        "meshes/none.stl": "no file meshes/none.stl in",
        f"{tmp_path}/none.stl": f"no file {tmp_path}/none.stl;",
        "file:///nowhere/none.stl": "no file /nowhere/none.stl;",
        "http://example.com/a.stl": "the http:// scheme is not supported",
        "package://only_a_name": "a package:// URI must read package://NAME/PATH",
    }
    for uri, expected in cases.items():
        with pytest.raises(MeshNotFoundError, match="--no-visuals") as caught:
            resolve_mesh_uri(uri, urdf, [tmp_path])
        assert expected in str(caught.value), uri


def test_undeclared_namespace_prefixes_do_not_stop_the_mesh_check(workspace):
    package, _ = workspace
    urdf = write_arm(
        package / "urdf" / "drake.urdf",
        "package://arm_description/meshes/base.stl",
        "package://arm_description/meshes/arm.stl",
        undeclared_prefix=True,
    )
    assert "drake:accepting_renderer" in urdf.read_text()
    assert visual_mesh_uris(urdf) == [
        "package://arm_description/meshes/base.stl",
        "package://arm_description/meshes/arm.stl",
    ]
    assert build(urdf).ngeoms == 2


def test_a_mesh_pinocchio_cannot_read_is_one_line_too(workspace):
    package, urdf = workspace
    (package / "meshes" / "arm.stl").write_text("solid nothing\nendsolid nothing\n")
    with pytest.raises(MeshNotFoundError) as caught:
        build(urdf)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith("mesh 'package://arm_description/meshes/arm.stl' of ")
    assert "Pinocchio cannot load it: Could not load resource" in message
    assert "From file:" not in message and "--no-visuals" in message


def test_robot_visual_model_uses_the_package_dirs(workspace, tmp_path):
    package, urdf = workspace
    moved = write_arm(tmp_path / "elsewhere" / "arm.urdf", *visual_mesh_uris(urdf))
    with pytest.raises(MeshNotFoundError, match="--package-dir"):
        Robot.from_urdf(moved).visual_model  # noqa: B018 - loading is the point
    robot = Robot.from_urdf(moved, package_dirs=[package.parent])
    assert [Path(g.meshPath) for g in robot.visual_model.geometryObjects] == [
        package / "meshes" / "base.stl",
        package / "meshes" / "arm.stl",
    ]


def test_upkie_description_from_pypi_finds_its_package_meshes():
    upkie = pytest.importorskip("upkie_description")
    urdf = Path(upkie.URDF_PATH)
    uris = visual_mesh_uris(urdf)
    assert uris and all(u.startswith("package://upkie_description/") for u in uris)
    geometry = build(urdf)
    assert geometry.ngeoms == urdf.read_text().count("<visual")  # meshes, boxes and cylinders
    package = Path(upkie.PATH)
    meshes = {Path(g.meshPath) for g in geometry.geometryObjects if g.meshPath.endswith(".stl")}
    assert meshes == {package / u.removeprefix("package://upkie_description/") for u in uris}


# -- meshes are read only from inside the folders the robot was loaded from ----------------------
@pytest.fixture
def secret(tmp_path):
    """tmp/secret.obj next to the workspace: a file no mesh URI of the arm may reach."""
    return write_triangle_obj(tmp_path / "secret.obj")


def assert_refused(caught, uri: str, secret: Path, allowed: list[Path]) -> None:
    error = caught.value
    message = str(error)
    assert isinstance(error, MeshNotFoundError) and "\n" not in message
    assert error.uri == uri and error.path == str(secret.resolve())
    assert message.startswith(f"mesh {uri!r} of ") and " refused: it resolves to " in message
    for folder in allowed:
        assert str(folder) in error.allowed and str(folder) in message
    assert "--package-dir DIR" in message


@pytest.mark.parametrize(
    "uri",
    [
        "package://arm_description/../../../secret.obj",
        "package://arm_description/meshes/../../../../secret.obj",
        "../../../../secret.obj",
        "file://../../../../secret.obj",
        "{secret}",
        "file://{secret}",
    ],
)
def test_a_mesh_path_that_climbs_out_of_the_package_is_refused(workspace, secret, uri):
    package, _ = workspace
    uri = uri.format(secret=secret)
    base = "package://arm_description/meshes/base.stl"
    moved = write_arm(package / "urdf" / "bad.urdf", base, uri)
    with pytest.raises(MeshOutsideFoldersError) as caught:
        build(moved)
    # The URDF's folder, and the package found for package:// URIs, are what is allowed.
    allowed = [package / "urdf"] + ([package] if uri.startswith("package://") else [])
    assert_refused(caught, uri, secret, allowed)
    # resolve_mesh_uri applies the same rule over package_search_dirs (which holds / itself).
    with pytest.raises(MeshOutsideFoldersError):
        resolve_mesh_uri(uri, moved, package_search_dirs(moved))


def test_a_symlink_out_of_the_package_is_refused(write_cube_stl, workspace, secret):
    package, urdf = workspace
    (package / "meshes" / "arm.stl").unlink()
    (package / "meshes" / "arm.stl").symlink_to(secret)
    with pytest.raises(MeshOutsideFoldersError) as caught:
        build(urdf)
    assert_refused(caught, "package://arm_description/meshes/arm.stl", secret, [package])
    # A symlinked folder too: the real paths are compared.
    (package / "meshes" / "arm.stl").unlink()
    (secret.parent / "outside").mkdir()
    write_cube_stl(secret.parent / "outside" / "arm.stl", 0.02)
    (package / "linked").symlink_to(secret.parent / "outside")
    linked = write_arm(
        package / "urdf" / "linked.urdf",
        "package://arm_description/meshes/base.stl",
        "package://arm_description/linked/arm.stl",
    )
    with pytest.raises(MeshOutsideFoldersError, match="outside/arm.stl, outside the folders"):
        build(linked)
    # Giving that folder allows it.
    assert build(linked, [secret.parent / "outside"]).ngeoms == 2


def test_package_name_dot_dot_is_not_a_package(workspace, secret):
    package, _ = workspace
    urdf = write_arm(package / "urdf" / "dots.urdf", "package://../secret.obj", "package://./x")
    with pytest.raises(MeshNotFoundError, match="must read package://NAME/PATH"):
        build(urdf)


def test_meshes_inside_the_allowed_folders_still_load(write_cube_stl, workspace, tmp_path):
    package, _ = workspace
    (package / "package.xml").write_text("<package><name>arm_description</name></package>")
    # ../meshes from urdf/ stays inside the URDF's package (the folder with package.xml);
    # package:// into another package of the workspace resolves through the ancestors.
    other = tmp_path / "ws" / "src" / "other_description"
    write_cube_stl(other / "meshes" / "arm.stl", 0.03)
    mixed = write_arm(
        package / "urdf" / "mixed.urdf",
        "../meshes/base.stl",
        "package://other_description/meshes/arm.stl",
    )
    assert mesh_roots(mixed) == [package / "urdf", package]
    base, arm = build(mixed).geometryObjects
    assert Path(base.meshPath) == package / "meshes" / "base.stl"
    assert Path(arm.meshPath) == other / "meshes" / "arm.stl"
    np.testing.assert_allclose(mesh_extent(arm), [0.12, 0.06, 0.06], atol=1e-7)  # scale 2 1 1
    # A package folder that is itself a symlink (a workspace linking a checkout) is the package.
    checkout = tmp_path / "checkouts" / "linked_description"
    write_cube_stl(checkout / "meshes" / "base.stl", 0.05)
    (tmp_path / "ws" / "src" / "linked_description").symlink_to(checkout)
    linked = write_arm(
        package / "urdf" / "linked.urdf",
        "package://linked_description/meshes/base.stl",
        "package://arm_description/meshes/arm.stl",
    )
    assert Path(build(linked).geometryObjects[0].meshPath) == checkout / "meshes" / "base.stl"
    # Without a package.xml the URDF's folder alone is allowed: ../meshes is refused.
    (package / "package.xml").unlink()
    with pytest.raises(MeshOutsideFoldersError):
        build(mixed)


def test_ros_package_path_entries_are_allowed_folders(
    write_cube_stl, workspace, tmp_path, monkeypatch, secret
):
    package, urdf = workspace
    moved = write_arm(tmp_path / "elsewhere" / "arm.urdf", *visual_mesh_uris(urdf))
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(package.parent))
    assert package.parent in mesh_roots(moved)
    assert build(moved).ngeoms == 2
    # Inside a search root but out of the package: still inside the root, so allowed.
    write_cube_stl(package.parent / "common" / "arm.stl", 0.02)
    across = write_arm(
        tmp_path / "elsewhere" / "across.urdf",
        "package://arm_description/meshes/base.stl",
        "package://arm_description/../common/arm.stl",
    )
    assert build(across).ngeoms == 2
    # One level further up leaves the root.
    up = write_arm(
        tmp_path / "elsewhere" / "up.urdf",
        "package://arm_description/meshes/base.stl",
        "package://arm_description/../../../secret.obj",
    )
    with pytest.raises(MeshOutsideFoldersError, match=f"resolves to {secret.resolve()}, "):
        build(up)


DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_images><image id="skin"><init_from>{image}</init_from></image></library_images>
  <library_geometries/>
</COLLADA>
"""


def test_a_collada_texture_outside_the_package_is_refused(workspace, secret):
    package, _ = workspace
    (secret.parent / "secret.png").write_bytes(b"\x89PNG not really")
    (package / "meshes" / "skin.png").write_bytes(b"\x89PNG not really")
    (package / "meshes" / "bad.dae").write_text(DAE.format(image="../../../../secret.png"))
    bad = write_arm(
        package / "urdf" / "dae.urdf",
        "package://arm_description/meshes/base.stl",
        "package://arm_description/meshes/bad.dae",
    )
    with pytest.raises(MeshOutsideFoldersError) as caught:
        build(bad)
    assert caught.value.path == str((secret.parent / "secret.png").resolve())
    assert "(texture " in str(caught.value) and str(package) in caught.value.allowed
    # The viewer reads textures relative to the .dae: one next to it is fine.
    from kinframe.packages import _dae_textures

    (package / "meshes" / "good.dae").write_text(DAE.format(image="skin.png"))
    assert _dae_textures(package / "meshes" / "good.dae") == [package / "meshes" / "skin.png"]
