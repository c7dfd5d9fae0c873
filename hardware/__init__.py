"""Hardware front end for kinframe: the Rhino XR arm and its Mark III controller.

The ``hardware/`` folder of the repository installs as ``kinframe_hardware``. It depends on
:mod:`kinframe`; kinframe never imports it. Install the serial extra with
``pip install 'kinframe[hardware]'``.

Layers, one module each (see ``hardware/README.md``):

* :mod:`kinframe_hardware.protocol` — Mark III commands and replies;
* :mod:`kinframe_hardware.link` — the serial link (pyserial), timeouts and retries;
* :mod:`kinframe_hardware.controller` — motor moves, error registers, switches, host-kept positions;
* :mod:`kinframe_hardware.calibration` — encoder counts ↔ joint angles;
* :mod:`kinframe_hardware.homing` — finding the home switches;
* :mod:`kinframe_hardware.journal` — the session journal;
* :mod:`kinframe_hardware.arm` — :class:`RhinoArm`, a session with soft limits, FK and IK;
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
    "ArmState": ".arm",
    "RhinoArm": ".arm",
    "Calibration": ".calibration",
    "default_calibration": ".calibration",
    "load_calibration": ".calibration",
    "MarkIIIController": ".controller",
    "MotionSettings": ".controller",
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
