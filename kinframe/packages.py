"""Finding a URDF's meshes: ``package://`` URIs, ROS package paths, and the visual geometry.

A URDF names its meshes as ``package://NAME/path/in/package``, ``file:///absolute/path``, a path
relative to the URDF's folder, or an absolute path. :func:`package_search_dirs` lists the folders
that may hold package ``NAME``, in the usual order:

1. the folders the user gives (``--package-dir DIR``, ``package_dirs=[...]``);
2. each entry of ``ROS_PACKAGE_PATH`` (ROS 1), then ``<prefix>/share`` for each entry of
   ``AMENT_PREFIX_PATH`` (ROS 2; Pinocchio searches both too);
3. the URDF's own folder and each of its ancestors, so that a URDF inside its package
   (``…/NAME/urdf/robot.urdf``) or next to it finds ``NAME``.

``package://NAME/rest`` is the first ``D/NAME/rest`` that exists over those folders ``D`` (as
Pinocchio searches its ``package_dirs``), or ``D/rest`` when ``D`` is itself the package: a
folder called ``NAME`` or whose ``package.xml`` declares ``<name>NAME</name>`` (a git checkout
``NAME-main/`` or a ``--package-dir`` that points at the package rather than its parent).

Meshes are read only from inside the folders the robot was loaded from (:func:`mesh_roots`):
the folders of step 1 and 2, the URDF's folder, the package that holds the URDF (the nearest
folder above it with a ``package.xml``), and for a ``package://NAME/…`` URI the package folder
it resolved to (``D/NAME``, or ``D``). The URDF's ancestors are searched for packages, but are
not themselves allowed. The check compares real paths (symlinks resolved), so
``package://NAME/../../x.obj``, ``../../x.obj``, an absolute path elsewhere or a symlink that
points out of those folders raises :class:`~kinframe.exceptions.MeshOutsideFoldersError`
instead of being read (and served to every viewer client); so does a Collada (``.dae``) mesh's
texture image outside them, which the viewer reads too.

:func:`load_visual_model` checks that every visual mesh resolves, then has Pinocchio build the
visual :class:`pinocchio.GeometryModel` from exactly those files; a mesh that cannot be found
(or loaded) raises :class:`~kinframe.exceptions.MeshNotFoundError` with a one-line message.
"""

from __future__ import annotations

import html
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from urllib.parse import unquote
from xml.parsers import expat

import pinocchio as pin

from kinframe.exceptions import MeshNotFoundError, MeshOutsideFoldersError, URDFError

__all__ = [
    "load_visual_model",
    "mesh_roots",
    "package_search_dirs",
    "resolve_mesh_uri",
    "visual_mesh_uris",
]

#: URI schemes resolved through the package search folders (Gazebo's ``model://`` as well,
#: which Pinocchio treats like ``package://``).
PACKAGE_SCHEMES = ("package", "model")

# A filename="…" or filename='…' attribute in the URDF text (the value as written, escaped).
_FILENAME_ATTRIBUTE = re.compile(r"""(\bfilename\s*=\s*)(?:"([^"]*)"|'([^']*)')""")


def package_search_dirs(
    urdf_path: str | Path | None, extra_dirs: Sequence[str | Path] = ()
) -> list[Path]:
    """The folders searched for ``package://NAME/…`` meshes, in order, without duplicates.

    Args:
        urdf_path: the URDF file (its folder and that folder's ancestors come last); ``None``
            for none.
        extra_dirs: folders given by the user, searched first.

    Returns:
        Absolute folders: ``extra_dirs``, ``ROS_PACKAGE_PATH``'s entries, ``AMENT_PREFIX_PATH``'s
        entries with ``/share``, then the URDF's folder and its ancestors up to the root.
    """
    candidates = _given_dirs(extra_dirs)
    if urdf_path is not None:
        folder = Path(os.path.abspath(urdf_path)).parent
        candidates += [folder, *folder.parents]
    return _unique_absolute(candidates)


def mesh_roots(urdf_path: str | Path, extra_dirs: Sequence[str | Path] = ()) -> list[Path]:
    """The folders a URDF's meshes may be read from (besides the packages its URIs name).

    Args:
        urdf_path: the URDF file.
        extra_dirs: folders given by the user (``--package-dir``).

    Returns:
        Absolute folders: ``extra_dirs``, ``ROS_PACKAGE_PATH``'s entries, ``AMENT_PREFIX_PATH``'s
        entries with ``/share``, the URDF's folder, and the package holding the URDF (the
        nearest folder at or above it with a ``package.xml``), if any. A ``package://NAME/…``
        URI may also read inside the package folder it resolves to.
    """
    folder = Path(os.path.abspath(urdf_path)).parent
    package = next((d for d in (folder, *folder.parents) if (d / "package.xml").is_file()), None)
    return _unique_absolute([*_given_dirs(extra_dirs), folder, *([package] if package else [])])


def resolve_mesh_uri(
    uri: str,
    urdf_path: str | Path,
    search_dirs: Sequence[str | Path],
    *,
    allowed: Sequence[str | Path] | None = None,
) -> Path:
    """The mesh file a URDF's ``filename`` refers to, if it lies inside the allowed folders.

    Args:
        uri: ``package://NAME/rest`` (or ``model://``), ``file:///abs/path``, a path relative
            to the URDF's folder, or an absolute path.
        urdf_path: the URDF file that names the mesh.
        search_dirs: the package folders, as from :func:`package_search_dirs`; a relative path
            not next to the URDF is looked for in them too (as Pinocchio does).
        allowed: the folders the mesh may be read from, as from :func:`mesh_roots`; ``None``:
            ``search_dirs`` except the URDF's folder's ancestors, plus the URDF's folder and
            its package. A ``package://`` URI may also read inside the package it resolves to.

    Returns:
        The real path (symlinks resolved) of an existing file inside the allowed folders.

    Raises:
        MeshOutsideFoldersError: the file lies outside the allowed folders (compared as real
            paths); the message names the URI and the allowed folders.
        MeshNotFoundError: no such file, naming the URI, the URDF and the folders searched.
    """
    return _resolve(uri, urdf_path, search_dirs, allowed)[0]


def _resolve(
    uri: str,
    urdf_path: str | Path,
    search_dirs: Sequence[str | Path],
    allowed: Sequence[str | Path] | None,
) -> tuple[Path, list[Path]]:
    """:func:`resolve_mesh_uri`, and the folders that file may read from (its textures)."""
    if allowed is None:
        allowed = _default_roots(urdf_path, search_dirs)
    roots = [Path(os.path.abspath(a)) for a in allowed]
    text = uri.strip()
    urdf_folder = Path(os.path.abspath(urdf_path)).parent
    dirs = [Path(d) for d in search_dirs]
    scheme, separator, rest = text.partition("://")
    if not separator:
        path = _plain_path(text, uri, urdf_path, [urdf_folder, *dirs])
    elif scheme == "file":
        # file:///abs/path → /abs/path; a relative file:// path is read from the URDF's folder.
        path = Path(unquote(rest))
        path = _existing(path if path.is_absolute() else urdf_folder / path, uri, urdf_path)
    elif scheme in PACKAGE_SCHEMES:
        package, path = _package_file(uri, scheme, rest, urdf_path, dirs)
        roots = [*roots, package]
    else:
        raise MeshNotFoundError(
            uri,
            str(urdf_path),
            detail=f"the {scheme}:// scheme is not supported (use package://, file:// or a path)",
        )
    return _inside(path, uri, urdf_path, roots), roots


def _plain_path(text: str, uri: str, urdf_path: str | Path, folders: list[Path]) -> Path:
    """An absolute path, or a relative one found first in ``folders`` (the URDF's, then the
    package search folders, as Pinocchio looks)."""
    path = Path(text)
    if path.is_absolute():
        return _existing(path, uri, urdf_path)
    for folder in folders:
        if (folder / path).is_file():
            return folder / path
    raise MeshNotFoundError(uri, str(urdf_path), folders, f"no file {text}")


def _package_file(
    uri: str, scheme: str, rest: str, urdf_path: str | Path, dirs: list[Path]
) -> tuple[Path, Path]:
    """(package folder, file) of ``uri``, ``SCHEME://REST`` with a package scheme
    (``package://NAME/PATH`` or ``model://``)."""
    name, _, inner = rest.partition("/")
    if not name or not inner or name in (".", ".."):
        # "package://../x" would make the package folder D/.. an ancestor of D.
        raise MeshNotFoundError(
            uri, str(urdf_path), detail=f"a {scheme}:// URI must read {scheme}://NAME/PATH"
        )
    for folder in dirs:
        # The first existing file is the mesh (as Pinocchio's search goes): if it lies outside
        # its package and the allowed folders it is refused, not skipped for a later one.
        pairs = ((folder / name, folder / name / inner), (folder, folder / inner))
        for package, candidate in pairs:
            if package == folder and not _is_package(folder, name):
                continue
            if candidate.is_file():
                return package, candidate
    raise MeshNotFoundError(
        uri, str(urdf_path), dirs, f"no package folder {name!r} holding {inner}"
    )


def visual_mesh_uris(urdf_path: str | Path) -> list[str]:
    """The ``filename`` of every ``<link><visual><geometry><mesh>``, in order, once each.

    The URDF is read without XML namespace processing, so attributes such as ``drake:…`` or
    ``gazebo:…`` (declared or not) are simply ignored, as Pinocchio ignores them.

    Raises:
        URDFError: the file cannot be read or is not well-formed XML.
    """
    return list(dict.fromkeys(_meshes(_read(Path(urdf_path)), str(urdf_path), "visual")))


def load_visual_model(
    model: pin.Model, urdf_path: str | Path, extra_dirs: Sequence[str | Path] = ()
) -> pin.GeometryModel:
    """Pinocchio's visual geometry of ``model`` (:func:`load_geometry_model`)."""
    return load_geometry_model(model, urdf_path, extra_dirs, pin.GeometryType.VISUAL)


def load_geometry_model(
    model: pin.Model,
    urdf_path: str | Path,
    extra_dirs: Sequence[str | Path] = (),
    kind: pin.GeometryType = pin.GeometryType.VISUAL,
) -> pin.GeometryModel:
    """Pinocchio's visual or collision geometry (``kind``) of ``model``, from its URDF, with
    every mesh found first.

    Each visual mesh URI is resolved with :func:`resolve_mesh_uri` over
    :func:`package_search_dirs` ``(urdf_path, extra_dirs)``; Pinocchio then builds the geometry
    from the URDF with those resolved files (so what was checked is what is loaded) and the same
    folders as ``package_dirs``.

    Args:
        model: the kinematic model built from the same URDF (possibly reduced by locked joints).
        urdf_path: the URDF file.
        extra_dirs: folders given by the user (``--package-dir``), searched first.
        kind: ``pin.GeometryType.VISUAL`` (``<visual>``) or ``COLLISION`` (``<collision>``).

    Raises:
        MeshNotFoundError: a mesh cannot be found (the message names the first one, the folders
            searched and how many others are missing) or Pinocchio cannot load it.
        URDFError: the URDF cannot be read or is not well-formed XML.
    """
    path = Path(urdf_path)
    data = _read(path)
    dirs = package_search_dirs(path, extra_dirs)
    roots = mesh_roots(path, extra_dirs)
    resolved: dict[str, Path] = {}
    missing: list[MeshNotFoundError] = []
    tag = "collision" if kind == pin.GeometryType.COLLISION else "visual"
    for uri in dict.fromkeys(_meshes(data, str(path), tag)):
        try:
            resolved[uri], mesh_folders = _resolve(uri, path, dirs, roots)
        except MeshOutsideFoldersError:
            raise  # a refusal, not a missing file: nothing is read
        except MeshNotFoundError as exc:
            missing.append(exc)
            continue
        if resolved[uri].suffix.lower() == ".dae":
            # The viewer also reads (and sends) the images a Collada file names as textures.
            for texture in _dae_textures(resolved[uri]):
                _inside(texture, f"{uri} (texture {texture})", path, mesh_folders)
    if missing:
        first = missing[0]
        raise MeshNotFoundError(
            first.uri, first.urdf, first.searched, first.detail, others=len(missing) - 1
        )
    text = _with_resolved_meshes(data.decode("utf-8", errors="replace"), resolved)
    try:
        return pin.buildGeomFromUrdfString(model, text, kind, package_dirs=[str(d) for d in dirs])
    except (ValueError, RuntimeError) as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        # coal prefixes the source file and function, and adds a generic hint: keep the reason.
        message = message.rpartition(" message: ")[2].partition(" Hint:")[0].strip()
        uri = next((u for u, p in resolved.items() if str(p) in message), "")
        raise MeshNotFoundError(
            uri or f"({tag} geometry)", str(path), detail=f"Pinocchio cannot load it: {message}"
        ) from None


# -- helpers -------------------------------------------------------------------------------------
def _env_paths(variable: str) -> list[str]:
    return [entry for entry in os.environ.get(variable, "").split(os.pathsep) if entry]


def _given_dirs(extra_dirs: Sequence[str | Path]) -> list[Path]:
    """The user's folders, then ``ROS_PACKAGE_PATH``'s, then ``AMENT_PREFIX_PATH``'s shares."""
    dirs = [Path(d).expanduser() for d in extra_dirs]
    dirs += [Path(p) for p in _env_paths("ROS_PACKAGE_PATH")]
    dirs += [Path(p) / "share" for p in _env_paths("AMENT_PREFIX_PATH")]
    return dirs


def _unique_absolute(folders: Sequence[Path]) -> list[Path]:
    seen: set[Path] = set()
    unique = []
    for folder in folders:
        absolute = Path(os.path.abspath(folder))
        if absolute not in seen:
            seen.add(absolute)
            unique.append(absolute)
    return unique


def _default_roots(urdf_path: str | Path, search_dirs: Sequence[str | Path]) -> list[Path]:
    """``search_dirs`` less the URDF's folder's ancestors, plus the URDF's folder and package."""
    folder = Path(os.path.abspath(urdf_path)).parent
    ancestors = {folder, *folder.parents}
    given = [d for d in _unique_absolute([Path(d) for d in search_dirs]) if d not in ancestors]
    return _unique_absolute([*given, *mesh_roots(urdf_path)])


def _inside(path: Path, uri: str, urdf_path: str | Path, roots: Sequence[Path]) -> Path:
    """The real path of ``path`` if it lies inside one of ``roots`` (real paths too)."""
    real = Path(os.path.realpath(path))
    for root in roots:
        if real.is_relative_to(os.path.realpath(root)):
            return real
    raise MeshOutsideFoldersError(uri, str(urdf_path), str(real), [str(r) for r in roots])


def _dae_textures(dae: Path) -> list[Path]:
    """The image files a Collada file's ``library_images`` names, as Pinocchio's viewer opens
    them (relative to the file's folder); ``[]`` if it names none or cannot be parsed."""
    try:
        with dae.open("rb") as f:
            if b"library_images" not in f.read():
                return []  # the common case: no need to parse a large mesh
        texts: list[str] = []
        depth, inside = 0, False
        for event, element in ET.iterparse(dae, events=("start", "end")):
            local = element.tag.rpartition("}")[2]
            if event == "start":
                depth += 1
                inside = inside or (depth == 2 and local == "library_images")
                continue
            depth -= 1
            if inside and "init_from" in local and element.text:
                texts.append(element.text)
            if depth == 1 and local == "library_images":
                inside = False
            if depth == 1:
                element.clear()
    except (ET.ParseError, OSError):
        return []  # Pinocchio cannot read it either (and then reads no texture)
    paths = []
    for text in texts:
        for candidate in dict.fromkeys((text, text.strip())):
            image = Path(candidate)
            paths.append(image if image.is_absolute() else dae.parent / image)
    return paths


def _existing(path: Path, uri: str, urdf_path: str | Path) -> Path:
    if path.is_file():
        return Path(os.path.abspath(path))
    raise MeshNotFoundError(uri, str(urdf_path), detail=f"no file {path}")


def _is_package(folder: Path, name: str) -> bool:
    """True if ``folder`` is ROS package ``name``: so named, or so declared by its package.xml."""
    if folder.name == name:
        return True
    manifest = folder / "package.xml"
    if not manifest.is_file():
        return False
    try:
        declared = ET.parse(manifest).getroot().findtext("name")
    except (ET.ParseError, OSError):
        return False  # not a readable manifest: not a package we can name
    return declared is not None and declared.strip() == name


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise URDFError(str(path), exc.strerror or str(exc)) from None


def _meshes(data: bytes, where: str, kind: str) -> list[str]:
    """Mesh filenames under ``robot/link/<kind>/geometry/mesh`` (``kind``: ``visual`` or
    ``collision``), with repeats, in file order.

    expat without a namespace separator reads ``drake:foo`` as a plain attribute name, so
    undeclared prefixes, which ElementTree refuses, parse fine.
    """
    parser = expat.ParserCreate()
    stack: list[str] = []
    found: list[str] = []

    def start(tag: str, attributes: dict[str, str]) -> None:
        stack.append(tag)
        if stack[-4:] == ["link", kind, "geometry", "mesh"] and "filename" in attributes:
            found.append(attributes["filename"])

    def end(tag: str) -> None:
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise URDFError(where, f"not well-formed XML ({exc})") from None
    return found


def _with_resolved_meshes(text: str, resolved: dict[str, Path]) -> str:
    """The URDF text with each resolved mesh URI replaced by its absolute file path."""

    def replace(match: re.Match) -> str:
        raw = match.group(2) if match.group(2) is not None else match.group(3)
        path = resolved.get(html.unescape(raw))
        if path is None:
            return match.group(0)
        escaped = html.escape(str(path), quote=True)
        return f'{match.group(1)}"{escaped}"'

    return _FILENAME_ATTRIBUTE.sub(replace, text)
