"""What the examples that write figures share: the ``--out`` folder and an optional matplotlib.

Not an example itself: the scripts import it from their own folder (``python examples/NAME.py``
puts ``examples/`` first on ``sys.path``).
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def output_folder(doc: str, argv: Sequence[str] | None, what: str) -> Path:
    """The folder of ``--out`` (created if missing; default a fresh temporary folder) for an
    example whose docstring is ``doc`` and which writes ``what`` there; NumPy then prints
    four decimals."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help=f"folder for {what} (a temp dir)")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="kinframe_examples_"))
    out.mkdir(parents=True, exist_ok=True)
    np.set_printoptions(precision=4, suppress=True)
    return out


def new_figure(width: float, height: float) -> Any:
    """A matplotlib figure of ``width`` × ``height`` inches, or ``None`` (the example says it
    skips its plot) when matplotlib is not installed."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        print("\nplot skipped: matplotlib is not installed (pip install 'kinframe[plot]')")
        return None
    return Figure(figsize=(width, height), layout="constrained")


def save_figure(figure: Any, path: Path) -> None:
    """Write ``figure`` as a PNG at ``path`` and say where."""
    figure.savefig(path, dpi=110)
    print(f"\nplot written to {path}")
