"""The maximum-manipulability off-line inverse kinematic model (section 3.6.3, Figure 3.1).

For a planar, redundant robot (the Utah/MIT finger: 3 joints for an x–y fingertip), every
fingertip position has a whole self-motion of configurations. The off-line model keeps, for
each cell of a grid over the plane, the sampled configuration with the largest manipulability
p = √det(J Jᵀ) (planar position task): the chapter's "most manipulable configuration of the
finger at each position in the workspace". Built once, it answers IK queries by a table look-up;
:meth:`ManipulabilityModel.refine` then finds the most manipulable configuration *exactly* at the
query point.

Joint limits. Models are built within the robot's joint limits by default, so every answer is
a configuration the robot can take. The chapter's Figure 3.1 ignores them (revolute joints over
[−π, π)): ``respect_limits=False`` (``kinframe offline build --ignore-limits``) builds that
model, whose answers may lie outside the limits; :meth:`ManipulabilityModel.limit_violations`
names them. :meth:`ManipulabilityModel.refine` always answers within the limits, at the
constrained optimum of p along the self-motion, and reports the limit-free optimum alongside.

Building (:func:`build_manipulability_model`) streams chunks of uniformly sampled
configurations (closed-form vectorised kinematics, :func:`kinframe.workspace.planar_kinematics`)
and keeps only the per-cell best of each chunk, so a 10⁷-sample map never holds more than one
chunk of samples. The chunks run in this process by default, on a process pool
(``workers``), or on a Dask cluster (``scheduler``, the ``distributed`` extra), through
:mod:`kinframe.executors`. The merge is order-independent (ties go to the lower chunk index), so
every execution mode gives the same model for the same seed.

Layout: :mod:`~kinframe.offline.model` (the model and its queries), :mod:`~kinframe.offline.files`
(the ``.npz`` format), :mod:`~kinframe.offline.build` (building by streamed chunks).
"""

from kinframe.offline.build import build_manipulability_model
from kinframe.offline.errors import OfflineModelError
from kinframe.offline.files import FORMAT_VERSION
from kinframe.offline.model import ManipulabilityModel, load_model

__all__ = [
    "FORMAT_VERSION",
    "ManipulabilityModel",
    "OfflineModelError",
    "build_manipulability_model",
    "load_model",
]
