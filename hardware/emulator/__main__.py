"""``python -m kinframe_hardware.emulator [--link PATH] [--log PATH] [--state PATH] [options]
[faults]``."""

import sys

from .options import main

sys.exit(main())
