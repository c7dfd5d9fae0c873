"""kinframe as a user gets it: ``pip install .`` (not editable), then run from the checkout.

The source tree has no compiled ``kinframe._native`` (a fresh clone never has one), so any
Python subprocess that puts the current folder first on ``sys.path`` imports the source tree
instead of the installed package and fails. The module fixture builds a wheel of a copy of the
repository (the files git knows, without any compiled module) into a fresh virtual environment
that reuses this environment's dependencies but not its kinframe, once for the whole module.
"""

from __future__ import annotations

import os
import selectors
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import pytest

from kinframe._launch import python_module_command

ROOT = Path(__file__).resolve().parents[1]
BIN = "Scripts" if os.name == "nt" else "bin"


@dataclass(frozen=True)
class Install:
    """A non-editable install of the repository and the source checkout it came from."""

    checkout: Path
    venv: Path
    env: dict[str, str]

    @property
    def kinframe(self) -> str:
        return str(self.venv / BIN / "kinframe")

    def python(self, code: str, cwd: Path) -> subprocess.CompletedProcess:
        return self._run([str(self.venv / BIN / "python"), "-c", code], cwd)

    def run_kinframe(self, *argv: str, cwd: Path, timeout: float = 120) -> str:
        """The output of the installed ``kinframe *argv`` run in ``cwd``, which must succeed
        without a traceback."""
        result = self._run([self.kinframe, *argv], cwd, timeout)
        assert result.returncode == 0, result.stderr
        assert "Traceback" not in result.stderr
        return result.stdout

    def _run(
        self, command: list[str], cwd: Path, timeout: float = 120
    ) -> subprocess.CompletedProcess:
        return subprocess.run(
            command, cwd=cwd, env=self.env, capture_output=True, text=True, timeout=timeout
        )


def _repository_files() -> list[str]:
    """Every file of the work tree that git tracks or would track (not ignored ones)."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs a git checkout of kinframe (the files to install)")
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    return [name for name in listed.split("\0") if name and (ROOT / name).is_file()]


def _dependency_paths() -> list[str]:
    """This interpreter's import folders that hold dependencies but no kinframe or
    kinframe_hardware.

    Listed in the new environment's ``.pth`` as plain paths, so that no ``.pth`` of this
    environment runs there: an editable kinframe installs an import hook from one, and that
    hook would supply the compiled module the checkout lacks, hiding the very failure tested.
    """
    paths = []
    for entry in sys.path:
        folder = Path(entry or os.curdir).resolve()
        if not folder.is_dir() or folder == ROOT:
            continue
        if (folder / "kinframe").exists() or (folder / "kinframe_hardware").exists():
            continue
        paths.append(str(folder))
    return list(dict.fromkeys(paths))


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Install:
    base = tmp_path_factory.mktemp("installed")
    checkout = base / "kinframe"
    for name in _repository_files():
        target = checkout / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, target)
    assert not list(checkout.glob("kinframe/**/*.so")), "the copy must be a fresh clone"

    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env["PATH"] = f"{venv / BIN}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(venv)
    # `pip install .` as the README says, from the checkout; --no-deps because the
    # dependencies come from this environment (below), so nothing else is downloaded.
    built = subprocess.run(
        [str(venv / BIN / "python"), "-m", "pip", "install", "-q", "--no-deps", "."],
        cwd=checkout,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert built.returncode == 0, built.stdout + built.stderr
    # After the build: its isolated environment must not see this environment's setuptools.
    site_packages = subprocess.run(
        [
            str(venv / BIN / "python"),
            "-c",
            "import sysconfig; print(sysconfig.get_path('purelib'))",
        ],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    (Path(site_packages) / "_kinframe_test_dependencies.pth").write_text(
        "\n".join(_dependency_paths()) + "\n"
    )
    install = Install(checkout, venv, env)

    # The setup reproduces the user's: away from the checkout everything comes from the
    # install, and a child with the checkout first on sys.path cannot import kinframe._native.
    probe = (
        "import kinframe, kinframe._native, kinframe_hardware, pinocchio; print(kinframe.__file__)"
    )
    elsewhere = install.python(probe, cwd=base)
    assert elsewhere.returncode == 0, elsewhere.stderr
    assert Path(elsewhere.stdout.strip()).is_relative_to(venv)
    shadowed = install.python("import kinframe._native", cwd=checkout)
    assert "No module named 'kinframe._native'" in shadowed.stderr
    return install


def _folders(install: Install, tmp_path: Path) -> dict[str, Path]:
    return {"the checkout": install.checkout, "another folder": tmp_path}


@pytest.mark.parametrize("where", ["the checkout", "another folder"])
def test_view_serves_its_scene_after_a_plain_install(installed, tmp_path, where):
    stderr = tempfile.TemporaryFile()
    proc = subprocess.Popen(
        [installed.kinframe, "view", "planar_2r"],
        cwd=_folders(installed, tmp_path)[where],
        env=installed.env,
        stdout=subprocess.PIPE,
        stderr=stderr,
        start_new_session=True,
    )
    try:
        lines = _lines_until(proc, "serving; press Ctrl-C to stop", timeout=120)
        url = next(line.split(" at ", 1)[1] for line in lines if " viewer at " in line)
        with urllib.request.urlopen(url, timeout=10) as page:  # the server's own process
            assert page.status == 200
        proc.send_signal(signal.SIGINT)  # Ctrl-C: kinframe stops its server and exits
        assert proc.wait(30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
        proc.stdout.close()
    with stderr:
        stderr.seek(0)
        err = stderr.read().decode()
    assert "Traceback" not in err and "error" not in err, err
    assert err.strip() == "stopped"


@pytest.mark.parametrize("where", ["the checkout", "another folder"])
def test_rhino_status_on_the_emulator_after_a_plain_install(installed, tmp_path, where):
    out = installed.run_kinframe(
        "rhino", "status", "--emulate", cwd=_folders(installed, tmp_path)[where]
    )
    assert "counts: F=0 E=0 D=0 C=0 B=0 A=0  (NOT homed: from power-up)" in out


def test_a_plain_install_has_no_top_level_hardware_package(installed, tmp_path):
    # hardware/ installs as kinframe_hardware: `hardware` is a name many projects use.
    result = installed.python("import hardware", cwd=tmp_path)
    assert "No module named 'hardware'" in result.stderr


def test_the_quick_start_command_after_a_plain_install(installed):
    # README: `pip install . && kinframe ik planar_2r --target 1.2 0.8 --all`, from the checkout.
    installed.run_kinframe(
        "ik", "planar_2r", "--target", "1.2", "0.8", "--all", cwd=installed.checkout
    )


def test_worker_processes_after_a_plain_install(installed):
    # multiprocessing's "spawn" workers start with the current folder on sys.path too, until
    # they take the parent's sys.path: from the checkout they must still find the install.
    build = ["offline", "build", "utah_mit_finger", "--out", "finger.npz", "--no-progress"]
    out = installed.run_kinframe(
        *build, "--workers", "2", "--samples", "20000", cwd=installed.checkout, timeout=300
    )
    assert "20,000 samples" in out


@pytest.mark.parametrize("module", ["kinframe.viz.server", "kinframe_hardware.emulator"])
def test_subprocesses_import_this_kinframe_whatever_their_folder(tmp_path, module):
    # A folder whose kinframe and kinframe_hardware packages break on import, like a checkout
    # without its compiled module: the launched module must still come from where this process
    # got it.
    for package in ("kinframe", "kinframe_hardware"):
        (tmp_path / package).mkdir()
        (tmp_path / package / "__init__.py").write_text("raise ImportError('shadowed')\n")
    command = python_module_command(module, "--help")
    result = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: python -m")
    # ... and without -m's current folder, so a PYTHONSAFEPATH environment changes nothing.
    env = {**os.environ, "PYTHONSAFEPATH": "1"}
    again = subprocess.run(
        command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120
    )
    assert again.returncode == 0, again.stderr
    assert again.stdout == result.stdout


def _lines_until(proc: subprocess.Popen, marker: str, timeout: float) -> list[str]:
    """Standard output lines up to the one containing ``marker`` (fails on exit or timeout)."""
    lines: list[str] = []
    buffer = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        while True:
            left = deadline - time.monotonic()
            assert left > 0 and sel.select(left), f"no {marker!r} line: {lines}"
            chunk = os.read(proc.stdout.fileno(), 4096)
            assert chunk, f"exited with {proc.wait(10)} before {marker!r}: {lines}"
            buffer += chunk
            *complete, buffer = buffer.split(b"\n")
            lines += [raw.decode() for raw in complete]
            if any(marker in line for line in lines):
                return lines
