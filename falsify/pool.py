"""A spawned process pool that runs plain-data jobs and hands each result back as it finishes."""

from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any, Callable, Iterable

from .threads import one_blas_thread

__all__ = ["run_pool"]


def run_pool(function: Callable[[Any], Any], jobs: Iterable[Any], workers: int, finish: Callable[[Any], None]) -> None:
    """``finish(function(job))`` for every job, on ``workers`` spawned processes with one BLAS thread each.

    ``function`` must be a top-level function of plain data (the workers import it); at most
    ``2 * workers`` jobs are queued at a time, and results arrive in the order they finish.
    """
    with one_blas_thread(), ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        queue, running = list(jobs), set()  # type: list, set[Future]
        while queue or running:
            while queue and len(running) < 2 * workers:
                running.add(pool.submit(function, queue.pop(0)))
            finished, running = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                finish(future.result())
