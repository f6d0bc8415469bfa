"""Broken variants of the hierarchical controller for the falsifier's
quality tests (plug-ins by ``module:factory``)."""

from __future__ import annotations

import numpy as np

from reference.hierarchical import HierarchicalController
from reference.planner import GroupMode, PlanStep


class _NeverTriggers(HierarchicalController):
    """Algorithm 1 is never entered: every agent keeps its terminal goal."""

    def reset(self, decisions=None):
        super().reset(decisions)
        free = tuple(GroupMode.FREE for _ in self.scenario.group_ids)

        def update(step, positions, goals, *args, **kwargs):
            return PlanStep(qp_goals=np.array(goals, float), leaders=np.full(len(goals), -1), modes=free, events=())

        self.planner.update = update


def never_triggers(scenario):
    return _NeverTriggers(scenario)


class _TwoRemovals(HierarchicalController):
    """Every auction that removes an edge also removes a second edge of the
    group at the same time (as if two agents believed they had won)."""

    def _auction(self, group, problems, controls, records, qp_goals, events, *rest):
        before = set(map(tuple, self.graph.edges.tolist()))
        out = super()._auction(group, problems, controls, records, qp_goals, events, *rest)
        after = set(map(tuple, self.graph.edges.tolist()))
        if before - after:
            members = set(self.scenario.group_members(group).tolist())
            others = sorted(e for e in after if e[0] in members)
            if others:
                self.graph = self.graph.without(*others[0])
        return out


def two_removals(scenario):
    return _TwoRemovals(scenario)
