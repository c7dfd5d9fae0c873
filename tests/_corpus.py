"""The corpus of robots the corpus tests run on: a test that takes ``corpus_case`` runs once per
robot (see ``pytest_generate_tests`` in tests/conftest.py). Not a test module itself."""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from pathlib import Path

import kinframe
from kinframe.registry import BUNDLED, example_robot_data_names, example_robot_data_urdf, urdf_dir

DATA = Path(__file__).parent / "data"


@dataclass(frozen=True)
class Case:
    """One robot of the corpus: how a user names it and the URDF behind it."""

    id: str
    name: str  # what the user passes to load_robot / the CLI
    urdf: Path | None
    floating_base: bool = False

    def load(self) -> kinframe.Robot:
        return kinframe.load_robot(self.name, floating_base=self.floating_base)


def _package_urdfs(module: str) -> list[Path]:
    # Test dependencies (the test extra): a missing one must fail, not skip.
    return sorted(Path(importlib.import_module(module).__file__).parent.rglob("*.urdf"))


def _corpus() -> list[Case]:
    cases = [Case(n, n, urdf_dir() / f"{n}.urdf") for n in BUNDLED]
    cases += [Case(n, n, example_robot_data_urdf(n)) for n in example_robot_data_names()]
    cases += [Case("solo12-floating", "solo12", example_robot_data_urdf("solo12"), True)]
    for module in ("rtbdata", "upkie_description"):
        for path in _package_urdfs(module):
            cases.append(Case(f"{module}:{path.stem}", str(path), path))
    upkie = next(c for c in cases if c.id == "upkie_description:upkie")
    cases.append(Case("upkie-floating", upkie.name, upkie.urdf, True))
    cases += [Case(f"data:{p.stem}", str(p), p) for p in sorted(DATA.glob("*.urdf"))]
    return cases


CORPUS = _corpus()
IDS = [c.id for c in CORPUS]
