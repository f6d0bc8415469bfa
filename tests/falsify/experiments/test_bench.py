"""``falsify bench`` (falsify.experiments.bench, falsify.commands.bench): a tiny run, the
output's shape and the JSON; speed itself is never asserted."""

from __future__ import annotations

import json

import pytest

from falsify.cli import main
from falsify.experiments import bench, grid, throughput


def test_help_lists_every_option(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for option in ("--quick", "--scenario", "--solver", "--controller", "--steps", "--cvxpy-steps", "--scaling",
                   "--throughput", "--json"):
        assert option in out


def test_tiny_run_prints_the_tables_and_writes_json(tmp_path, capsys):
    path = tmp_path / "bench.json"
    code = main(["bench", "--scenario", "apartment", "--controller", "cbfqp", "--solver", "cvxpy", "--solver", "osqp",
                 "--solver", "osqp-naive", "--steps", "3", "--cvxpy-steps", "1", "--scaling", "24", "--throughput", "0",
                 "--json", str(path), "--quiet"])
    assert code == 0
    out = capsys.readouterr().out
    assert "machine:" in out and "cores" in out
    assert "paper Table I: 9200 us per agent-step (CBF-QP)" in out
    assert "scaling:" in out
    data = json.loads(path.read_text())
    assert data["schema"] == "bench/1"
    assert {r["solver"] for r in data["loops"]} == {"cvxpy", "osqp", "osqp-naive"}
    assert data["scaling"][0]["agents"] == 24
    loops = {r["solver"]: r for r in data["loops"]}
    assert loops["osqp"]["hot_started"] > 0 and loops["osqp-naive"]["hot_started"] == 0
    assert "hot-started" in out
    assert data["machine"]["nproc"] >= 1
    # the OSQP build's kernel was made ready before the loops, and said so on its own line
    assert data["compile_seconds"] > 0 and data["throughput"] == []
    assert f"compiled kernel ready in {data['compile_seconds']:.1f} s before the loops" in out
    assert "campaign throughput" not in out


def test_bad_usage_exits_2(capsys):
    assert main(["bench", "--controller", "nominal", "--quiet"]) == 2
    assert main(["bench", "--steps", "0", "--quiet"]) == 2
    assert main(["bench", "--throughput", "-1", "--quiet"]) == 2


def test_the_campaign_throughput_counts_scenarios_per_cpu_minute():
    short = throughput.Campaign(steps=4)
    run = throughput.run_throughput("osqp", 2, campaign=short)
    assert (run.solver, run.scenarios, run.steps) == ("osqp", 2, 8)
    assert 0 < run.cpu_seconds and run.per_minute == pytest.approx(120.0 / run.cpu_seconds)


@pytest.mark.parametrize("n", [24, 100, 1000])
def test_generated_scenarios_are_valid_at_fixed_density(n):
    s = grid.grid_scenario(n)
    assert s.n_agents == n
    span = s.starts[:, :2].max(axis=0) - s.starts[:, :2].min(axis=0)
    density = n / ((span[0] + 0.6) * (span[1] + 0.6))
    assert 2.0 < density < 3.5
