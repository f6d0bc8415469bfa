"""A sequence whose items are made from step-wide arrays the first time they are asked for.

:class:`~reference.qp.step_problems.StepProblems` (a step's QP instances)
and :class:`~reference.qp.step_solutions.StepSolutions` (their answers) keep
whole-step arrays for the readers that take them as they are, and hand out
one record per agent only to the readers that index or iterate.
"""

from __future__ import annotations

from typing import Iterator, Sequence, TypeVar, overload

__all__ = ["MadeOnUse"]

T = TypeVar("T")


class MadeOnUse(Sequence[T]):
    """Item k is ``self._make(k)``, made on first use and kept in ``self._made`` (a dict the subclass holds).

    Indexed as a list: negative indices count from the end, a slice gives a
    list, an index out of range raises IndexError.
    """

    _made: dict[int, T]

    def _make(self, k: int) -> T:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    @overload
    def __getitem__(self, k: int) -> T: ...

    @overload
    def __getitem__(self, k: slice) -> list[T]: ...

    def __getitem__(self, k: int | slice) -> T | list[T]:
        if isinstance(k, slice):
            return [self[i] for i in range(len(self))[k]]
        i = range(len(self))[k]           # an IndexError out of range, negative indices as for a list
        made = self._made.get(i)
        if made is None:
            made = self._made[i] = self._make(i)
        return made

    def __iter__(self) -> Iterator[T]:
        return (self[k] for k in range(len(self)))
