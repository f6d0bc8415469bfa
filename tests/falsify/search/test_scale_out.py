"""docs/scale-out.md as written: a Dask scheduler and two workers started as
separate processes on 127.0.0.1, and a small campaign run through them."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
PLUGIN = '''
import os
import reference

def make(scenario):
    """The nominal controller, leaving a mark of the process that built it."""
    with open(os.environ["MARKS"], "a") as f:
        f.write(os.environ.get("ROLE", "?") + "\\n")
    return reference.make_controller("nominal", scenario)
'''


def _dask() -> str:
    found = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if found is None:
        pytest.skip("the dask command line is not installed (pip install '.[dask]')")
    return found


def _wait_for(path: Path, processes: list[subprocess.Popen], limit: float = 120.0) -> dict:
    """The scheduler file's contents once written (a wait, not a timing assertion)."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size:
            return json.loads(path.read_text())
        assert all(p.poll() is None for p in processes), "a Dask process exited early"
        time.sleep(0.2)
    raise AssertionError(f"the scheduler did not write {path} within {limit} s")


@pytest.mark.slow
def test_a_campaign_runs_on_a_dask_scheduler_and_workers(tmp_path) -> None:
    dask = _dask()
    plugins = tmp_path / "plugins"
    plugins.mkdir()
    (plugins / "marked_plugin.py").write_text(PLUGIN)
    marks = tmp_path / "marks.txt"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(plugins)]), "MARKS": str(marks)}
    scheduler_file = tmp_path / "scheduler.json"
    processes = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                   "--scheduler-file", str(scheduler_file)], env=env, cwd=tmp_path,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        address = _wait_for(scheduler_file, processes)["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for _ in range(2):
            processes.append(subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1",
                                               "--no-dashboard", "--local-directory", str(tmp_path / "work")],
                                              env={**env, "ROLE": "worker"}, cwd=tmp_path,
                                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
        out = tmp_path / "campaign"
        result = subprocess.run([sys.executable, "-m", "falsify", "search", "--controller", "marked_plugin:make",
                                 "--family", "open-field", "--budget", "4", "--shard-size", "1", "--engine",
                                 "hypothesis", "--steps", "20", "--no-confirm", "--no-shrink", "--dask", address,
                                 "--out", str(out), "--quiet"], env={**env, "ROLE": "client"}, capture_output=True,
                                text=True, timeout=600)
        assert result.returncode in (0, 1), result.stderr
        summary = json.loads((out / "summary.json").read_text())
        assert summary["shards"] == {"total": 4, "done": 4}
        assert summary["runs"] >= 4
        built_by = marks.read_text().split()
        assert set(built_by) == {"worker"} and len(built_by) >= summary["runs"]
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in processes:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
