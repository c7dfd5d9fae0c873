"""`kinframe view` on every robot of the corpus (tests/_corpus.py): it builds its scene on a real
meshcat server, or refuses in one line; no browser needed."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from kinframe.cli import EXIT_ERROR
from kinframe.viz.connection import connect
from kinframe.viz.scene import parse_scene

PREFIX = "/meshcat/kinframe"


def _load_corpus():
    """tests/_corpus.py, loaded once (the suite imports test files by path, not as a package)."""
    if "kinframe_test_corpus" not in sys.modules:
        path = Path(__file__).parents[1] / "_corpus.py"
        spec = importlib.util.spec_from_file_location("kinframe_test_corpus", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # dataclasses look their module up there
        spec.loader.exec_module(module)
    return sys.modules["kinframe_test_corpus"]


_corpus = _load_corpus()


@pytest.mark.parametrize("case", _corpus.CORPUS, ids=_corpus.IDS)
def test_view_builds_the_scene_or_refuses_in_one_line(case, kinframe_main, capsys, meshcat_server):
    argv = ["view", case.name, "--zmq-url", meshcat_server.zmq_url]
    if case.floating_base:
        argv.append("--floating-base")
    code = kinframe_main(argv)
    _, err = capsys.readouterr()
    if code != 0:
        assert code == EXIT_ERROR and err.count("\n") == 1 and "Traceback" not in err, err
        assert "error:" in err
        return
    window = connect(meshcat_server.zmq_url)
    try:
        scene = parse_scene(window.get_scene())
    finally:
        window.close()
    drawn = scene.paths_under(f"{PREFIX}/robot")
    assert drawn, f"{case.id}: nothing drawn"
