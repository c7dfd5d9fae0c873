"""Command lines for the Python subprocesses kinframe starts (meshcat server, Rhino emulator).

``python -m PACKAGE.MODULE`` puts the current folder first on the child's ``sys.path``. Run from a
source checkout after a non-editable ``pip install .``, the child then imports the checkout's
``kinframe`` (which has no compiled ``kinframe._native``) instead of the installed one.
``python -P`` avoids that only on Python >= 3.11, and a neutral working folder would change what
relative paths in the arguments mean. So the child runs a short ``-c`` program that drops the
current folder from ``sys.path``, makes sure the folder this process imported the package from
comes first, and then runs the module as ``-m`` would.
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

__all__ = ["python_module_command"]

# Runs in the child. ``python -c`` inserts "" (the current folder) as sys.path[0] unless
# -P/PYTHONSAFEPATH/-I is in force, in which case nothing was inserted and nothing is removed.
_BOOTSTRAP = """\
import os, runpy, sys
root, module = sys.argv[1], sys.argv[2]
if sys.path and sys.path[0] == "":
    del sys.path[0]
if root and all(os.path.abspath(p or os.curdir) != root for p in sys.path):
    sys.path.insert(0, root)
sys.argv = [module, *sys.argv[3:]]
runpy.run_module(module, run_name="__main__", alter_sys=True)
"""


def python_module_command(module: str, *args: str, unbuffered: bool = False) -> list[str]:
    """``python -m MODULE ARGS`` with this interpreter, immune to the child's working folder.

    The child imports ``MODULE``'s top-level package from the same folder as this process did
    (site-packages for an installed kinframe, the source tree for an editable one), whatever
    folder it starts in.

    Args:
        module: the module to run, e.g. ``"kinframe.viz.server"``.
        *args: its command-line arguments.
        unbuffered: pass ``-u`` (unbuffered standard streams).

    Returns:
        The argument list for :class:`subprocess.Popen`.
    """
    package = importlib.import_module(module.partition(".")[0])
    init = getattr(package, "__file__", None)
    root = os.path.abspath(Path(init).parent.parent) if init else ""
    return [
        sys.executable,
        *(["-u"] if unbuffered else []),
        "-c",
        _BOOTSTRAP,
        root,
        module,
        *(str(a) for a in args),
    ]
