"""Items made on first use (reference.qp.made_on_use)."""

from __future__ import annotations

import pytest

from reference.qp.made_on_use import MadeOnUse


class _Squares(MadeOnUse[int]):
    def __init__(self, n: int) -> None:
        self.n, self._made, self.calls = n, {}, []

    def __len__(self) -> int:
        return self.n

    def _make(self, k: int) -> int:
        self.calls.append(k)
        return k * k


def test_each_item_is_made_once_on_first_use_and_indexed_as_a_list():
    squares = _Squares(5)
    assert squares.calls == []
    assert squares[2] == 4 and squares[-1] == 16 and squares[2] == 4
    assert squares.calls == [2, 4]
    assert squares[1:4] == [1, 4, 9] and squares[::-2] == [16, 4, 0]
    assert list(squares) == [0, 1, 4, 9, 16] and sorted(squares.calls) == [0, 1, 2, 3, 4]   # each made once
    assert 9 in squares and squares.index(9) == 3
    for bad in (5, -6):
        with pytest.raises(IndexError):
            squares[bad]
