#!/usr/bin/env python3
"""Set up a local environment and run the suite: needs nothing but Python 3.11+.

    python3 bootstrap.py main    # install, then run the main job on the built-in default
    python3 bootstrap.py test    # install, then run the whole test suite

Both create ``.venv`` beside this file (once; again when ``pyproject.toml``
changes) and install the project with its test dependencies into it.
Arguments after the task name are passed on (to ``falsify`` or ``pytest``).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
STAMP = VENV / ".installed"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PYTHON = BIN / ("python.exe" if os.name == "nt" else "python")

# The default falsification campaign against the hierarchical controller:
# every scenario family, every property, counterexamples confirmed by the
# cvxpy reference.  Rerunning it resumes (or re-reports) runs/main.
MAIN_JOB = ["falsify", "search", "--controller", "hierarchical", "--budget", "100", "--shard-size", "5", "--steps", "200",
            "--out", "runs/main"]
TEST_JOB = ["pytest", "-n", "2", "-p", "no:cacheprovider"]


def _fingerprint() -> str:
    return hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()


def ensure_environment() -> None:
    """Create ``.venv`` and install the project into it unless already current."""
    if sys.version_info < (3, 11):
        sys.exit(f"bootstrap: Python 3.11 or newer is needed, this is {sys.version.split()[0]}")
    if not PYTHON.exists():
        print(f"bootstrap: creating {VENV.name}", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    if STAMP.exists() and STAMP.read_text() == _fingerprint():
        return
    print("bootstrap: installing the suite and its dependencies (a few minutes the first time)", flush=True)
    subprocess.run([str(PYTHON), "-m", "pip", "install", "--quiet", "--upgrade", "pip"], check=True)
    subprocess.run([str(PYTHON), "-m", "pip", "install", "--quiet", "-e", f"{ROOT}[dev]"], check=True)
    STAMP.write_text(_fingerprint())


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in ("main", "test"):
        print(__doc__.strip())
        return 2
    ensure_environment()
    # the OSQP build's compiled kernel, into numba's on-disk cache: once here, not in every worker
    subprocess.run([str(PYTHON), "-m", "reference.qp.compiled"], cwd=ROOT, check=True)
    task, extra = argv[0], argv[1:]
    env = dict(os.environ)
    if task == "test":
        env.setdefault("HYPOTHESIS_PROFILE", "ci")
        command = [str(BIN / TEST_JOB[0]), *TEST_JOB[1:], *extra]
    else:
        command = [str(BIN / MAIN_JOB[0]), *MAIN_JOB[1:], *extra]
    print("bootstrap: running " + " ".join([Path(command[0]).name, *command[1:]]), flush=True)
    return subprocess.run(command, cwd=ROOT, env=env).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
