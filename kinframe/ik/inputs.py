"""The inputs of an IK call, named by type in the messages that ask for them.

A message that says which input would settle a problem ("give the end orientation φ") holds that
input as an :class:`IKInput`, not as text, so that each front end names it in its own terms: a
Python caller reads ``planar_target(position, phi)``, the ``kinframe ik`` command ``--rpy YAW``.
:data:`API_NAMES` are the Python names; a front end passes its own mapping to
:func:`render` (or :meth:`IKInputError.render`, :meth:`~kinframe.ik.IKResult.describe`).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from types import MappingProxyType

from kinframe.exceptions import KinframeError

__all__ = ["API_NAMES", "IKInput", "IKInputError", "Words", "render"]


class IKInput(enum.Enum):
    """An input of an IK call that a message can ask for."""

    #: The goal position [m].
    POSITION = "position"
    #: The goal orientation (a 3×3 rotation).
    ROTATION = "rotation"
    #: A planar chain's end orientation φ [rad] about the world z axis.
    PHI = "phi"
    #: The Rhino XR's gripper pitch [rad].
    PITCH = "pitch"
    #: A numeric solver (``method="dls"``, ``"sr"`` or ``"pinv"``).
    NUMERIC_METHOD = "numeric method"


#: How a Python caller gives each input: the names in exception messages and in
#: :attr:`~kinframe.ik.IKResult.message`.
API_NAMES: Mapping[IKInput, str] = MappingProxyType(
    {
        IKInput.POSITION: "a target position",
        IKInput.ROTATION: "a rotation",
        IKInput.PHI: "planar_target(position, phi)",
        IKInput.PITCH: "rhino_target(position, pitch)",
        IKInput.NUMERIC_METHOD: "a numeric method (dls, sr or pinv)",
    }
)

#: A message as text pieces and the inputs it names, in reading order.
Words = tuple[str | IKInput, ...]


def render(words: Words, names: Mapping[IKInput, str] = API_NAMES) -> str:
    """``words`` as one string, each :class:`IKInput` spelt by ``names``."""
    return "".join(names[w] if isinstance(w, IKInput) else w for w in words)


class IKInputError(KinframeError):
    """An invalid IK call whose message names inputs of the call.

    ``str(error)`` names them for a Python caller (:data:`API_NAMES`); a front end shows
    :meth:`render` with its own names instead.

    Attributes:
        words: the message: text pieces and the :class:`IKInput` members it names.
    """

    def __init__(self, *words: str | IKInput):
        self.words: Words = words
        super().__init__(render(words))

    def render(self, names: Mapping[IKInput, str]) -> str:
        """The message with each input spelt by ``names``."""
        return render(self.words, names)
