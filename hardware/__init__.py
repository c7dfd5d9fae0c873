"""Hardware front end for kinframe: the Rhino XR arm and its Mark III controller.

The ``hardware/`` folder of the repository installs as ``kinframe_hardware``. It depends on
:mod:`kinframe`; kinframe never imports it. Install the serial extra with
``pip install 'kinframe[hardware]'``.

Layers, one module each (see ``hardware/README.md``):

* :mod:`kinframe_hardware.protocol` — Mark III commands and replies;
* :mod:`kinframe_hardware.link` — the serial link (pyserial), timeouts and retries;
* :mod:`kinframe_hardware.ports` — holding a local port exclusively, naming its holder;
* :mod:`kinframe_hardware.controller` — motor moves, error registers, switches, host-kept positions;
* :mod:`kinframe_hardware.motion` — move settings, run results, one motor's bookkeeping;
* :mod:`kinframe_hardware.feed` — chunked moves within the outstanding-step budget;
* :mod:`kinframe_hardware.calibration` — encoder counts ↔ joint angles;
* :mod:`kinframe_hardware.plausibility` — the plausible calibration values and their checks;
* :mod:`kinframe_hardware.homing` — finding the home switches;
* :mod:`kinframe_hardware.journal` — the session journal;
* :mod:`kinframe_hardware.arm` — :class:`RhinoArm`, a session with soft limits, FK and IK;
* :mod:`kinframe_hardware.session` — a session's link, controller, journal, state and stops;
* :mod:`kinframe_hardware.state` — :class:`ArmState`, the host's estimate of the arm;
* :mod:`kinframe_hardware.limits` — the soft limits and the checks before any byte is sent;
* :mod:`kinframe_hardware.world` — world-frame targets → joint values (kinframe's IK);
* :mod:`kinframe_hardware.gripper` — opening and closing the gripper;
* :mod:`kinframe_hardware.signals` — the stop signals while a session is open;
* :mod:`kinframe_hardware.emulator` — an emulated controller on a pseudo-terminal;
* :mod:`kinframe_hardware.cli` — ``kinframe rhino ...``.

Names are imported lazily: using one layer (the emulator, say) does not import the others.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "ArmState",
    "Calibration",
    "CalibrationError",
    "EmulatorProcess",
    "HomingError",
    "HomingSettings",
    "Journal",
    "LinkSettings",
    "MarkIIIController",
    "MotionSettings",
    "ProtocolSettings",
    "RhinoArm",
    "RhinoError",
    "RhinoLink",
    "RhinoLinkError",
    "SoftLimitError",
    "StallError",
    "default_calibration",
    "load_calibration",
    "read_journal",
]

_WHERE = {
    "ArmState": ".state",
    "RhinoArm": ".arm",
    "Calibration": ".calibration",
    "default_calibration": ".calibration",
    "load_calibration": ".calibration",
    "MarkIIIController": ".controller",
    "MotionSettings": ".motion",
    "EmulatorProcess": ".emulator.process",
    "CalibrationError": ".exceptions",
    "HomingError": ".exceptions",
    "RhinoError": ".exceptions",
    "RhinoLinkError": ".exceptions",
    "SoftLimitError": ".exceptions",
    "StallError": ".exceptions",
    "HomingSettings": ".homing",
    "Journal": ".journal",
    "read_journal": ".journal",
    "LinkSettings": ".link",
    "RhinoLink": ".link",
    "ProtocolSettings": ".protocol",
}


def __getattr__(name: str) -> Any:
    try:
        module = _WHERE[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    return getattr(importlib.import_module(module, __name__), name)


def __dir__() -> list[str]:
    return sorted(__all__)
