"""The JSON Schema of ``scenario/1`` (``reference/scenario-1.schema.json``)
against the built-ins, the corpus and the loader: on generated files, valid
and invalid, the schema and ``reference.scenario_from_json`` agree."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reference
from reference.scenario import SCHEMA_FILE

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads(SCHEMA_FILE.read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def loads(document: dict) -> bool:
    try:
        reference.scenario_from_json(document)
    except reference.ScenarioError:
        return False
    return True


def test_the_schema_is_a_draft_2020_12_schema() -> None:
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.parametrize("name", reference.builtin_names())
def test_every_builtin_scenario_matches_the_schema(name) -> None:
    VALIDATOR.validate(json.loads(reference.builtin_scenario(name).dumps()))


def test_every_corpus_scenario_matches_the_schema() -> None:
    files = sorted((ROOT / "falsify" / "corpus" / "edge_cases").glob("*.json"))
    files += sorted((ROOT / "falsify" / "corpus" / "counterexamples").glob("*.json"))
    assert len(files) >= 10
    for path in files:
        data = json.loads(path.read_text())
        VALIDATOR.validate(data["scenario"] if data.get("schema") == "counterexample/1" else data)


def test_the_command_line_prints_the_schema() -> None:
    result = subprocess.run([sys.executable, "-m", "falsify", "scenarios", "--schema"], capture_output=True, text=True,
                            cwd=ROOT)
    assert result.returncode == 0
    assert json.loads(result.stdout) == SCHEMA


# ---- generated files: a sound scenario, and the same with one structural defect ----

finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
positive = st.floats(0.01, 10, allow_nan=False, allow_infinity=False)
integral = st.integers(1, 5000).flatmap(lambda k: st.sampled_from([k, float(k)]))


@st.composite
def obstacles(draw, k: int) -> dict:
    """An obstacle 20 m or more from every start and goal (so that the geometry is sound)."""
    cx, cy = 20.0 + 6 * k, 20.0
    kind = draw(st.sampled_from(["circle", "box", "polygon"]))
    size = draw(st.floats(0.1, 2.0))
    if kind == "circle":
        return {"kind": "circle", "center": [cx, cy], "radius": size}
    if kind == "box":
        return {"kind": "box", "min": [cx, cy], "max": [cx + size, cy + draw(st.floats(0.1, 2.0))]}
    n = draw(st.integers(3, 7))
    return {"kind": "polygon", "vertices": [[cx + size * math.cos(2 * math.pi * j / n),
                                             cy + size * math.sin(2 * math.pi * j / n)] for j in range(n)]}


@st.composite
def sound_documents(draw) -> dict:
    """Agents 0.5 m apart on a line (each group connected within R_s >= 1.6 m), goals 5 m away."""
    agents = []
    for k in range(draw(st.integers(1, 4))):
        agent = {"start": [0.5 * k, 0.0, draw(finite)], "goal": [0.5 * k, 5.0]}
        if draw(st.booleans()):
            agent["group"] = draw(st.sampled_from([0, 1, 1.0]))
        agents.append(agent)
    doc = {"schema": "scenario/1", "name": draw(st.text(min_size=1, max_size=8)), "agents": agents}
    params = {name: draw(PARAMS[name]) for name in draw(st.lists(st.sampled_from(sorted(PARAMS)), unique=True))}
    if params or draw(st.booleans()):
        doc["params"] = params
    count = draw(st.integers(0, 3))
    if count or draw(st.booleans()):
        doc["obstacles"] = [draw(obstacles(k)) for k in range(count)]
    return doc


PARAMS = {
    "dt": positive, "sensing_radius": st.floats(1.6, 5.0), "safety_distance": st.floats(0.01, 0.2),
    "v_max": positive, "omega_max": positive, "u_min": positive, "d_min": positive, "goal_tolerance": positive,
    "max_steps": integral,
    "gains": st.dictionaries(st.sampled_from(["lambda_p", "weight_alpha", "theta_threshold", "my_gain"]), finite),
}
NOT_NUMBERS = st.sampled_from(["text", True, None, [], {}, [1.0]])
# Numbers whose scaling by 0, -1 or 1/2 cannot break the geometry (only their sign or integrality).
SCALABLE = {"dt", "v_max", "omega_max", "u_min", "d_min", "goal_tolerance", "max_steps", "safety_distance", "radius",
            "group", "lambda_p", "weight_alpha", "theta_threshold", "my_gain"}


def _places(doc: dict) -> list[tuple[tuple, str]]:
    """Every place a defect can go: (path of the object, key)."""
    out = [((), key) for key in doc]
    out += [(("params",), key) for key in doc.get("params", {})]
    out += [(("params", "gains"), key) for key in doc.get("params", {}).get("gains", {})]
    for k, agent in enumerate(doc["agents"]):
        out += [(("agents", k), key) for key in agent]
    for k, obstacle in enumerate(doc.get("obstacles", [])):
        out += [(("obstacles", k), key) for key in obstacle]
    return out


@st.composite
def defective_documents(draw) -> dict:
    """A sound document with one defect: a field dropped, added, of the wrong type, sign or length."""
    doc = copy.deepcopy(draw(sound_documents()))
    path, key = draw(st.sampled_from(_places(doc)))
    where = doc
    for step in path:
        where = where[step]
    value = where[key]
    how = draw(st.sampled_from(["drop", "add", "type", "scale", "length"]))
    if how == "drop":
        del where[key]
    elif how == "add":
        where["extra_field" if path != ("params", "gains") else "another_gain"] = draw(NOT_NUMBERS)
    elif how == "type":
        where[key] = draw(NOT_NUMBERS)
    elif how == "scale" and key in SCALABLE and isinstance(value, (int, float)) and not isinstance(value, bool):
        where[key] = value * draw(st.sampled_from([0, -1, 0.5]))
    elif how == "length" and isinstance(value, list) and key in ("agents", "obstacles", "vertices"):
        where[key] = value[:-1]  # one more agent or vertex would overlap the last
    elif how == "length" and isinstance(value, list):
        where[key] = value[:-1] if draw(st.booleans()) else [*value, 0.0]
    else:
        where[key] = str(value)
    return doc


def test_the_schema_and_the_loader_agree_on_generated_files() -> None:
    seen: dict[bool, set[str]] = {True: set(), False: set()}

    @settings(max_examples=600, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(st.one_of(sound_documents(), defective_documents()))
    def agree(document) -> None:
        by_schema = VALIDATOR.is_valid(document)
        assert by_schema == loads(document), (document, [e.message for e in VALIDATOR.iter_errors(document)])
        seen[by_schema].add(json.dumps(document, sort_keys=True))

    agree()
    assert len(seen[True]) >= 200 and len(seen[False]) >= 200, {k: len(v) for k, v in seen.items()}


def test_the_docs_list_every_field_of_the_schema() -> None:
    text = (ROOT / "docs" / "scenarios.md").read_text()
    section = text[text.index("## The `scenario/1` format"):]
    defs = SCHEMA["$defs"]
    fields = [*SCHEMA["properties"], *defs["params"]["properties"], *defs["agent"]["properties"]]
    fields += [name for branch in defs["obstacle"]["oneOf"] for name in branch["properties"]]
    missing = [name for name in fields if f"`{name}`" not in section]
    assert not missing, missing
