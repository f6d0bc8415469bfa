"""Near-tie bookkeeping of the reference's discrete decisions (reference.decisions, A37)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reference.decisions import DecisionKind, DecisionLog, DecisionRecord, TieTolerances

K = DecisionKind.NEIGHBOUR


def test_a_test_far_from_its_bound_is_not_recorded_and_cannot_be_forced():
    log = DecisionLog(forced={(K.value, (0, 1), "within"): False})
    assert log.test(K, (0, 1), "within", 1.6, "<=", 1.7) is True
    assert log.records == []


def test_a_test_within_epsilon_is_a_near_tie_with_the_other_outcome_as_alternative():
    log = DecisionLog(TieTolerances(relative=1e-9))
    eps = 1e-9 * (1 + 1.7)
    assert log.test(K, (0, 1), "within", 1.7 + 0.5 * eps, "<=", 1.7) is False
    (r,) = log.records
    assert r.near_tie and r.chosen is False and r.alternatives == (True,)
    assert r.margin == pytest.approx(0.5 * eps, rel=1e-6) and r.epsilon == pytest.approx(eps)


def test_a_forced_branch_is_taken_only_at_a_near_tie():
    key = (K.value, (0, 1), "within")
    log = DecisionLog(forced={key: False})
    assert log.test(K, (0, 1), "within", 1.7, "<=", 1.7) is False  # exactly on the boundary: tied
    (r,) = log.records
    assert r.forced and r.chosen is False and r.alternatives == (True,)
    # one micrometre inside is no tie: the rule decides, whatever was asked
    log = DecisionLog(forced={key: False})
    assert log.test(K, (0, 1), "within", 1.7 - 1e-6, "<=", 1.7) is True


def test_the_boundary_belongs_to_the_relation():
    log = DecisionLog(TieTolerances(relative=0.0))
    assert log.test(K, (0,), "t", 1.0, "<=", 1.0) is True
    assert log.test(K, (1,), "t", 1.0, "<", 1.0) is False
    assert log.test(K, (2,), "t", 1.0, ">=", 1.0) is True
    assert log.test(K, (3,), "t", 1.0, ">", 1.0) is False
    assert all(r.near_tie for r in log.records)  # margin 0 <= epsilon 0


def test_test_many_records_only_the_near_ties_and_applies_forced_branches():
    subjects = np.array([[0, 1], [0, 2], [1, 2]])
    values = np.array([1.0, 1.7, 1.7 + 1e-3])
    log = DecisionLog(forced={(K.value, (0, 2), "within"): False})
    out = log.test_many(K, subjects, "within", values, "<=", 1.7)
    assert out.tolist() == [True, False, False]
    assert [r.subject for r in log.records] == [(0, 2)]
    assert log.records[0].forced


def test_choose_takes_the_best_score_and_ties_to_the_earliest_option():
    log = DecisionLog()
    assert log.choose(DecisionKind.LEADER, (0,), "argmin", [3, 5, 7], [2.0, 1.0, 1.0]) == 5
    (r,) = log.records
    assert r.alternatives == (7,) and r.margin == 0.0
    assert log.choose(DecisionKind.AUCTION_WINNER, (0,), "argmax", [1, 2], [0.5, 0.9], best="max") == 2


def test_choose_ties_by_the_sum_of_the_score_uncertainties():
    # scores 1.000 and 1.029 with half-widths 0.01 and 0.02: gap 0.029 <= 0.03 -> tied
    log = DecisionLog()
    log.choose(DecisionKind.LEADER, (0,), "argmin", ["a", "b"], [1.000, 1.029], uncertainty=[0.01, 0.02])
    assert log.records[0].alternatives == ("b",)
    assert log.records[0].epsilon == pytest.approx(0.03)
    log = DecisionLog()
    log.choose(DecisionKind.LEADER, (1,), "argmin", ["a", "b"], [1.00, 1.031], uncertainty=[0.01, 0.02])
    assert log.records[0].alternatives == () and log.records[0].margin == pytest.approx(0.031)


def test_a_forced_choice_must_be_one_of_the_tied_options():
    key = (DecisionKind.LEADER.value, (0,), "argmin")
    log = DecisionLog(forced={key: "c"})
    assert log.choose(DecisionKind.LEADER, (0,), "argmin", ["a", "b", "c"], [1.0, 1.0, 2.0]) == "a"
    log = DecisionLog(forced={key: "b"})
    assert log.choose(DecisionKind.LEADER, (0,), "argmin", ["a", "b", "c"], [1.0, 1.0, 2.0]) == "b"
    r = log.records[0]
    assert r.forced and r.chosen == "b" and "a" in r.alternatives


def test_a_single_option_has_an_infinite_margin():
    log = DecisionLog()
    assert log.choose(DecisionKind.LEADER, (0,), "argmin", [4], [3.0]) == 4
    assert math.isinf(log.records[0].margin) and not log.records[0].near_tie


def test_a_decision_is_recorded_once_per_step_however_often_it_is_evaluated():
    log = DecisionLog()
    for _ in range(3):
        log.test(K, (0, 1), "within", 1.7, "<=", 1.7)
    assert len(log.records) == 1


def test_records_survive_json():
    log = DecisionLog()
    log.choose(DecisionKind.FOLLOWER, (0, 1), "argmin", [(2, 0), (1, 0)], [0.4, 0.4])
    r = log.records[0]
    back = DecisionRecord.from_json(r.to_json())
    assert back == r and back.chosen == (2, 0) and back.alternatives == ((1, 0),)


def test_tolerances_must_be_non_negative():
    with pytest.raises(ValueError):
        TieTolerances(relative=-1.0)


@given(st.lists(st.sampled_from([0.2, 0.5, 0.5 + 1e-12, 0.5 - 1e-12, 0.9, float("inf")]), max_size=12),
       st.booleans(), st.sampled_from(["<=", "<", ">=", ">"]), st.booleans())
def test_lazy_subjects_give_the_results_and_records_of_test_many(values, record_all, relation, force):
    subjects = np.column_stack((np.arange(len(values)), 10 + np.arange(len(values)))).reshape(-1, 2)
    forced = {("obstacle", (1, 11), "within"): False} if force else None
    eager, lazy = DecisionLog(forced=forced, record_all=record_all), DecisionLog(forced=forced, record_all=record_all)
    want = eager.test_many(DecisionKind.OBSTACLE, subjects, "within", np.asarray(values), relation, 0.5)
    asked: list[list[int]] = []

    def subjects_of(rows):
        asked.append(rows.tolist())
        return subjects[rows]

    got = lazy.test_many_lazy(DecisionKind.OBSTACLE, subjects_of, "within", np.asarray(values), relation, 0.5)
    assert got.tolist() == want.tolist()
    assert [r.to_json() for r in lazy.records] == [r.to_json() for r in eager.records]
    assert sum(map(len, asked)) <= (len(values) if record_all else len(lazy.records))


@given(values=st.lists(st.floats(0.9, 1.1), min_size=1, max_size=20), bound=st.sampled_from([1.0, 1.05]))
def test_the_near_tie_rows_are_the_tests_test_many_records(values, bound) -> None:
    log = DecisionLog()
    near = log.near_tie_rows(values, bound)
    log.test_many(DecisionKind.NEIGHBOUR, np.arange(len(values))[:, None], "within", values, "<=", bound)
    assert [r.subject[0] for r in log.records] == near.tolist()
    assert all(abs(values[k] - bound) <= log.tolerances.state(bound) for k in near)
