"""A browser preview with meshcat: the Rhino XR with frames, an ellipsoid, IK ghosts, a motion.

Chapter sections 3.3 (the world, base and tool frames of Figure 3.5), 3.6.1 (the velocity
ellipsoid), 3.5 with homework 9 (every IK branch) and 3.7.1 (a resolved-rate motion).

* the arm at a posture, with triads at ``world``, ``base_link`` and ``tool``;
* the velocity ellipsoid of the 3-D position task at the tool (semi-axes σ_i along the
  columns of U, J = U Σ Vᵀ), scaled by 0.3;
* the IK target and its four branches as semi-transparent ghosts;
* an animation: the tool drawing a 5 cm circle under J# control
  (:func:`kinframe.controllers.track`), with play and pause in the browser.

The script starts its own meshcat server, prints the URL and waits for Enter (``--no-wait``
exits at once, e.g. in tests); ``--out`` also saves the scene as one standalone HTML file.
Needs the ``viz`` extra (``pip install 'kinframe[viz]'``).

Run: python examples/10_meshcat_preview.py [--no-wait] [--out DIR]
"""

import argparse
from pathlib import Path

import numpy as np

import kinframe
from kinframe.controllers import PseudoinverseController, track
from kinframe.exceptions import MissingExtraError
from kinframe.ik import solve_ik
from kinframe.ik.analytic import gripper_pitch_roll, rhino_target
from kinframe.metrics import conditioning


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-wait", action="store_true", help="exit without waiting for Enter")
    parser.add_argument("--out", type=Path, default=None, help="folder for a standalone HTML")
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True)

    rhino = kinframe.load_robot("rhino_xr")
    q = np.array([0.6, -1.7, 0.9, -1.7, 1.1, 0.0])  # waist … wrist roll [rad], gripper [m]

    # Everything shown is computed first: the viewer only draws.
    velocity = conditioning(rhino, q).velocity  # the Rhino's default task: tool position
    pitch, roll = gripper_pitch_roll(rhino, q)
    target = rhino_target(rhino.position(q), pitch, roll)
    branches = solve_ik(rhino, target)
    centre = rhino.position(q)

    def circle(t: float) -> tuple[np.ndarray, np.ndarray]:
        """A horizontal 5 cm circle through the tool's start, once in 2 s."""
        omega, radius = np.pi, 0.05
        c, s = np.cos(omega * t), np.sin(omega * t)
        return (
            centre + radius * np.array([c - 1.0, s, 0.0]),
            radius * omega * np.array([-s, c, 0.0]),
        )

    motion = track(
        rhino, PseudoinverseController(feedback_gain=5.0), circle, q0=q, dt=0.02, duration=2.0
    )

    try:
        from kinframe.viz import Viewer

        viewer = Viewer(rhino)  # starts a meshcat server owned by the viewer
    except MissingExtraError as exc:
        print(f"the preview needs meshcat: {exc}")
        return 1
    with viewer:  # stops the server on exit
        viewer.show(q)
        frames = viewer.add_frames(["world", "base_link", "tool"])
        viewer.add_ellipsoid(velocity.axes, velocity.radii, frame="tool", scale=0.3)
        n_ghosts = viewer.show_ik(target, branches)
        n_keyframes = viewer.animate(motion)
        print(f"frames: {', '.join(frames)}")
        print(f"velocity ellipsoid semi-axes σ = {velocity.radii} m/rad (drawn × 0.3)")
        print(f"IK ghosts: {n_ghosts} branches ({', '.join(branches.details['branches'])})")
        print(
            f"animation: {n_keyframes} keyframes, tool circle tracked within "
            f"{motion.metrics['tracking_error'].max() * 1e3:.2f} mm"
        )
        scene = viewer.scene()
        print(f"scene: {len(scene.objects)} objects under /meshcat")
        if args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            print(f"standalone HTML: {viewer.save_html(args.out / 'rhino_preview.html')}")
        print(f"open {viewer.url}")
        if not args.no_wait:
            try:
                input("press Enter to stop the server ... ")
            except EOFError:  # no terminal to read from: stop at once
                pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
