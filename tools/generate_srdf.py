"""Write urdf/<robot>.srdf: the link pairs of each bundled robot that need no collision check.

Run by hand after changing a bundled URDF's <collision> geometry:

    python tools/generate_srdf.py [--samples 50000] [--clearance 0.01] [--only rhino_xr ...]

Each link pair that carries collision geometry gets one reason, in this order (MoveIt setup
assistant's rules and names):

- ``Adjacent``: the links are on one Pinocchio body (fixed joints merge them) or on two bodies
  joined by one joint. They touch at the joint by construction.
- ``Default``: in collision at the neutral configuration (``pin.neutral``). A pair that touches
  there is in contact by design; the SRDF says why in a comment.
- ``Never``: at least ``--clearance`` apart (default 1 cm) at every one of ``--samples``
  configurations drawn uniformly within the joint limits (seed 0, so the files are
  reproducible). MoveIt asks for no collision only; the clearance keeps pairs that came close
  in the samples, which a denser sampling could find touching, and a checker's padding up to
  the clearance still means something for the pairs this rule disables.
- ``User``: a layered planar chain (``LAYERED``). A real planar arm stacks its links at
  different heights, so each link passes over the links before it; the chapter's full-circle
  ranges and its workspaces (the 2R reaching its origin at theta2 = +-pi) assume it. The
  visuals, and the collision shapes that enclose them, are drawn in one plane, so sampling
  would call those pairs colliding.

Every other pair stays checked. The script prints the number of pairs checked per robot.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np
import pinocchio as pin

from kinframe.registry import BUNDLED

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
ROBOTS = tuple(BUNDLED)  # every bundled robot (kinframe.registry)
#: Links of layered planar chains: any of them and a link further out pass each other.
LAYERED = {
    "planar_2r": {"base_link", "link1", "link2"},
    "planar_3r": {"base_link", "link1", "link2", "link3"},
    "one_dof": {"base_link", "link1"},
    "two_dof": {"base_link", "link1", "link2"},
    # The arm that carries the finger. The finger curls into its own palm (arm_link3): checked.
    "finger_on_arm": {"base_link", "arm_link1", "arm_link2"},
}
#: Why a Default pair touches at q = neutral (written into the SRDF).
DEFAULT_WHY = {
    ("forearm", "hand_link"): (
        "The hand's roll cylinder starts inside the end of the forearm, around the 9.5 mm",
        "wrist link (so do the visuals): in contact at every configuration. The drawn forearm",
        "is a plain box up to the pitch axis, not the real wrist's yoke, so checking this pair",
        "would forbid most positive wrist_pitch. The hand folded back onto the forearm",
        "(wrist_pitch about +1.4 .. +1.85) is still caught by forearm / gripper_jaw and",
        "forearm / tool.",
    ),
}

#: A comment above each block of the SRDF.
BLOCK_WHY = {
    "Adjacent": "one body, or two bodies joined by one joint",
    "Never": "never closer than the clearance at any sample",
    "User": "layered planar chain: in a real build the links pass over each other",
}

Pair = tuple[str, str]


class Robot:
    """A bundled robot's model, collision geometry and link pairs."""

    def __init__(self, name: str) -> None:
        self.name = name
        path = str(URDF_DIR / f"{name}.urdf")
        self.model = pin.buildModelFromUrdf(path)
        self.geom = pin.buildGeomFromUrdf(self.model, path, pin.GeometryType.COLLISION)
        self.geom.addAllCollisionPairs()
        self.data = self.model.createData()
        self.geom_data = pin.GeometryData(self.geom)
        objects = self.geom.geometryObjects
        self.link_of = [self.model.frames[o.parentFrame].name for o in objects]
        self.body = {self.link_of[i]: o.parentJoint for i, o in enumerate(objects)}
        self.links = list(dict.fromkeys(self.link_of))  # in file order
        self.index: dict[Pair, list[int]] = {}  # link pair -> its geometry pairs
        for k, pair in enumerate(self.geom.collisionPairs):
            link_pair = key(self.link_of[pair.first], self.link_of[pair.second])
            self.index.setdefault(link_pair, []).append(k)

    def adjacent(self, a: str, b: str) -> bool:
        ja, jb = self.body[a], self.body[b]
        return ja == jb or self.model.parents[ja] == jb or self.model.parents[jb] == ja

    def set_clearance(self, clearance: float) -> None:
        """Pairs closer than ``clearance`` [m] count as colliding from now on."""
        for request in self.geom_data.collisionRequests:
            request.security_margin = clearance

    def colliding(self, q: np.ndarray) -> set[Pair]:
        """The link pairs in collision (closer than the clearance) at ``q``."""
        pin.computeCollisions(self.model, self.data, self.geom, self.geom_data, q, False)
        results = self.geom_data.collisionResults
        return {p for p, ks in self.index.items() if any(results[k].isCollision() for k in ks)}


def key(a: str, b: str) -> Pair:
    return (a, b) if a < b else (b, a)


def classify(robot: Robot, samples: int, clearance: float) -> dict[Pair, str]:
    """Each link pair's reason (``"Checked"`` when it stays checked)."""
    pairs = [key(a, b) for a, b in itertools.combinations(robot.links, 2)]
    robot.set_clearance(0.0)
    at_neutral = robot.colliding(pin.neutral(robot.model))
    robot.set_clearance(clearance)
    seen = robot.colliding(pin.neutral(robot.model))
    rng = np.random.default_rng(0)
    low, high = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    for _ in range(samples):
        seen |= robot.colliding(rng.uniform(low, high))
    layered = LAYERED.get(robot.name, set())
    reasons = {}
    for pair in pairs:
        if robot.adjacent(*pair):
            reasons[pair] = "Adjacent"
        elif pair in at_neutral:
            reasons[pair] = "Default"
        elif pair not in seen:
            reasons[pair] = "Never"
        elif layered & set(pair):
            reasons[pair] = "User"
        else:
            reasons[pair] = "Checked"
    return reasons


def srdf_text(robot: Robot, reasons: dict[Pair, str], options: argparse.Namespace) -> str:
    counts = {r: sum(v == r for v in reasons.values()) for r in ("Adjacent", "Default", "Never")}
    checked = [p for p, r in reasons.items() if r == "Checked"]
    lines = [
        '<?xml version="1.0"?>',
        "<!--",
        f"  {robot.name}.srdf: link pairs that need no collision check (MoveIt's",
        "  <disable_collisions>; Pinocchio: pin.removeCollisionPairs). Written by",
        f"  tools/generate_srdf.py ({options.samples} uniform samples within the limits, seed 0,",
        f"  clearance {options.clearance:g} m for Never); see urdf/README.md,",
        '  "Collision geometry".',
        f"  Adjacent {counts['Adjacent']}, Default {counts['Default']}, Never {counts['Never']},"
        f" User (layered planar chain) {sum(r == 'User' for r in reasons.values())};",
        f"  {len(checked)} link pairs stay checked" + (":" if checked else "."),
        *(f"    {a} / {b}" for a, b in checked),
        "-->",
        f'<robot name="{robot.name}">',
    ]
    for reason in ("Adjacent", "Default", "Never", "User"):
        block = [(a, b) for (a, b), r in reasons.items() if r == reason]
        if block and reason in BLOCK_WHY:
            lines.append(f"  <!-- {BLOCK_WHY[reason]} -->")
        for a, b in block:
            if reason == "Default":
                why = DEFAULT_WHY.get((a, b), ("in contact at q = neutral",))
                lines += ["  <!--", *(f"    {line}" for line in why), "  -->"]
            lines.append(f'  <disable_collisions link1="{a}" link2="{b}" reason="{reason}"/>')
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=50000)
    parser.add_argument("--clearance", type=float, default=0.01, help="[m], for Never")
    parser.add_argument("--only", nargs="+", choices=ROBOTS, help="robots to write")
    args = parser.parse_args()
    for name in args.only or ROBOTS:
        robot = Robot(name)
        if len(robot.links) < 2:
            continue
        reasons = classify(robot, args.samples, args.clearance)
        (URDF_DIR / f"{name}.srdf").write_text(srdf_text(robot, reasons, args))
        kept = {p for p, r in reasons.items() if r == "Checked"}
        geometry_pairs = sum(len(robot.index.get(p, [])) for p in kept)
        print(f"{name}: {len(kept)} link pairs ({geometry_pairs} geometry pairs) checked")


if __name__ == "__main__":
    main()
