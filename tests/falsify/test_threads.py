import os

import pytest

from falsify.threads import THREAD_VARIABLES, default_one_blas_thread, one_blas_thread


def test_the_variables_are_one_inside_and_restored_after(monkeypatch) -> None:
    monkeypatch.setenv("OMP_NUM_THREADS", "4")
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "2")
    with one_blas_thread():
        assert [os.environ[name] for name in THREAD_VARIABLES] == ["1", "1", "1"]
    assert os.environ["OMP_NUM_THREADS"] == "4" and os.environ["MKL_NUM_THREADS"] == "2"
    assert "OPENBLAS_NUM_THREADS" not in os.environ


def test_they_are_restored_when_the_block_raises(monkeypatch) -> None:
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    with pytest.raises(RuntimeError), one_blas_thread():
        raise RuntimeError("a worker failed")
    assert os.environ["OMP_NUM_THREADS"] == "3"


def test_a_worker_keeps_what_the_user_set(monkeypatch) -> None:
    monkeypatch.setenv("OMP_NUM_THREADS", "8")
    for name in THREAD_VARIABLES[1:]:
        monkeypatch.delenv(name, raising=False)
    default_one_blas_thread()
    assert [os.environ[name] for name in THREAD_VARIABLES] == ["8", "1", "1"]
