"""URDF → Pinocchio model: parsing with errors that name the file and the problem.

:func:`build_model` checks what urdfdom accepts silently but makes a wrong model (a zero joint
axis, a missing ``<robot>`` root or links) and what would exhaust the machine (the size limits of
:data:`URDF_LIMITS`, each raised by an environment variable), then lets Pinocchio build the
model with mimic joints followed and, optionally, a floating base.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path

import pinocchio as pin

from kinframe.exceptions import ConfigurationError, URDFError

__all__ = ["URDF_LIMITS", "build_model", "urdf_limit"]


def build_model(
    path: Path, *, floating_base: bool = False, notes: list[str] | None = None
) -> pin.Model:
    """Parse and build a URDF with errors that name the file and the problem.

    Mimic joints are built as Pinocchio mimic joints (they follow their leader); with
    ``floating_base`` a free-flyer joint carries the root link. What the model cannot honour
    (mimic joints Pinocchio cannot build) is appended to ``notes``.
    """
    if path.is_dir():
        raise URDFError(str(path), "it is a directory, not a URDF file")
    if not path.is_file():
        raise URDFError(str(path), "no such file")
    _check_urdf_xml(path)
    root = (pin.JointModelFreeFlyer(),) if floating_base else ()
    with _captured_stderr() as messages:
        try:
            model, error = pin.buildModelFromUrdf(str(path), *root, mimic=True), ""
        except (ValueError, RuntimeError) as exc:
            model, error = None, str(exc).strip() or type(exc).__name__
        if model is None and "mimic" in error:
            # Pinocchio builds a mimic joint only after its leader in the tree; otherwise the
            # URDF still loads with the mimic joints as independent joints: say so.
            model = pin.buildModelFromUrdf(str(path), *root)
            if notes is not None:
                notes.append(
                    f"mimic joints are independent joints here: Pinocchio cannot build them "
                    f"({error})"
                )
    if model is None:
        # urdfdom explains the problem on the C stderr; Pinocchio's exception only says that
        # the file "does not contain a valid URDF model": name the real reason instead.
        reasons = [m for m in messages() if m and not m.startswith("at line")]
        raise URDFError(str(path), "; ".join(reasons[:3]) or error) from None
    inverted = [
        f"{name} [{lo:g}, {hi:g}]"
        for name, joint in zip(list(model.names)[1:], list(model.joints)[1:], strict=True)
        if joint.nq == 1
        for lo, hi in [
            (model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q])
        ]
        if lo > hi
    ]
    if inverted:
        raise URDFError(
            str(path), f"joint limits with lower > upper: {', '.join(inverted)}; swap them"
        )
    return model


_PREFIX = re.compile(r"[\s<]/?([A-Za-z_][\w.-]*):[A-Za-z_]")

#: Model size limits checked before Pinocchio builds a URDF, by the environment variable that
#: raises each: (default, what it counts, why). Measured: Pinocchio's data takes about 64·n³
#: bytes for n moving joints whatever the tree's shape (0.5 GB at 200, 1.7 GB at 300, 4 GB at
#: 400); its parser recurses once per joint of a chain and overflows an 8 MB stack between 3500
#: and 4000 deep; kinframe's own loading slows down past a few thousand links. The largest
#: robot of example-robot-data (tiago_dual: 101 moving joints, 130 links, 21 deep, 0.2 MB) is
#: far inside every limit.
URDF_LIMITS: dict[str, tuple[int, str, str]] = {
    "KINFRAME_MAX_URDF_BYTES": (10_000_000, "bytes", "the file is read whole"),
    "KINFRAME_MAX_JOINTS": (
        200,
        "moving joints",
        "Pinocchio's data grows with the cube of the joint count",
    ),
    "KINFRAME_MAX_LINKS": (2000, "links", "every link is a frame kinframe indexes"),
    "KINFRAME_MAX_DEPTH": (
        500,
        "joints in its longest chain",
        "Pinocchio's parser recurses once per joint of a chain",
    ),
}


def urdf_limit(setting: str) -> int:
    """The limit ``setting`` (a key of :data:`URDF_LIMITS`): the environment's value, else the
    default.

    Raises:
        ConfigurationError: the environment variable is not a positive whole number.
    """
    default = URDF_LIMITS[setting][0]
    text = os.environ.get(setting, "").strip()
    if not text:
        return default
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ConfigurationError(
            f"{setting}={text!r} is not a positive whole number; unset it for the default {default}"
        )
    return value


def _check_urdf_limit(path: Path, setting: str, count: int) -> None:
    """Refuse ``path`` when ``count`` exceeds the limit ``setting``, naming how to raise it."""
    limit = urdf_limit(setting)
    if count > limit:
        _, counted, why = URDF_LIMITS[setting]
        raise URDFError(
            str(path),
            f"{count} {counted}, more than the limit of {limit} ({setting}; {why}); set "
            f"{setting}={count} to load it anyway",
        )


def _chain_depth(root: ET.Element) -> int:
    """The number of joints on the longest path from a root link to a leaf (cycles cut)."""
    children: dict[str, list[str]] = {}
    has_parent: set[str] = set()
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue  # urdfdom names the malformed joint
        children.setdefault(parent.get("link", ""), []).append(child.get("link", ""))
        has_parent.add(child.get("link", ""))
    starts = [name for name in children if name not in has_parent] or list(children)[:1]
    deepest = 0
    seen: set[str] = set()
    stack = [(name, 0) for name in starts]  # iterative: a deep chain must not recurse here
    while stack:
        name, depth = stack.pop()
        if name in seen:
            continue
        seen.add(name)
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in children.get(name, ()))
    return deepest


def _check_urdf_xml(path: Path) -> None:
    """What urdfdom accepts silently but makes a wrong model: a missing ``<robot>`` root or
    links, and a moving joint whose axis is the zero vector (its rotation would be scaled).
    Models beyond :data:`URDF_LIMITS` are refused before they are read or built.

    Attributes in undeclared XML namespaces (Drake's ``drake:…``, Gazebo's) are legal for
    urdfdom, so they are declared here before parsing instead of being refused.
    """
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise URDFError(str(path), f"cannot read it ({exc.strerror})") from None
    _check_urdf_limit(path, "KINFRAME_MAX_URDF_BYTES", size)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise URDFError(str(path), f"cannot read it ({exc.strerror})") from None
    try:
        root = ET.fromstring(_declare_prefixes(text))
    except ET.ParseError as exc:
        raise URDFError(str(path), f"not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise URDFError(str(path), f"the root element is <{root.tag}>, expected <robot>")
    if not root.findall("link"):
        raise URDFError(str(path), "it defines no <link>")
    # Top-level joints only: a <transmission> names joints too.
    moving = sum(1 for joint in root.findall("joint") if joint.get("type") != "fixed")
    _check_urdf_limit(path, "KINFRAME_MAX_JOINTS", moving)
    _check_urdf_limit(path, "KINFRAME_MAX_LINKS", len(root.findall("link")))
    _check_urdf_limit(path, "KINFRAME_MAX_DEPTH", _chain_depth(root))
    _check_axes(path, root)


def _check_axes(path: Path, root: ET.Element) -> None:
    """Refuse a moving joint whose axis is not 3 numbers or is the zero vector."""
    for joint in root.iter("joint"):
        if joint.get("type") not in ("revolute", "continuous", "prismatic"):
            continue
        axis = joint.find("axis")
        if axis is None:
            continue  # URDF's default axis is (1, 0, 0)
        try:
            xyz = [float(v) for v in (axis.get("xyz") or "1 0 0").split()]
        except ValueError:
            raise URDFError(
                str(path),
                f"joint {joint.get('name')!r}: axis xyz={axis.get('xyz')!r} is not 3 numbers",
            ) from None
        if len(xyz) != 3 or sum(v * v for v in xyz) < 1e-12:
            raise URDFError(
                str(path),
                f"{joint.get('type')} joint {joint.get('name')!r} has axis xyz="
                f'{axis.get("xyz")!r}, not a direction; give a unit axis such as "0 0 1"',
            )


def _declare_prefixes(text: str) -> str:
    """``text`` with a namespace declaration for every XML prefix it uses undeclared."""
    used = set(_PREFIX.findall(text)) - {"xml", "xmlns"}
    missing = [p for p in sorted(used) if f"xmlns:{p}" not in text]
    if not missing:
        return text
    declarations = " ".join(f'xmlns:{p}="urn:kinframe:undeclared:{p}"' for p in missing)
    return re.sub(r"<robot\b", f"<robot {declarations}", text, count=1)


@contextlib.contextmanager
def _captured_stderr() -> Iterator[Callable[[], list[str]]]:
    """Capture what C++ code writes to file descriptor 2 (urdfdom's parse errors).

    Yields a function returning the captured lines once the block has ended.
    """
    lines: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no usable stderr: nothing to capture
        yield lambda: lines
        return
    with tempfile.TemporaryFile(mode="w+b") as sink:
        sys.stderr.flush()
        os.dup2(sink.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace")
            lines.extend(line.strip() for line in text.splitlines())
            lines[:] = [line.removeprefix("Error:").strip() for line in lines if line.strip()]
