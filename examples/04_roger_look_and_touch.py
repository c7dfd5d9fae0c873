"""Roger-the-Crab: depth from vergence, then touch what the eyes see (homework 8).

Chapter section 3.8, homework 8 (Figure 3.16 is missing; ``urdf/roger.urdf`` records our
dimensions: eyes on a 0.20 m baseline, shoulders at y = ±0.30 m, 0.5 m links).

* X ↦ Φ: the eye pan angles that fixate a feature (:func:`point_to_eyes`).
* Φ ↦ X: triangulation of the two gaze rays (:func:`eyes_to_point`), against the analytic
  answer the homework asks for, x = b / (tan φR − tan φL), y = b/2 + x tan φL.
* X ↦ Θ: :func:`look_and_touch` chains the two with the Figure 3.9 closed form of either arm,
  both elbow branches, checked by Pinocchio FK of the hand.
* What cannot be seen or touched: parallel or diverging gaze, a feature beyond the arm's reach.

Run: python examples/04_roger_look_and_touch.py
"""

import numpy as np

import kinframe
from kinframe.ik.analytic import VergenceError, eyes_to_point, look_and_touch, point_to_eyes


def main() -> None:
    np.set_printoptions(precision=4, suppress=True)
    roger = kinframe.load_robot("roger")
    feature = np.array([0.6, 0.35])  # world x, y [m]

    # -- X ↦ Φ, then Φ ↦ X -----------------------------------------------------------------
    eyes = point_to_eyes(roger, feature)  # (left, right) pan angles [rad]
    print(f"feature X = {feature} m -> eye angles Φ = {eyes} rad (left, right)")
    seen = eyes_to_point(roger, eyes)
    print(f"Φ -> X by triangulating the gaze rays: {seen} m")
    # The homework's analytic map, with the eye centres read from the model (FK at q = 0).
    q0 = roger.neutral()
    y_left, y_right = roger.position(q0, "left_eye")[1], roger.position(q0, "right_eye")[1]
    b = y_left - y_right  # the baseline [m]
    x = b / (np.tan(eyes[1]) - np.tan(eyes[0]))
    y = y_left + x * np.tan(eyes[0])
    print(
        f"analytic: b = {b:.2f} m, x = b / (tan φR − tan φL) = {x:.4f} m, "
        f"y = b/2 + x tan φL = {y:.4f} m"
    )

    # -- X ↦ Θ: touch it with either hand ----------------------------------------------------
    for arm, hand in (("left", "left_hand"), ("right", "right_hand")):
        result = look_and_touch(roger, eyes, arm)
        print(f"\n{arm} arm touches {result.details['point']} m: {len(result.solutions)} branches")
        for q, label in zip(result.solutions, result.details["branches"], strict=True):
            tip = roger.position(q, hand)[:2]
            print(
                f"  {label:10s} q = {q}  {hand} at {tip} m "
                f"(error {np.linalg.norm(tip - feature):.1e} m)"
            )

    # -- What cannot be seen or touched ----------------------------------------------------------
    print()
    for angles in ([0.0, 0.0], [0.3, -0.3]):
        try:
            eyes_to_point(roger, angles)
        except VergenceError as exc:
            print(f"Φ = {angles}: VergenceError: {exc}")
    far = look_and_touch(roger, point_to_eyes(roger, [1.6, 0.0]), "left")
    print(f"X = (1.6, 0) m with the left arm: {far.message}")


if __name__ == "__main__":
    main()
