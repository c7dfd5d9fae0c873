"""The session journal: JSON lines written as they happen, read back and replayed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinframe.cli import EXIT_ERROR, main
from kinframe_hardware.exceptions import JournalError
from kinframe_hardware.journal import (
    Journal,
    read_journal,
    replay_counts,
    sent_commands,
    session_ids,
    state_trajectory,
)


def test_records_are_flushed_as_written(tmp_path):
    path = tmp_path / "j.jsonl"
    journal = Journal(path, session="s1")
    journal.record("send", cmd="F+10")
    # Readable before the journal is closed: nothing waits in a buffer.
    assert [r.kind for r in read_journal(path)] == ["send"]
    journal.record("state", q=np.array([0.5, -0.25]), counts={"F": np.int64(10)})
    journal.close()
    records = read_journal(path)
    assert [(r.seq, r.session, r.kind) for r in records] == [(1, "s1", "send"), (2, "s1", "state")]
    assert records[1]["q"] == [0.5, -0.25]
    assert records[1]["counts"] == {"F": 10}
    assert records[0].t <= records[1].t


def test_sessions_append_to_one_file(tmp_path):
    path = tmp_path / "j.jsonl"
    for session in ("a", "b"):
        with Journal(path, session=session) as journal:
            journal.record("open")
    assert [r.session for r in read_journal(path)] == ["a", "b"]


def test_a_disabled_journal_writes_nothing(tmp_path):
    journal = Journal(None)
    journal.record("send", cmd="Q")
    assert not journal.enabled
    assert list(tmp_path.iterdir()) == []


def test_replay_sums_moves_since_each_zero(tmp_path):
    path = tmp_path / "j.jsonl"
    with Journal(path) as journal:
        for cmd in ("Q", "E+20", "E?", "E+20", "D-5"):
            journal.record("send", cmd=cmd)
        journal.record("zero", motor="E", at=40)
        journal.record("send", cmd="E-7")
        journal.record("send", cmd="F+3")
        journal.record("unsent", cmd="F+3", error="EIO", certain=True)
        journal.record("send", cmd="B+9")
        journal.record("unsent", cmd="B+9", error="KeyboardInterrupt", certain=False)
    records = read_journal(path)
    assert replay_counts(records) == {"E": -7, "D": -5, "B": 9}
    assert sent_commands(records) == ["Q", "E+20", "E?", "E+20", "D-5", "E-7", "B+9"]
    assert sent_commands(records, uncertain=False)[-1] == "E-7"


def test_malformed_journals_name_the_line(tmp_path):
    path = tmp_path / "j.jsonl"
    path.write_text(json.dumps({"t": 1, "seq": 1, "session": "x", "kind": "open"}) + "\n{oops\n")
    with pytest.raises(JournalError, match="line 2: not a journal record"):
        read_journal(path)
    path.write_text(json.dumps({"seq": 1, "kind": "open"}) + "\n")
    with pytest.raises(JournalError, match="line 1"):
        read_journal(path)
    with pytest.raises(JournalError, match="cannot read journal"):
        read_journal(tmp_path / "missing.jsonl")


def test_an_unwritable_journal_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(JournalError, match="cannot open journal"):
        Journal(blocker / "j.jsonl")


def test_state_records_play_back_as_a_trajectory(tmp_path, capsys):
    path = tmp_path / "j.jsonl"
    journal = Journal(path, session="s1")
    poses = [[0.0] * 6, [0.3, -0.4, 0.6, 0.2, 0.0, 0.004], [0.1, 0.2, -0.3, 0.4, 0.5, 0.0]]
    for q in poses:
        journal.record("send", cmd="F+10")  # other records are skipped
        journal.record("state", q=q, counts={"F": 0})
    journal.close()
    t, Q = state_trajectory(read_journal(path))
    np.testing.assert_array_equal(Q, poses)
    assert t[0] == 0.0 and np.all(np.diff(t) >= 0)

    out = tmp_path / "motion.npz"
    assert main(["rhino", "replay", str(path), "--out", str(out)]) == 0
    assert "3 states" in capsys.readouterr().out
    with np.load(out) as data:
        np.testing.assert_array_equal(data["q"], poses)
        np.testing.assert_array_equal(data["t"], t)


def test_a_journal_without_states_has_nothing_to_play_back(tmp_path, capsys):
    path = tmp_path / "j.jsonl"
    journal = Journal(path, session="s1")
    journal.record("send", cmd="Q")
    journal.close()
    with pytest.raises(JournalError, match="no state record"):
        state_trajectory(read_journal(path))
    assert main(["rhino", "replay", str(path), "--out", str(tmp_path / "m.npz")]) == EXIT_ERROR
    assert "no state record" in capsys.readouterr().err


def test_replay_plays_back_the_last_session_that_moved_unless_asked(tmp_path, capsys):
    # One journal, three sessions appended (the CLI's default journal collects every command):
    # two that recorded states, then one that could not open its port (no state at all).
    path = tmp_path / "rhino.jsonl"
    first = [[0.0] * 6, [0.3, -0.4, 0.6, 0.2, 0.0, 0.004]]
    second = [[0.1, 0.2, -0.3, 0.4, 0.5, 0.0], [0.2, 0.2, -0.3, 0.4, 0.5, 0.0]]
    for session, poses in (("s1", first), ("s2", second)):
        with Journal(path, session=session) as journal:
            journal.record("open", port="/dev/pts/1")
            for q in poses:
                journal.record("state", q=q, counts={"F": 0})
    with Journal(path, session="s3") as journal:
        journal.record("open", port="/dev/ttyUSB0")
        journal.record("error", operation="open", type="RhinoLinkError", message="no port")
    records = read_journal(path)
    assert session_ids(records) == ["s1", "s2", "s3"]

    _t, Q = state_trajectory(records, session="last")
    np.testing.assert_array_equal(Q, second)
    np.testing.assert_array_equal(state_trajectory(records, session="s1")[1], first)
    np.testing.assert_array_equal(state_trajectory(records)[1], first + second)
    with pytest.raises(JournalError, match="no state of session 's3' \\(sessions: s1, s2, s3\\)"):
        state_trajectory(records, session="s3")

    out = tmp_path / "motion.npz"
    assert main(["rhino", "replay", str(path), "--out", str(out)]) == 0
    assert "2 states over" in capsys.readouterr().out
    with np.load(out) as data:
        np.testing.assert_array_equal(data["q"], second)
    assert main(["rhino", "replay", str(path), "--out", str(out), "--session", "all"]) == 0
    assert "4 states over" in capsys.readouterr().out
    assert main(["rhino", "replay", str(path), "--out", str(out), "--session", "nope"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "kinframe: error: the journal has no state of session 'nope' (sessions: s1, s2, s3)\n"
    )
