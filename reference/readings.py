"""Readings of the paper: every choice the text leaves open, as named data.

A :class:`Reading` answers one question the paper leaves open (which heading
rows QP (3) imposes, how ||p_dot_i|_p|| is measured, when leader-follower
mode ends, ...).  Each of its alternatives names the sentence of the paper it
reads (quoted, with its place) or the assumption of ``docs/formalization.md``
it stands for, and what it sets: controller options, scenario gains (the QP
constants of ``QPParams.from_params``) and scenario parameters.  A numeric
reading (theta_thr, d_min, ...) takes any value of its domain; its
alternatives are the grid the sweep (``falsify readings``) visits.

Named sets: ``default`` (:data:`DEFAULT`, the one place that says what a run
reads when nothing is selected: the reading sweep's charitable combination,
also named ``charitable``), ``literal`` (the most literal alternative of each
reading), ``runner-up`` (the sweep's best combination with other planner
readings) and ``former-default`` (what ran before the sweep chose the
default).  How a selection is applied to a scenario and a
controller is :mod:`reference.reading_apply`.
"""

from __future__ import annotations

import enum
import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

from .errors import ControllerError

__all__ = ["ReadingError", "Level", "Citation", "Relative", "Alternative", "Numeric", "Reading", "READINGS", "DEFAULT",
           "LITERAL", "CHARITABLE", "RUNNER_UP", "FORMER_DEFAULT", "READING_SETS", "reading", "reading_names", "parse_value", "format_value"]


class ReadingError(ControllerError):
    """An unknown reading, value or set, or a value outside a reading's domain."""


class Level(enum.Enum):
    """Which controllers a reading concerns."""

    QP = "qp"              #: QP (3) and its data: the hierarchical controller and the CBF-QP baseline
    PLANNER = "planner"    #: Algorithm 1, goal swaps: the hierarchical controller
    PROBLEM = "problem"    #: constants of Problem 1's evaluation: every controller


@dataclass(frozen=True)
class Citation:
    """What an alternative reads: a ``quote`` of the paper at ``where``, or the
    assumption ``where`` (``"A21"``) of ``docs/formalization.md`` (``quote`` empty)."""

    where: str
    quote: str = ""

    @property
    def is_quote(self) -> bool:
        return bool(self.quote)

    def text(self) -> str:
        return f'{self.where}: "{self.quote}"' if self.quote else self.where


@dataclass(frozen=True)
class Relative:
    """A gain relative to a scenario parameter: ``params.<param> + offset``."""

    param: str
    offset: float = 0.0
    label: str = ""

    def value(self, params: Any) -> float:
        return float(getattr(params, self.param)) + self.offset


@dataclass(frozen=True)
class Alternative:
    """One answer to a reading's question.

    Attributes
    ----------
    value : str or float
    reads : Citation
    means : str
        One line: what the alternative does.
    options : mapping
        Controller options (``reference.hierarchical.OPTION_NAMES``,
        ``reference.cbfqp.CBFQP_OPTION_NAMES``).
    gains : mapping of str to float, Relative or None
        Scenario gains (None: the gain is not set, the built-in default holds).
    params : mapping of str to float
        Fields of ``reference.Params``.
    """

    value: Any
    reads: Citation
    means: str = ""
    options: Mapping[str, Any] = field(default_factory=dict)
    gains: Mapping[str, Any] = field(default_factory=dict)
    params: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Numeric:
    """The domain of a numeric reading: it sets ``target`` (``"options"``,
    ``"gains"`` or ``"params"``) ``key`` to a value in ``[low, high]``."""

    target: str
    key: str
    low: float
    high: float
    units: str
    grid: tuple[float, ...]
    reads: Citation


@dataclass(frozen=True)
class Reading:
    """A question the paper leaves open, and its answers.

    Attributes
    ----------
    name : str
    question : str
    level : Level
    assumptions : tuple of str
        The A-numbers of ``docs/formalization.md`` this reading makes explicit.
    alternatives : tuple of Alternative
        For a numeric reading, one per grid value.
    numeric : Numeric or None
    requires : (reading, value) or None
        The reading only applies when that other reading has that value
        (e.g. the activation radius with ``heading_scope=radius``).
    """

    name: str
    question: str
    level: Level
    assumptions: tuple[str, ...]
    alternatives: tuple[Alternative, ...] = ()
    numeric: Numeric | None = None
    requires: tuple[str, str] | None = None

    def __post_init__(self) -> None:
        if self.numeric is not None and not self.alternatives:
            n = self.numeric
            alts = tuple(Alternative(v, n.reads, f"{n.key} = {format_value(v, n.units)}", **{n.target: {n.key: v}})
                         for v in n.grid)
            object.__setattr__(self, "alternatives", alts)

    @property
    def values(self) -> tuple[Any, ...]:
        return tuple(a.value for a in self.alternatives)

    def alternative(self, value: Any) -> Alternative:
        """The alternative of ``value`` (any value of the domain for a numeric reading)."""
        for a in self.alternatives:
            if a.value == value:
                return a
        if self.numeric is None:
            raise ReadingError(f"reading {self.name!r}: unknown value {value!r} (known: {', '.join(map(str, self.values))})")
        n = self.numeric
        return Alternative(value, n.reads, f"{n.key} = {format_value(value, n.units)}", **{n.target: {n.key: value}})

    def parse(self, text: Any) -> Any:
        """A value from its text (or JSON value), checked against the domain."""
        if self.numeric is None:
            if text in self.values:
                return text
            raise ReadingError(f"reading {self.name!r}: unknown value {text!r} (known: {', '.join(self.values)})")
        value = parse_value(text)
        n = self.numeric
        if value is None or not n.low <= value <= n.high:
            raise ReadingError(f"reading {self.name!r}: expected a number in [{format_value(n.low, n.units)}, "
                               f"{format_value(n.high, n.units)}] {n.units}, "
                               f"got {text!r} (grid: {', '.join(format_value(v, n.units) for v in n.grid)})")
        return value


_PI = re.compile(r"^\s*(?:(\d+(?:\.\d*)?)\s*\*?\s*)?pi\s*(?:/\s*(\d+(?:\.\d*)?))?\s*$")


def parse_value(text: Any) -> float | None:
    """A finite number from a number, its text, or ``[a*]pi[/b]``; None if it is none."""
    if isinstance(text, bool):
        return None
    if isinstance(text, (int, float)):
        value = float(text)
    else:
        match = _PI.match(str(text))
        try:
            value = (float(match.group(1) or 1) * math.pi / float(match.group(2) or 1)) if match else float(str(text))
        except (ValueError, ZeroDivisionError):
            return None
    return value if math.isfinite(value) else None


def format_value(value: Any, units: str = "") -> str:
    """A value as text: numbers to 4 significant digits, angles also as fractions of pi."""
    if isinstance(value, str) or value is None:
        return str(value)
    for k in (12, 6, 4, 3, 2, 1):
        if units == "rad" and abs(value - math.pi / k) < 1e-12:
            return "pi" if k == 1 else f"pi/{k}"
    return f"{value:.4g}"


def _q(where: str, quote: str) -> Citation:
    return Citation(where, quote)


def _a(number: str) -> Citation:
    return Citation(number)


_HEADING = "so that the input ω_i helps steer the agent i away from the obstacle \\mathcal{O}_l"
_PROBE = "where $\\dot{p}_i|_p$ denotes the derivative of the position of the i -th agent under the temporary goal"
_UNIT_CIRCLE = "where $\\mathbb{B} \\oplus p \\subset \\mathbb{R}^2$ is a unit circle centered at $p \\in \\mathbb{R}^2$"
_LEADER_GOAL = "their temporary goal is chosen as the location of their leaders, i.e., $p_{g_i, temp} = p_{i_{lead}}$"
_TRIGGER = "This assignment is triggered when the average speed of the MAS"
_SWAP = ("the agent that is stuck due to another agent that has already reached its goal location swaps its goal "
         "location with the latter")

READINGS: tuple[Reading, ...] = (
    Reading("heading_scope", "Which heading rows (3c), (3e) does QP (3) impose?", Level.QP, ("A38", "A12"), (
        Alternative("all", _q("Sec. III-B, (3c), (3e)", "\\forall l \\in \\mathcal{M}_i \\quad (3c)"),
                    "every obstacle in M_i and every agent in N_i, as printed", {"heading_scope": "all"}),
        Alternative("radius", _q("Sec. III-B", _HEADING),
                    "only obstacles and agents within heading_radius", {"heading_scope": "radius"}),
        Alternative("cone", _q("Sec. III-B", _HEADING),
                    "only obstacles and agents within heading_cone of the heading", {"heading_scope": "cone"}),
    )),
    Reading("heading_radius", "Within what distance is a heading barrier imposed?", Level.QP, ("A38",),
            numeric=Numeric("options", "heading_radius", 0.05, 1.7, "m", (0.3, 0.5, 1.0), _a("A38")),
            requires=("heading_scope", "radius")),
    Reading("heading_cone", "Within what angle of the heading is a heading barrier imposed?", Level.QP, ("A38",),
            numeric=Numeric("options", "heading_cone", 0.05, math.pi, "rad", (math.pi / 4, math.pi / 2), _a("A38")),
            requires=("heading_scope", "cone")),
    Reading("theta_thr", "What is theta_threshold of B_{l,theta}, B_{ij,theta}?", Level.QP, ("A4",),
            numeric=Numeric("gains", "theta_threshold", 0.01, math.pi / 2, "rad",
                            (math.pi / 12, math.pi / 6, math.pi / 4),
                            _q("Sec. III-B", "$\\theta_{threshold} > 0$"))),
    Reading("alpha_bounds", "May the CBF rates alpha be negative?", Level.QP, ("A7",), (
        Alternative("free", _q("Sec. III-B", "Here $\\alpha_{l,p}, \\alpha_{ij}, \\tilde{\\alpha}_{ij} \\in \\mathbb{R}$ "
                                             "are scalar variables"),
                    "alpha free in R", gains={"alpha_min": None, "alpha_max": None}),
        Alternative("class_k", _q("Sec. III-B", "Using the CBF theory for safety (see e.g., [12])"),
                    "alpha >= 0 (a class-K rate)", gains={"alpha_min": 0.0, "alpha_max": None}),
    )),
    Reading("connect_radius", "What distance R_c does the connectivity barrier keep?", Level.QP, ("A5",), (
        Alternative("rs", _q("Sec. II", "$(i, j) \\in \\mathcal{E}(t)$ if $\\|p_i(t) - p_j(t)\\| \\leq R_s$"),
                    "R_c = R_s", gains={"connect_radius": None}),
        Alternative("inside", _a("A5"), "R_c = R_s - 0.1 m: a margin inside the edge",
                    gains={"connect_radius": Relative("sensing_radius", -0.1, "R_s - 0.1")}),
    )),
    Reading("neighbour_velocity", "What velocity of neighbour j enters dB/dx_j x_j'?", Level.QP, ("A11",), (
        Alternative("previous", _q("Sec. III-B", "The evaluation of \\dot{x}_j requires (x_j, u_j) which can be obtained "
                                                 "through active communication between neighboring agents"),
                    "the neighbour's last applied control", {"neighbour_velocity": "previous"}),
        Alternative("zero", _a("A11"), "neighbours taken as still (reciprocal)", {"neighbour_velocity": "zero"}),
    )),
    Reading("probe", "How is ||p_dot_i|_p|| measured?", Level.PLANNER, ("A21",), (
        Alternative("step", _q("Sec. III-A.1", _PROBE), "one QP (3) step at the current heading",
                    {"probe_rule": "qp", "probe_heading": "actual"}),
        Alternative("turned", _q("Sec. III-A.2", "Intuitively, the temporary goal is assigned in a way that leads to "
                                                 "the maximum moving speed of the leader"),
                    "one QP step with the heading turned toward p", {"probe_rule": "qp", "probe_heading": "aligned"}),
        Alternative("rollout", _q("Sec. III-A.1", "the agent closest to its goal and with maximum mobility"),
                    "net speed of a short QP rollout toward p", {"probe_rule": "rollout", "probe_heading": "actual"}),
        Alternative("free", _q("Appendix I", "there exists at least one agent that has *free* space around it to move"),
                    "v_max times the free share of the segment to p", {"probe_rule": "free_space",
                                                                        "probe_heading": "actual"}),
    )),
    Reading("probe_steps", "How many periods does a rollout probe take?", Level.PLANNER, ("A21",),
            numeric=Numeric("options", "probe_steps", 1, 50, "steps", (5.0, 10.0), _a("A21")),
            requires=("probe", "rollout")),
    Reading("temp_goal_set", "Is B (+) p_lead a circle or a disc?", Level.PLANNER, ("A21",), (
        Alternative("circle", _q("Sec. III-A.2", _UNIT_CIRCLE), "points on the circle", {"temp_goal_set": "circle"}),
        Alternative("disc", _q("Sec. III-A.2", _UNIT_CIRCLE), "points on 3 rings of the disc B",
                    {"temp_goal_set": "disc", "temp_goal_rings": 3}),
    )),
    Reading("temp_goal_radius", "What is the radius of B (+) p_lead?", Level.PLANNER, ("A21",),
            numeric=Numeric("options", "temp_goal_radius", 0.1, 3.0, "m", (0.5, 1.0, 1.5),
                            _q("Sec. III-A.2", _UNIT_CIRCLE))),
    Reading("temp_goal_filter", "Which points of B (+) p_lead are candidates?", Level.PLANNER, ("A21",), (
        Alternative("none", _q("Algorithm 1", "$p_{g_{lead}, temp} = \\arg \\max_{p \\in \\mathbb{B} \\oplus p_{i_{lead}}}"
                                              " \\|\\dot{p}_{i_{lead}}|_p\\|$"),
                    "every point", {"temp_goal_filter": "none"}),
        Alternative("clear", _a("A21"), "points clear of obstacles and in line of sight",
                    {"temp_goal_filter": "clear"}),
    )),
    Reading("tie_break", "Which of equally fast candidate temporary goals is taken?", Level.PLANNER, ("A21",), (
        Alternative("first", _a("A21"), "the first maximum (lowest index)", {"temp_goal_tie": "first"}),
        Alternative("goal", _a("A21"), "the one closest to the terminal goal", {"temp_goal_tie": "goal"}),
        Alternative("random", _a("A21"), "uniformly drawn (seeded)", {"temp_goal_tie": "random"}),
    )),
    Reading("follower_target", "What does a follower drive to?", Level.PLANNER, ("A20",), (
        Alternative("leader", _q("Sec. III-A.1", _LEADER_GOAL), "its leader's position",
                    {"follow_target": "leader", "follow_standoff": 0.0}),
        Alternative("standoff", _a("A20"), "a point follow_standoff short of its leader", {"follow_target": "leader"}),
        Alternative("sight", _q("Sec. III-A", "the assigned leader acts as temporary goal"),
                    "its leader while in line of sight, else where it last saw it",
                    {"follow_target": "sight", "follow_standoff": 0.0}),
    )),
    Reading("follow_standoff", "How far short of its leader does a follower stop?", Level.PLANNER, ("A20",),
            numeric=Numeric("options", "follow_standoff", 0.0, 1.0, "m", (0.3, 0.5), _a("A20")),
            requires=("follower_target", "standoff")),
    Reading("follow_update", "Is a follower's target re-read every step?", Level.PLANNER, ("A20",), (
        Alternative("fixed", _q("Algorithm 1", "$p_{g_k, temp} = p_{k_{i_{lead}}}$"),
                    "the leader's position at the assignment", {"follow": "fixed"}),
        Alternative("track", _a("A20"), "the leader's current position", {"follow": "track"}),
    )),
    Reading("mode_end", "When does leader-follower mode end?", Level.PLANNER, ("A20",), (
        Alternative("never", _q("Algorithm 1", "Result: $p_{g, temp}, \\text{lead}$"),
                    "temporary goals hold until the next trigger", {"mode_end": "never"}),
        Alternative("untriggered", _q("Sec. III-A.1", _TRIGGER), "when the trigger no longer holds",
                    {"mode_end": "untriggered"}),
        Alternative("reached", _a("A20"), "leader at its temporary goal, or a timeout", {"mode_end": "reached"}),
    )),
    Reading("leader_max_steps", "After how many steps does leader-follower mode time out?", Level.PLANNER, ("A20",),
            numeric=Numeric("options", "leader_max_steps", 10, 2000, "steps", (100.0, 200.0, 400.0), _a("A20")),
            requires=("mode_end", "reached")),
    Reading("trigger_speed", "Which average speed triggers Algorithm 1?", Level.PLANNER, ("A19",), (
        Alternative("instant", _q("Sec. III-A.1", _TRIGGER), "(1/N) sum |v_i| of the applied controls",
                    {"trigger_speed": "instant"}),
        Alternative("net", _a("A19"), "net progress over the trigger window", {"trigger_speed": "net"}),
    )),
    Reading("leader_pool", "Who can be the leader in (1)?", Level.PLANNER, ("A21",), (
        Alternative("all", _q("Sec. III-A.1, (1)", "\\text{lead} = \\arg \\min_{i \\in \\mathcal{A}}"), "every agent",
                    {"leader_pool": "all"}),
        Alternative("away", _a("A21"), "agents at least d_min from their goals", {"leader_pool": "away"}),
    )),
    Reading("leader_speed", "Which speed enters the leader choice (1)?", Level.PLANNER, ("A21",), (
        Alternative("goal", _q("Sec. III-A.1, (1)", "\\frac{\\|p_i - p_{gi}\\|}{\\|\\dot{p}_i\\|_{p_{gi,temp}}}"),
                    "the probe speed under the goal in force", {"leader_speed": "goal"}),
        Alternative("circle", _q("Sec. III-A.1", "the agent closest to its goal and with maximum mobility"),
                    "the best probe speed on B (+) p_i", {"leader_speed": "circle"}),
    )),
    Reading("goal_swap", "When are terminal goals swapped?", Level.PLANNER, ("A22",), (
        Alternative("ahead", _q("Sec. III-A", _SWAP), "the stuck agent's blocker is ahead of it (pi/4, 0.6 m)",
                    {"goal_swaps": True, "swap_block_angle": math.pi / 4}),
        Alternative("near", _q("Sec. III-A", "If any of the agents reach their goals and obstruct the rest of the agents"),
                    "any agent at its goal within 0.6 m", {"goal_swaps": True, "swap_block_angle": math.pi}),
        Alternative("off", _a("A22"), "no swaps", {"goal_swaps": False, "swap_block_angle": math.pi / 4}),
    )),
    Reading("d_min", "What is d_min?", Level.PLANNER, ("A20",),
            numeric=Numeric("params", "d_min", 0.05, 2.0, "m", (0.2, 0.3, 0.5),
                            _q("Sec. III-A.1", "if $\\|p_i - p_{g_i}\\| \\geq d_{min}$"))),
    Reading("u_min", "What is u_min?", Level.PROBLEM, ("A19", "A36"),
            numeric=Numeric("params", "u_min", 0.001, 0.2, "m/s", (0.01, 0.02, 0.05),
                            _q("Sec. III-A.1", "it falls below a minimum threshold $u_{min} > 0$"))),
    Reading("goal_tolerance", "Within what distance has an agent reached its goal?", Level.PROBLEM, ("A36",),
            numeric=Numeric("params", "goal_tolerance", 0.01, 0.5, "m", (0.05, 0.1),
                            _q("Problem 1.3", "$\\|p_i(t) - p_{gi}\\| \\rightarrow 0$"))),
)

_BY_NAME = {r.name: r for r in READINGS}

DEFAULT: Mapping[str, Any] = {
    "heading_scope": "radius", "heading_radius": 0.5, "heading_cone": math.pi / 2, "theta_thr": math.pi / 6,
    "alpha_bounds": "free", "connect_radius": "rs", "neighbour_velocity": "zero", "probe": "step",
    "probe_steps": 5.0, "temp_goal_set": "circle", "temp_goal_radius": 1.0, "temp_goal_filter": "clear",
    "tie_break": "goal", "follower_target": "leader", "follow_standoff": 0.3, "follow_update": "track",
    "mode_end": "untriggered", "leader_max_steps": 200.0, "trigger_speed": "net", "leader_pool": "away",
    "leader_speed": "goal", "goal_swap": "ahead",
}
"""The ``default`` set: what a run reads where nothing is selected -- the one
place to change it (the controllers' own option defaults agree with it, and a
test keeps them so).  It is the charitable combination of the reading sweep
(``falsify readings`` over 216 combinations of heading_scope, probe,
temp_goal_set, follower_target and mode_end on the paper's scenarios,
docs/paper-reproduction.md): none reproduces a figure of the paper; this one
holds the most claims, brings the most agents to their goals, and among
those is the most literal -- heading rows (3c), (3e) only within
``heading_radius`` (A38) and leader-follower mode ending when its trigger no
longer holds (A20).  A reading that requires another's value
(``heading_radius`` needs ``heading_scope=radius``) is in force only when
that holds, and then takes its value here unless it is selected.  Readings
absent here (d_min, u_min, goal_tolerance) take the scenario's parameters."""

LITERAL: Mapping[str, Any] = {
    **DEFAULT,
    "heading_scope": "all", "alpha_bounds": "free", "connect_radius": "rs", "neighbour_velocity": "previous",
    "probe": "step", "temp_goal_set": "circle", "temp_goal_filter": "none", "tie_break": "first",
    "follower_target": "leader", "follow_update": "fixed", "mode_end": "never", "trigger_speed": "instant",
    "leader_pool": "all", "leader_speed": "goal", "goal_swap": "ahead",
}
"""The ``literal`` set: the alternative that reads the printed text most
directly, named for every reading with alternatives (so that it does not
move with :data:`DEFAULT`); a numeric reading whose value the text does not
print takes the default's."""

CHARITABLE: Mapping[str, Any] = DEFAULT
"""The ``charitable`` set: another name of :data:`DEFAULT`, the reading sweep's
charitable combination, for a run that names it whatever the default is."""

RUNNER_UP: Mapping[str, Any] = {**DEFAULT, "temp_goal_set": "disc", "mode_end": "never"}
"""The ``runner-up`` set: the sweep's best combination with other planner
readings than :data:`DEFAULT` (the same claims, 6 instead of 7 of the
crossing's agents at their goals): temporary goals on a disc, held until
the next trigger (Algorithm 1 returns them; A20)."""

FORMER_DEFAULT: Mapping[str, Any] = {**DEFAULT, "heading_scope": "all", "mode_end": "reached"}
"""The ``former-default`` set: what ran where nothing was selected before the
sweep chose :data:`DEFAULT` -- every heading row as printed, leader-follower
mode until the leader reaches its goal; results recorded before then read it."""

READING_SETS: Mapping[str, Mapping[str, Any]] = {"default": DEFAULT, "literal": LITERAL, "charitable": CHARITABLE,
                                                 "runner-up": RUNNER_UP, "former-default": FORMER_DEFAULT}


def reading(name: str) -> Reading:
    """The reading ``name``; :class:`ReadingError` naming the known ones otherwise."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ReadingError(f"unknown reading {name!r} (known: {', '.join(_BY_NAME)})") from None


def reading_names() -> tuple[str, ...]:
    return tuple(_BY_NAME)

