"""Wall time of the NumPy and the compiled assembly of QP (3) on closed-loop problems.

Run from the repository root with the project's Python::

    python tools/bench_compiled_assembly.py                    # narrow, 30 steps
    python tools/bench_compiled_assembly.py --scenario crossing --steps 50

The problems are those the hierarchical controller (OSQP build) solves in a
closed-loop run of a built-in scenario.  Both assemblies are timed on the
padding the OSQP build would use for the whole run, for one problem at a
time (K = 1) and for a whole step.  The compile time is measured on an empty
numba cache (a temporary cache directory), so it is the one-off cost of a
fresh machine; later runs load the kernel from the on-disk cache.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


class _Recorder:
    """A local-QP solver that records the problems of every step, then delegates."""

    def __init__(self, inner):
        self.inner = inner
        self.steps = []

    def solve_many(self, problems):
        self.steps.append(list(problems))
        return self.inner.solve_many(problems)

    def solve(self, problem):
        return self.inner.solve(problem)

    def __getattr__(self, name):
        return getattr(self.inner, name)


def _harvest(name: str, steps: int):
    import reference
    from falsify.controllers import ControllerSpec

    scenario = reference.builtin_scenario(name)
    controller = ControllerSpec("hierarchical", "osqp").build(scenario)
    controller.solver = recorder = _Recorder(controller.solver)
    reference.simulate(scenario, controller, steps=steps)
    return recorder.steps


def _median_time(fn, cases, repetitions: int) -> float:
    """Median wall time (s) of ``fn(case)``, cycling through ``cases``."""
    times = []
    for i in range(repetitions):
        case = cases[i % len(cases)]
        t0 = time.perf_counter()
        fn(case)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="narrow")
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--repetitions", type=int, default=3000)
    args = parser.parse_args(argv)

    cache = tempfile.TemporaryDirectory()
    os.environ["NUMBA_CACHE_DIR"] = cache.name           # before numba is imported: compile from scratch

    from reference.qp.osqp_assembly import assemble, padding_for

    steps = _harvest(args.scenario, args.steps)
    problems = [p for step in steps for p in step]
    bounded = any(math.isfinite(p.params.alpha_min) or math.isfinite(p.params.alpha_max) for p in problems)
    padding = padding_for(max(p.n_obstacles for p in problems), max(p.n_neighbours for p in problems),
                          max(p.n_connected for p in problems), bounded)
    sizes = sorted({len(step) for step in steps})
    print(f"scenario {args.scenario}, hierarchical[osqp], {len(steps)} steps: {len(problems)} problems, "
          f"K per step {sizes}, {padding}")

    t0 = time.perf_counter()
    from reference.qp.compiled.assembly import assemble_compiled
    t1 = time.perf_counter()
    assemble_compiled(steps[0], padding)
    t2 = time.perf_counter()
    print(f"import of the compiled module (numba): {t1 - t0:.2f} s")
    print(f"compile (first call, empty cache): {t2 - t1:.2f} s")
    assemble(steps[0], padding)

    singles = [[p] for p in problems]
    rows = (("K = 1", singles, args.repetitions), (f"K = {max(sizes)} (a step)", steps, max(1, args.repetitions // 4)))
    for label, cases, reps in rows:
        t_np = _median_time(lambda c: assemble(c, padding), cases, reps)
        t_nb = _median_time(lambda c: assemble_compiled(c, padding), cases, reps)
        print(f"{label:16s} assemble {t_np * 1e6:8.1f} us   assemble_compiled {t_nb * 1e6:8.1f} us   "
              f"ratio {t_np / t_nb:5.1f}x   ({reps} repetitions each)")
    cache.cleanup()


if __name__ == "__main__":
    main()
