"""The READMEs are a contract: the quick start that CI runs, and every command they show.

Every ``kinframe …`` line of a shell block in README.md and hardware/README.md runs here exactly
as written (``bash -c LINE``, trailing ``# comments`` being comments), in order, in one fresh
folder per block, so that a line may use what an earlier line of its block wrote (the Rhino
journal, the replayed motion). A command that serves until Ctrl-C (``kinframe view``) has its
viewer page fetched once it says it is serving, and then gets Ctrl-C, as a user at a terminal
would do. The few lines that are not run, or that cannot succeed on a machine without the arm,
are listed below with why.
"""

from __future__ import annotations

import os
import re
import selectors
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "hardware/README.md")

#: Shell lines of the READMEs that are not kinframe commands, and where they are covered.
NOT_RUN = {
    "pip install . && kinframe ik planar_2r --target 1.2 0.8 --all": (
        "installs kinframe: tests/test_installed.py makes that install and runs its command"
    ),
    'pip install -e ".[test]" && python -m pytest': "the test suite itself (CI runs it verbatim)",
    "pip install 'kinframe[hardware]'": "an install (pyserial), done by the test extra",
}

#: Commands that cannot succeed without the hardware they name: exit code, error, and why.
EXPECTED_FAILURES = {
    "kinframe rhino home   --port /dev/ttyUSB0 --journal rhino.jsonl": (
        2,
        "kinframe: error: /dev/ttyUSB0: cannot open the port",
        "drives a real arm on /dev/ttyUSB0: without one, a one-line error naming the port",
    ),
}

#: What ``kinframe view`` prints once its server holds the scene; Ctrl-C then stops it.
SERVING = "serving; press Ctrl-C to stop"
COMMAND_TIMEOUT = 300.0  # [s] a bound for a hung command, far above any command's run


def shell_blocks(doc: str) -> list[list[str]]:
    """The lines of each ```bash block of ``doc``, without comments and blank lines."""
    text = (ROOT / doc).read_text(encoding="utf-8")
    blocks = []
    for language, body in re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
        if language in ("bash", "sh"):
            lines = (re.sub(r"(^|\s)#.*$", "", line).rstrip() for line in body.splitlines())
            blocks.append([line for line in lines if line])
    return blocks


def quick_start_commands() -> list[str]:
    return shell_blocks("README.md")[0]


def _commands() -> list[tuple[str, int, int, str]]:
    """(doc, block, position among the block's commands, command) for every kinframe line."""
    out = []
    for doc in DOCS:
        for b, lines in enumerate(shell_blocks(doc)):
            commands = [line for line in lines if line.startswith("kinframe ")]
            out += [(doc, b, i, command) for i, command in enumerate(commands)]
    return out


COMMANDS = _commands()


def test_quick_start_is_two_commands():
    commands = quick_start_commands()
    assert len(commands) == 2, commands
    install_and_solve, install_and_test = commands
    assert install_and_solve.startswith("pip install ") and "kinframe " in install_and_solve
    assert "[test]" in install_and_test and "pytest" in install_and_test


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text()
    assert quick_start_commands()[1] in ci.splitlines()


def test_every_shell_line_is_run_or_says_why_not():
    lines = [line for doc in DOCS for block in shell_blocks(doc) for line in block]
    ignored = [line for line in lines if not line.startswith("kinframe ") and line not in NOT_RUN]
    assert ignored == [], "run these README lines here, or say in NOT_RUN why not"
    # Square brackets are not shell: a README command is a real one, options spelled out.
    assert [line for line in lines if re.search(r"\s\[--", line)] == []
    stale = set(NOT_RUN) - set(lines) | set(EXPECTED_FAILURES) - set(lines)
    assert stale == set(), "entries for lines no README has any more"
    assert len(COMMANDS) >= 20


@dataclass(frozen=True)
class Ran:
    """One README command's outcome."""

    code: int
    out: str
    err: str
    page: int | None  # HTTP status of the viewer page, for a command that served one


class BlockRunner:
    """Runs each block's commands in order, once, in one fresh folder per block."""

    def __init__(self, base: Path) -> None:
        self.base = base
        self.results: dict[tuple[str, int], list[Ran]] = {}

    def result(self, doc: str, block: int, index: int) -> Ran:
        commands = [c for d, b, _i, c in COMMANDS if (d, b) == (doc, block)]
        folder = self.base / f"{doc.replace('/', '_')}_{block}"
        folder.mkdir(exist_ok=True)
        done = self.results.setdefault((doc, block), [])
        while len(done) <= index:
            done.append(_run(commands[len(done)], folder))
        return done[index]


@pytest.fixture(scope="module")
def runner(tmp_path_factory) -> BlockRunner:
    return BlockRunner(tmp_path_factory.mktemp("readme"))


@pytest.mark.parametrize(
    ("doc", "block", "index", "command"), COMMANDS, ids=[f"{d}:{c}" for d, _b, _i, c in COMMANDS]
)
def test_readme_command_runs_as_written(runner, doc, block, index, command):
    code, error, why = EXPECTED_FAILURES.get(command, (0, "", ""))
    if code and Path("/dev/ttyUSB0").exists():
        pytest.skip("a serial device is on /dev/ttyUSB0: the tests never drive real hardware")
    ran = runner.result(doc, block, index)
    assert "Traceback" not in ran.err, ran.err
    assert ran.code == code, f"{command}: exit {ran.code}, expected {code} {why}\n{ran.err}"
    if code:
        assert len(ran.err.strip().splitlines()) == 1, ran.err
        assert ran.err.startswith(error), ran.err
    if SERVING in ran.out:  # a viewer: it served its page, then stopped at Ctrl-C
        assert ran.page == 200
        assert ran.err.strip().endswith("stopped")


def _run(command: str, cwd: Path) -> Ran:
    """``bash -c command`` in ``cwd``; once it says it serves, its page is read, then Ctrl-C."""
    env = dict(os.environ)
    # The kinframe next to this interpreter, whether or not its environment is activated.
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    with tempfile.TemporaryFile() as stderr:
        proc = subprocess.Popen(
            ["/bin/bash", "-c", command],
            cwd=cwd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=stderr,
            start_new_session=True,  # its own process group, like a terminal's foreground job
        )
        out, page = b"", None
        deadline = time.monotonic() + COMMAND_TIMEOUT
        try:
            with selectors.DefaultSelector() as sel:
                sel.register(proc.stdout, selectors.EVENT_READ)
                while True:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        pytest.fail(f"{command!r} still running after {COMMAND_TIMEOUT:g} s")
                    if not sel.select(left):
                        continue
                    chunk = os.read(proc.stdout.fileno(), 65536)
                    if not chunk:
                        break
                    out += chunk
                    if page is None and SERVING.encode() in out:
                        page = _page_status(out.decode("utf-8", "replace"))
                        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole job
            code = proc.wait(30)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)
            proc.stdout.close()
        stderr.seek(0)
        err = stderr.read().decode("utf-8", "replace")
    return Ran(code, out.decode("utf-8", "replace"), err, page)


def _page_status(out: str) -> int:
    """HTTP status of the viewer page whose URL ``out`` printed (0 when it cannot be read)."""
    found = re.search(r"viewer at (http://\S+)", out)
    if found is None:
        return 0
    try:
        with urllib.request.urlopen(found.group(1), timeout=30) as page:
            return page.status
    except OSError:
        return 0


def test_the_python_api_example_runs_as_written(tmp_path, monkeypatch):
    """The README's Python block, executed as a user pastes it (from another folder)."""
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "README.md has no python block"
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        namespace: dict = {}
        exec(compile(block, "README.md", "exec"), namespace)
    solo = namespace["solo"]
    assert solo.value_names[:6] == [
        f"root_joint.{s}" for s in ("x", "y", "z", "roll", "pitch", "yaw")
    ]
