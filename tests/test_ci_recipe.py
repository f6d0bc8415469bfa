"""The CI recipe of ``examples/ci`` as written: the commands of the GitHub and
GitLab jobs, run on a copy of the repository in a fresh environment,
offline, install the suite from source, gate the example candidate and leave
the JUnit file those CI systems read where their configurations look."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "examples" / "ci"
SKIP = shutil.ignore_patterns(".git", ".venv", "__pycache__", ".pytest_cache", "*.egg-info", "build", "runs")


def github_commands() -> list[str]:
    workflow = yaml.safe_load((CI / "github-actions.yml").read_text())
    return [step["run"] for step in workflow["jobs"]["gate"]["steps"] if "run" in step]


def gitlab_commands() -> list[str]:
    return list(yaml.safe_load((CI / "gitlab-ci.yml").read_text())["gate"]["script"])


def test_both_ci_systems_run_the_same_commands_and_keep_the_junit_file() -> None:
    assert github_commands() == gitlab_commands() == ["sh examples/ci/gate.sh"]
    steps = yaml.safe_load((CI / "github-actions.yml").read_text())["jobs"]["gate"]["steps"]
    published = {s["uses"].split("@")[0]: s["with"] for s in steps if "uses" in s and "with" in s}
    assert published["mikepenz/action-junit-report"]["report_paths"] == "gate-report/junit.xml"
    assert published["actions/upload-artifact"]["path"] == "gate-report/"
    artifacts = yaml.safe_load((CI / "gitlab-ci.yml").read_text())["gate"]["artifacts"]
    assert artifacts["reports"]["junit"] == "gate-report/junit.xml" and artifacts["when"] == "always"


def _environment(where: Path) -> Path:
    """A fresh virtual environment that finds the suite's dependencies (those
    of this interpreter) offline, but not the suite itself."""
    view = where / "dependencies"
    view.mkdir()
    for site in {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}:
        for entry in Path(site).iterdir():
            if "cbf_deadlock_falsify" not in entry.name and not (view / entry.name).exists():
                (view / entry.name).symlink_to(entry)
    env_dir = where / "env"
    venv.create(env_dir, with_pip=False, symlinks=True)
    site = Path(sysconfig.get_path("purelib", vars={"base": str(env_dir), "platbase": str(env_dir)}))
    (site / "dependencies.pth").write_text(f"{view}\n")
    return env_dir / ("Scripts" if os.name == "nt" else "bin")


@pytest.mark.slow
def test_the_recipe_installs_from_source_gates_and_publishes_junit(tmp_path) -> None:
    if shutil.which("sh") is None:
        pytest.skip("no POSIX shell")
    repo = tmp_path / "repo"
    shutil.copytree(ROOT, repo, ignore=SKIP)
    bin_dir = _environment(tmp_path)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env.update(PATH=f"{bin_dir}{os.pathsep}{env.get('PATH', '')}", PIP_NO_INDEX="1", PIP_NO_BUILD_ISOLATION="0",
               PIP_DISABLE_PIP_VERSION_CHECK="1")
    for command in github_commands():
        result = subprocess.run(["sh", "-c", command], cwd=repo, env=env, capture_output=True, text=True, timeout=1800)
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    where = subprocess.run([str(bin_dir / "python"), "-c", "import falsify; print(falsify.__file__)"], cwd=tmp_path,
                           env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert Path(where).is_relative_to(tmp_path / "env"), where  # installed from the copy, not this checkout
    report = repo / "gate-report"
    root = ET.parse(report / "junit.xml").getroot()
    tests = {s.get("name"): int(s.get("tests")) for s in root.iter("testsuite")}
    entries = len(json.loads((repo / "falsify" / "corpus" / "manifest.json").read_text())["entries"])
    # one test case per corpus entry and generated scenario (--budget 2 in the recipe) in each check
    assert root.tag == "testsuites" and tests == {"corpus": entries, "conformance": entries + 2,
                                                  "differential.closed-loop": 2, "properties": 2,
                                                  "containment": entries + 2}
    assert root.get("failures") == "0" and root.get("errors") == "0"
    assert (report / "report.html").exists() and (report / "summary.json").exists()
