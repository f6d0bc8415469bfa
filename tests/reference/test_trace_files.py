"""What a trace directory's files look like: integer columns, times without
float noise, files that honour the umask, headers with spaces."""

from __future__ import annotations

import os

import numpy as np
import pytest

import reference
from reference.atomic import write_text_atomic


def _hierarchical_trace(steps: int) -> reference.Trace:
    s = reference.builtin_scenario("apartment")
    return reference.simulate(s, reference.make_controller("hierarchical", s), steps=steps)


def test_leader_is_an_integer_and_times_have_no_float_noise() -> None:
    rows = [r.split(",") for r in reference.trace_files(_hierarchical_trace(112))["states.csv"].splitlines()]
    header, body = rows[0], rows[1:]
    t = {r[header.index("step")]: r[header.index("t")] for r in body}
    assert t["111"] == "11.1" and t["3"] == "0.3"  # k * 0.1 prints 11.100000000000001, 0.30000000000000004
    leaders = [r[header.index("leader")] for r in body]
    assert any(leaders) and all(v == "" or v.lstrip("-").isdigit() for v in leaders)  # 3 or -1, never 3.0


def test_a_header_with_spaces_after_the_commas_is_read(tmp_path) -> None:
    trace = reference.simulate(reference.builtin_scenario("crossing"),
                               reference.make_controller("nominal", reference.builtin_scenario("crossing")), steps=3)
    reference.write_trace(trace, tmp_path / "t")
    states = tmp_path / "t" / "states.csv"
    states.write_text("\n".join(", ".join(line.split(",")) for line in states.read_text().splitlines()) + "\n")
    again = reference.read_trace(tmp_path / "t")
    np.testing.assert_array_equal(again.poses, trace.poses)
    np.testing.assert_array_equal(again.t, trace.t)


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_written_files_and_directories_honour_the_umask(tmp_path, umask) -> None:
    old = os.umask(umask)
    try:
        write_text_atomic(tmp_path / "a.json", "{}")
        reference.write_trace(reference.simulate(reference.builtin_scenario("crossing"), reference.make_controller(
            "nominal", reference.builtin_scenario("crossing")), steps=2), tmp_path / "t")
    finally:
        os.umask(old)
    # as open() and mkdir() would make them, not the 0600 / 0700 of temporary files
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o666 & ~umask
    assert (tmp_path / "t").stat().st_mode & 0o777 == 0o777 & ~umask
    assert (tmp_path / "t" / "states.csv").stat().st_mode & 0o777 == 0o666 & ~umask
