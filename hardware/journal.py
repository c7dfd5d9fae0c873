"""Session journal: every command, reply and state estimate of a Rhino session, as JSON lines.

Each line is one record ``{"t": unix time [s], "seq": n, "session": id, "kind": ..., ...}``,
flushed as soon as it is written so that a crash or a power cut loses nothing already done.
Every line is strict JSON: a value that is not a finite number (NaN, ±infinity) is written as
the string ``"nan"``, ``"inf"`` or ``"-inf"``, never as the non-standard ``NaN``/``Infinity``.
The kinds are:

============= ================================================================================
``open``      a session starts: port, settings, calibration
``send``      a command is written: ``cmd`` (text without CR), recorded just before the write
``unsent``    the write of that command failed: ``certain`` is True when it surely did not leave
              (the port failed), False when it may have (interrupted mid-write)
``reply``     a reply byte: ``cmd``, ``byte``, ``hex``, ``value`` (decoded)
``bad``       a missing or invalid reply: ``cmd``, ``got`` (hex or ``"nothing"``), ``problem``
``flush``     bytes discarded after a reset: ``hex``
``zero``      homing set a motor's zero: ``motor``, ``at`` (the host count that became 0)
``home``      one axis homed: ``motor``, band edges, width
``state``     a state estimate: ``counts`` (per motor), ``q`` [rad, m], ``position`` [m], ``homed``,
              ``exact``
``event``     anything else worth keeping (``what``: refused move, stall, stop, the ``workcell``
              every move is checked against, ...)
``collision`` the collision check refused a move before anything was sent (``where``:
              ``"target"`` or ``"path"``), or found the present posture in collision
              (``"posture"``): ``operation``, the pair ``a``, ``b`` (``pair``: ``"self"`` or
              ``"scene"``), ``distance`` [m], ``percent`` of the move's duration, ``q`` there,
              the ``target`` and the one-line ``message``
``error``     an error ended an operation: ``type``, ``message``
``stop``      all motors were stopped after an error: ``ok`` and, if not, ``error``
``close``     the session ended: ``clean``, the last ``counts`` and any stop ``signals``
              received
============= ================================================================================

:func:`read_journal` reads it back; :func:`replay_counts` recomputes the host-kept motor
positions from the commands alone, so a journal can be checked against itself.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
import uuid
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from .calibration import MAX_COUNTS
from .exceptions import JournalError, RhinoError

__all__ = [
    "DEFAULT_JOURNAL",
    "Journal",
    "JournalRecord",
    "read_journal",
    "replay_counts",
    "resume_counts",
    "sent_commands",
    "session_ids",
    "state_trajectory",
]

#: Where ``kinframe rhino home|move|goto|grip|session`` append their journal unless given
#: ``--journal PATH`` or ``--no-journal``: ``rhino.jsonl`` in the current folder. Each command
#: is one session of that file, and ``kinframe rhino replay`` plays back the last one.
DEFAULT_JOURNAL = "rhino.jsonl"


def _json_default(obj: object) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (bytes, bytearray)):
        return obj.hex()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot write {type(obj).__name__} to a journal")


def _strict(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by its name, so the line is strict JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else repr(obj)
    if isinstance(obj, Mapping):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    return obj


def _dumps(entry: dict) -> str:
    try:
        return json.dumps(entry, default=_json_default, allow_nan=False)
    except ValueError:  # a NaN or an infinity somewhere (rare): write names instead
        plain = json.loads(json.dumps(entry, default=_json_default))
        return json.dumps(_strict(plain), allow_nan=False)


class Journal:
    """An append-only JSON-lines journal (a no-op when ``path`` is ``None``).

    Args:
        path: the file to append to (created with its folder if missing), or ``None``.
        session: an identifier written on every record (a fresh random one by default).

    Attributes:
        guard: a context manager entered around each write (a session uses it to hold a stop
            signal back until the record is complete); a no-op by default.
        sends: how many ``send`` records were made (counted without a file too): the link
            records each command before writing it, so this counts every command that may
            have left.
    """

    def __init__(self, path: str | os.PathLike | None, session: str | None = None) -> None:
        self.path = Path(path) if path is not None else None
        self.session = session or uuid.uuid4().hex[:12]
        self._seq = 0
        self._file: IO[str] | None = None
        self.guard: contextlib.AbstractContextManager = contextlib.nullcontext()
        self.sends = 0
        if self.path is not None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._file = self.path.open("a", encoding="utf-8")
            except OSError as exc:
                raise JournalError(f"cannot open journal {self.path}: {exc.strerror}") from None

    @property
    def enabled(self) -> bool:
        """True when records go to a file."""
        return self._file is not None

    def record(self, kind: str, **data: Any) -> None:
        """Append one record and flush it to the file."""
        if kind == "send":
            self.sends += 1
        if self._file is None:
            return
        with self.guard:
            entry = {"t": time.time(), "seq": self._seq + 1, "session": self.session}
            entry["kind"] = kind
            entry.update(data)
            line = _dumps(entry) + "\n"
            try:
                self._file.write(line)
                self._file.flush()
            except (OSError, ValueError) as exc:
                raise JournalError(f"cannot write journal {self.path}: {exc}") from None
            self._seq += 1

    def close(self) -> None:
        """Close the file (further records are ignored)."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class JournalRecord:
    """One journal line.

    Attributes:
        t: wall-clock time [s since the epoch].
        seq: position in its session (1, 2, ...).
        session: the session identifier.
        kind: the record kind (see :mod:`kinframe_hardware.journal`).
        data: the other fields.
    """

    t: float
    seq: int
    session: str
    kind: str
    data: Mapping[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)


def read_journal(path: str | os.PathLike) -> list[JournalRecord]:
    """Every record of a journal file, in order.

    Raises:
        JournalError: the file is missing, or a line is not a journal record (the message gives
            the line number).
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise JournalError(f"cannot read journal {path}: {exc.strerror}") from None
    records = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
            record = JournalRecord(
                t=float(entry.pop("t")),
                seq=int(entry.pop("seq")),
                session=str(entry.pop("session")),
                kind=str(entry.pop("kind")),
                data=entry,
            )
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise JournalError(f"{path}, line {number}: not a journal record ({exc})") from None
        records.append(record)
    return records


def sent_commands(records: Iterable[JournalRecord], uncertain: bool = True) -> list[str]:
    """The commands written to the controller, in order (text without CR).

    Args:
        records: journal records.
        uncertain: include commands whose write was interrupted (they may or may not have
            reached the controller); commands whose write surely failed are always left out.
    """
    out: list[str] = []
    records = list(records)
    for i, r in enumerate(records):
        if r.kind != "send":
            continue
        after = records[i + 1] if i + 1 < len(records) else None
        if after is not None and after.kind == "unsent" and after["cmd"] == r["cmd"]:
            if after["certain"] or not uncertain:
                continue
        out.append(r["cmd"])
    return out


def replay_counts(records: Iterable[JournalRecord]) -> dict[str, int]:
    """Host-kept motor positions recomputed from the journal's commands alone.

    Sums every move sent since each motor's last ``zero`` record (homing) or ``rebase``
    event (a reset that cut moves short, or a resumed session). This equals the session's
    own estimate whenever the motors were idle, so a test or a user can check a journal
    for consistency.
    """
    from .protocol import Command, parse_command

    counts: dict[str, int] = {}
    records = list(records)
    for i, r in enumerate(records):
        if r.kind == "send":
            after = records[i + 1] if i + 1 < len(records) else None
            if after is not None and after.kind == "unsent" and after["certain"]:
                continue
            cmd: Command = parse_command(r["cmd"].encode("ascii"))
            if cmd.kind == "move" and cmd.motor is not None and cmd.steps is not None:
                counts[cmd.motor] = counts.get(cmd.motor, 0) + cmd.steps
        elif r.kind == "zero":
            counts[r["motor"]] = counts.get(r["motor"], 0) - int(r["at"])
        elif r.kind == "event" and r.get("what") == "rebase":
            counts.update({m: int(c) for m, c in r["counts"].items()})
    return counts


def session_ids(records: Iterable[JournalRecord]) -> list[str]:
    """The journal's session identifiers, in the order the sessions started."""
    return list(dict.fromkeys(r.session for r in records))


def state_trajectory(
    records: Iterable[JournalRecord], session: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The recorded motion: times [s from the first state] and configurations ``(N, nq)``.

    Built from the journal's ``state`` records (one per state estimate of a session), in
    order; ``kinframe view rhino_xr --trajectory`` animates it in meshcat.

    Args:
        records: journal records.
        session: keep only this session's states (an identifier of :func:`session_ids`, or
            ``"last"`` for the last session that recorded a state: a session that could not
            even open its port has none); ``None`` keeps every session.

    Raises:
        JournalError: the journal holds no state estimate, or no session ``session``.
    """
    records = list(records)
    states = [r for r in records if r.kind == "state" and "q" in r.data]
    if not states:
        raise JournalError("the journal holds no state record: nothing to play back")
    if session is not None:
        wanted = states[-1].session if session == "last" else session
        states = [r for r in states if r.session == wanted]
        if not states:
            known = ", ".join(session_ids(records))
            raise JournalError(
                f"the journal has no state of session {session!r} (sessions: {known})"
            )
    t = np.array([r.t for r in states], dtype=float)
    Q = np.array([r.data["q"] for r in states], dtype=float)
    return t - t[0], Q


def resume_counts(path: Path, port: str) -> dict[str, int]:
    """The motor counts a session on ``port`` continues from: the last ones of the journal at
    ``path``, whose last session must have closed cleanly after homing, on the same port.

    Raises:
        RhinoError: no journal, its last session did not close cleanly after homing, drove
            another port, or left counts that are not whole counts within ±MAX_COUNTS.
    """
    if not path.exists():
        raise RhinoError(f"cannot resume: no journal at {path}; home the arm instead")
    closes = [r for r in read_journal(path) if r.kind in ("close", "open")]
    last = closes[-1] if closes else None
    if last is None or last.kind != "close" or not last.get("clean") or not last.get("homed"):
        raise RhinoError(
            f"cannot resume from {path}: its last session did not close cleanly after homing "
            f"(the host cannot know where the arm is); home the arm instead"
        )
    # One journal can hold sessions on several ports (the CLI's default journal takes the
    # emulator's too): counts from another controller say nothing about this arm.
    opened = [r for r in closes if r.kind == "open" and r.session == last.session]
    if opened and opened[-1].get("port") != port:
        raise RhinoError(
            f"cannot resume from {path}: its last session drove {opened[-1].get('port')}, "
            f"not {port}; home the arm instead"
        )
    counts = last["counts"]
    if not isinstance(counts, Mapping) or not all(
        isinstance(c, int) and not isinstance(c, bool) and abs(c) <= MAX_COUNTS
        for c in counts.values()
    ):
        raise RhinoError(
            f"cannot resume from {path}: its last counts {counts!r} are not whole counts "
            f"within ±{MAX_COUNTS}; home the arm instead"
        )
    return {m: int(c) for m, c in counts.items()}
