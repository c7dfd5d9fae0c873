"""The command-line options of a ``kinframe rhino`` command on a fast emulator."""

from __future__ import annotations


def emulate_options(
    rate: float = 20000, poll_interval: float = 0.0, stall_time: float = 0.05
) -> list[str]:
    """``--emulate`` with the emulator's motors at ``rate`` [steps/s] and quick resets, polling
    every ``poll_interval`` [s], a stall after ``stall_time`` [s] and a 0.3 s read timeout."""
    return [
        "--emulate",
        "--emulator-rate",
        f"{rate:g}",
        "--emulator-args=--reset-time 0.01",
        "--poll-interval",
        f"{poll_interval:g}",
        "--stall-time",
        f"{stall_time:g}",
        "--read-timeout",
        "0.3",
    ]
