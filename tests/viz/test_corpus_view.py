"""`kinframe view` on every robot of the corpus (tests/_corpus.py): it builds its scene on a real
meshcat server, or refuses in one line; no browser needed."""

from __future__ import annotations

from kinframe.cli import EXIT_ERROR

PREFIX = "/meshcat/kinframe"


def test_view_builds_the_scene_or_refuses_in_one_line(
    corpus_case, kinframe_main, capsys, meshcat_server, served_scene
):
    argv = ["view", corpus_case.name, "--zmq-url", meshcat_server.zmq_url]
    if corpus_case.floating_base:
        argv.append("--floating-base")
    code = kinframe_main(argv)
    _, err = capsys.readouterr()
    if code != 0:
        assert code == EXIT_ERROR and err.count("\n") == 1 and "Traceback" not in err, err
        assert "error:" in err
        return
    scene = served_scene(meshcat_server.zmq_url)
    drawn = scene.paths_under(f"{PREFIX}/robot")
    assert drawn, f"{corpus_case.id}: nothing drawn"
