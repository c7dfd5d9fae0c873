"""An emulated Mark III controller and Rhino XR arm on a pseudo-terminal.

Run it as a separate process (``python -m kinframe_hardware.emulator`` or ``kinframe rhino
emulate``): it prints the pty path, which any driver opens as its serial port. The model lives
in :mod:`kinframe_hardware.emulator.model`, the pty loop in
:mod:`kinframe_hardware.emulator.server`, and
:class:`~kinframe_hardware.emulator.process.EmulatorProcess` starts one from Python.
"""

from .model import AxisSpec, ControllerModel, EmulatorSettings, FaultSettings
from .process import EmulatorProcess

__all__ = ["AxisSpec", "ControllerModel", "EmulatorProcess", "EmulatorSettings", "FaultSettings"]
