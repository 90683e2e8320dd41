"""Scenario loading and validation (scenarios/config.py)."""

from __future__ import annotations

import dataclasses
import pickle
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proactive.config import (
    Floor,
    Inference,
    Loop,
    Robot1,
    Robot2,
    Scenario,
    ScenarioError,
    apply_overrides,
    load_scenario,
    resolve_kernels,
    scenario_from_dict,
    scenario_to_toml,
)
from proactive.config.fields import Expect, keys
from proactive.config.sections import _SECTION_TYPES, Patch
from tests.helpers import SCENARIOS

SHIPPED = sorted(SCENARIOS.glob("*.toml"))
MINIMAL = "[floor]\nrows = 5\ncols = 5\n"


def write(tmp_path: Path, text: str, name: str = "x.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def error_of(path: Path, overrides=(), seed=None) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides, seed)
    return info.value


def assert_one_line(err: ScenarioError, file: str, key: str, *words: str) -> None:
    text = str(err)
    assert "\n" not in text and "\r" not in text
    assert text == f"{err.file}: {err.key}: {err.problem}"
    assert err.file == file and err.key == key, text
    assert text.startswith(f"{file}: {key}: ")
    for word in words:
        assert word in err.problem, text


def round_trip(s: Scenario) -> Scenario:
    return scenario_from_dict(tomllib.loads(scenario_to_toml(s)))


# ----------------------------------------------------------------------------- defaults


def test_minimal_file_fills_every_default(tmp_path):
    path = write(tmp_path, MINIMAL, "tiny.toml")
    s = load_scenario(path)
    assert s.name == "tiny" and s.seed == 0 and s.source == str(path)
    assert s.floor == Floor(rows=5, cols=5)
    assert s.floor.n == 25 and s.floor.slip == 0.2 and s.floor.obstacles == ()
    assert s.robot2 == Robot2(goal=4)  # north-east corner
    assert s.robot2.policy == "goal" and s.robot2.start == "uniform"
    assert s.robot2.mobile_theta == (0.0, -0.9, -0.9, -0.9, -0.9)
    assert s.robot1 is None
    assert s.inference == Inference(mobile_kernel=False) and s.inference.step == 1e-5
    assert s.loop == Loop() and s.loop.algorithm == "batch"


def test_two_robot_defaults_plan_by_value_iteration_and_learn_the_reaction(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL + "[robot1]\n"))
    assert s.robot1.planner == "vi" and s.inference.mobile_kernel is True
    assert s.inference.reaction_prior == "mixture"
    assert s.inference.reaction_widths == (0.0, 1.0, 3.0, 10.0, 30.0)
    off = load_scenario(write(tmp_path, MINIMAL + "[robot1]\n[inference]\nmobile_kernel = false\n"))
    assert off.inference.mobile_kernel is False
    for bad, msg in (("reaction_widths = []", "non-empty"), ("reaction_widths = [1, 1]", "once"),
                     ("reaction_widths = [-1]", ">= 0"), ('reaction_prior = "wide"', "mixture")):
        with pytest.raises(ScenarioError, match="inference.reaction_") as err:
            load_scenario(write(tmp_path, MINIMAL + f"[robot1]\n[inference]\n{bad}\n"))
        assert msg in str(err.value)
    assert s.inference.shared_widths == (3.0, 10.0, 30.0)
    assert load_scenario(write(tmp_path, MINIMAL + "[robot1]\n[inference]\nshared_widths = []\n")
                         ).inference.shared_widths == ()
    for bad, msg in (("shared_widths = [0]", "> 0"), ("shared_widths = [3, 3]", "once"),
                     ("shared_correlation = 1", "(0, 1)"), ("shared_correlation = 0", "(0, 1)")):
        with pytest.raises(ScenarioError, match="inference.shared_") as err:
            load_scenario(write(tmp_path, MINIMAL + f"[robot1]\n[inference]\n{bad}\n"))
        assert msg in str(err.value)


def test_floor_dependent_defaults(tmp_path):
    s = load_scenario(write(tmp_path, "[floor]\nrows = 3\ncols = 4\n[robot1]\n"))
    assert s.robot2.goal == 3  # north-east corner of a 3x4 floor
    # south-east corner to north-west corner, 5 moves: EM's horizon 5 + 1 + 2 + 2 (slip 0.2)
    assert s.robot1 == Robot1(start=11, goal=0, horizon=10, em_iterations=100)


def test_dict_entry_point():
    raw = {"floor": {"rows": 2, "cols": 3}}
    s = scenario_from_dict(raw)
    assert s.name == "scenario" and s.source == ""
    assert raw == {"floor": {"rows": 2, "cols": 3}}  # not mutated


def test_every_key_has_a_checked_type_and_a_doc():
    assert keys(Scenario) == ("name", "seed")
    for cls in (Scenario, Patch, *_SECTION_TYPES.values()):
        assert keys(cls), cls
        for name in keys(cls):
            info = cls.__pydantic_fields__[name]
            assert any(isinstance(m, Expect) for m in info.metadata), (cls, name)
            assert info.description, (cls, name)


def test_sections_given_as_tables_in_code_and_numpy_numbers():
    import numpy as np

    sc = Scenario(floor={"rows": np.int64(3), "cols": 4, "slip": np.float32(0.5)},
                  robot1={"goal": 1})
    assert sc == Scenario(floor=Floor(rows=3, cols=4, slip=0.5), robot1=Robot1(goal=1))
    assert type(sc.floor.rows) is int and type(sc.floor.slip) is float
    for build, key, words in [
            (lambda: Floor(3, 3), "floor", ["keyword arguments only"]),
            (lambda: Floor(rows=3, cols=3, colz=1), "floor.colz", ["did you mean floor.cols"]),
            (lambda: Scenario(floor=3), "floor", ["must be a Floor", "integer 3"]),
            (lambda: Scenario(floor={"rows": 2, "cols": 2}, robot1=[1]), "robot1",
             ["Robot1"]),
            (lambda: Patch(cells=(1,), friction=-1), "floor.patches.friction", ["> 0"]),
            (lambda: Robot2(goal="3"), "robot2.goal", ["cell", "string '3'"])]:
        with pytest.raises(ScenarioError) as err:
            build()
        assert_one_line(err.value, "<code>", key, *words)


def test_the_json_schema_accepts_every_shipped_file_and_refuses_bad_values():
    from jsonschema import Draft202012Validator

    from proactive.config import scenario_schema

    schema = scenario_schema()
    Draft202012Validator.check_schema(schema)
    check = Draft202012Validator(schema)
    for path in SHIPPED:
        assert not list(check.iter_errors(tomllib.loads(path.read_text()))), path
    slip = schema["$defs"]["Floor"]["properties"]["slip"]
    assert (slip["minimum"], slip["maximum"], slip["default"]) == (0, 1, 0.2)
    assert slip["description"].startswith("Total perpendicular slip probability")
    nested = {"floor": {"rows": 1, "cols": 2}, "robot2": {"theta": [[1, 2, 3, 4, 5]]}}
    assert not list(check.iter_errors(nested))
    for bad in [{"floor": {"rows": 0, "cols": 3}}, {"floor": {"rows": 3, "colz": 3}},
                {"robot2": {}}, {"floor": {"rows": 3, "cols": 3}, "robot2": {"policy": "x"}},
                {"floor": {"rows": 3, "cols": 3}, "source": "x.toml"}]:
        assert list(check.iter_errors(bad)), bad


def test_ints_are_accepted_for_floats_and_stored_as_floats(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL + "[inference]\nsigma = 2\nstep = 1\n"))
    assert s.inference.sigma == 2.0 and type(s.inference.sigma) is float
    assert type(s.inference.step) is float


def test_theta_flat_or_nested(tmp_path):
    base = MINIMAL + '[robot2]\npolicy = "theta"\nkernels = [0, 24]\n'
    flat = load_scenario(write(tmp_path, base + "theta = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n"))
    nested = load_scenario(write(tmp_path, base + "theta = [[1, 2, 3, 4, 5], [6, 7, 8, 9, 10]]\n"))
    assert flat.robot2.theta == nested.robot2.theta == tuple(float(x) for x in range(1, 11))


def test_resolve_kernels():
    assert resolve_kernels("all", 3) == (0, 1, 2)
    assert resolve_kernels((4, 1), 9) == (4, 1)


# ----------------------------------------------------------------------------- shipped files


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_scenarios_load_and_round_trip(path):
    s = load_scenario(path)
    assert s.name == path.stem
    assert round_trip(s) == s


def test_ch2_matches_the_thesis():
    s = load_scenario(SCENARIOS / "ch2.toml")
    f = s.floor
    assert (f.rows, f.cols, f.obstacles, f.slip) == (5, 5, (13, 14, 20), 0.2)
    assert (s.robot2.policy, s.robot2.goal, s.robot2.temperature) == ("goal", 4, 0.0)
    i = s.inference
    assert (i.kernels, i.sigma, i.temperature, i.step, i.momentum, i.samples) == (
        "all", 1.1, 0.1, 1e-5, 0.0, 5000)
    assert (i.history, i.tolerance, i.mu0, i.nu0, i.nu_min) == (60, 0.001, 0.0, 1.0, 0.2)
    assert (s.loop.trajectories, s.loop.length, s.loop.batches) == (5000, 10, 1)
    assert s.robot1 is None


def test_ch2_k7_matches_table_2_4():
    s = load_scenario(SCENARIOS / "ch2-k7.toml")
    i = s.inference
    assert len(i.kernels) == 7 and not set(i.kernels) & set(s.floor.obstacles)
    assert (i.sigma, i.step, i.momentum) == (2.0, 1e-6, 0.2)
    base = load_scenario(SCENARIOS / "ch2.toml")
    assert (s.floor, s.robot2, s.loop) == (base.floor, base.robot2, base.loop)


# ----------------------------------------------------------------------------- round trip


def test_round_trip_of_a_rich_scenario(tmp_path):
    text = """
name = 'odd "name" é ✓'
seed = 7
[floor]
rows = 4
cols = 6
obstacles = [5, 7]
shelves = [9]
slip = 0.125
[robot2]
policy = "theta"
goal = 3
kernels = [0, 23]
theta = [[0.1, -0.2, 1e-05, 3, 4.5], [6, 7, 8, 9, -1e300]]
start = 20
stuck_cells = [2]
[robot1]
start = 23
goal = 0
planner = "vi"
[inference]
kernels = [0, 3, 23]
mobile_kernel = true
step = "auto"
mu0 = -0.5
[loop]
algorithm = "multi"
active = false
backend = "physics"
"""
    s = load_scenario(write(tmp_path, text))
    assert s.robot2.theta[2] == 1e-05 and s.inference.step == "auto"
    again = round_trip(s)
    assert again == s and again.robot2.theta == s.robot2.theta
    written = write(tmp_path, scenario_to_toml(s), "again.toml")
    assert load_scenario(written) == s
    assert "source" not in scenario_to_toml(s) and "[robot1]" in scenario_to_toml(s)


@settings(max_examples=60, deadline=None)
@given(
    name=st.text(st.characters(blacklist_characters="/\\"), min_size=1, max_size=12).filter(
        lambda t: t.strip() and t.isprintable() and t not in (".", "..")),
    sigma=st.floats(min_value=1e-300, max_value=1e300, allow_nan=False, allow_infinity=False),
    mu0=st.floats(allow_nan=False, allow_infinity=False),
    slip=st.floats(0, 1),
    seed=st.integers(0, 2**63 - 1),
    kernels=st.one_of(st.just("all"), st.lists(st.integers(0, 11), min_size=1, max_size=12,
                                               unique=True)),
)
def test_round_trip_property(name, sigma, mu0, slip, seed, kernels):
    raw = {"name": name, "seed": seed, "floor": {"rows": 3, "cols": 4, "slip": slip},
           "inference": {"sigma": sigma, "mu0": mu0, "kernels": kernels}}
    s = scenario_from_dict(raw)
    assert round_trip(s) == s


# ----------------------------------------------------------------------------- overrides


def test_overrides_of_each_type(tmp_path):
    path = write(tmp_path, MINIMAL)
    s = load_scenario(path, [
        "inference.sigma=2.5",           # number
        "inference.estimator = pgpe",    # bare string
        'robot2.start="uniform"',        # quoted string
        "inference.kernels=[0, 6, 24]",  # list
        "loop.active=false",             # bool
        "seed=3",                        # top level
        "name=renamed",
        "inference.step=auto",
    ])
    assert s.inference.sigma == 2.5 and s.inference.estimator == "pgpe"
    assert s.inference.kernels == (0, 6, 24) and s.loop.active is False
    assert s.seed == 3 and s.name == "renamed" and s.inference.step == "auto"


def test_later_override_wins_and_seed_argument_wins(tmp_path):
    path = write(tmp_path, "seed = 1\n" + MINIMAL)
    s = load_scenario(path, ["floor.slip=0.1", "floor.slip=0.3", "seed=5"], seed=9)
    assert s.floor.slip == 0.3 and s.seed == 9
    assert load_scenario(path).seed == 1


def test_override_can_add_an_optional_section(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL), ["robot1.goal=6"])
    assert (s.robot1.start, s.robot1.goal, s.robot1.planner) == (24, 6, Robot1().planner)


def test_override_into_a_section_that_is_not_a_table(tmp_path):
    path = write(tmp_path, "loop = 3\n" + MINIMAL)
    assert_one_line(error_of(path, ["loop.batches=2"]), str(path), "loop", "table")


def test_override_value_that_is_not_one_toml_value_is_a_string():
    raw = {"floor": {"rows": 2, "cols": 2}}
    out = apply_overrides(raw, ["name=1 # x", "inference.step=1\nseed = 4", "loop.active=yes"])
    assert out["name"] == 1  # a TOML comment is fine
    assert out["inference"]["step"] == "1\nseed = 4" and out["loop"]["active"] == "yes"
    assert "seed" not in out and raw == {"floor": {"rows": 2, "cols": 2}}


@pytest.mark.parametrize("override, key, words", [
    ("floor.rows", "floor.rows", ["section.key=value"]),
    ("=3", "-", ["section.key=value"]),
    ("flor.rows=3", "flor.rows", ["unknown section"]),
    ("floor.colz=3", "floor.colz", ["unknown key", "floor.cols"]),
    ("floor.rows.x=3", "floor.rows.x", ["unknown key"]),
    ("bogus=1", "bogus", ["unknown top-level key"]),
    ("floor=1", "floor", ["is a section", "floor.rows="]),
])
def test_malformed_override(tmp_path, override, key, words):
    err = error_of(write(tmp_path, MINIMAL), [override])
    assert_one_line(err, "overrides", key, *words)


def test_bad_override_value_is_validated(tmp_path):
    path = write(tmp_path, MINIMAL)
    err = error_of(path, ["inference.temperature=-1"])
    assert_one_line(err, str(path), "inference.temperature", "> 0", "-1.0")
    assert_one_line(error_of(path, seed=-1), str(path), "seed", ">= 0")


# ----------------------------------------------------------------------------- bad input

BAD = [
    # (file text, dotted key, words in the problem)
    ("[floor]\ncols = 5\n", "floor.rows", ["missing"]),
    ("name = 'x'\n", "floor", ["missing", "[floor]"]),
    ("floor = 3\n", "floor", ["table"]),
    (MINIMAL + "[robot2]\ngoal = [1]\n", "robot2.goal", ["integer", "array"]),
    ("colour = 'red'\n" + MINIMAL, "colour", ["unknown key"]),
    ("[floor]\nrows = 5\ncols = 5\ncolz = 5\n", "floor.colz", ["unknown key", "floor.cols"]),
    (MINIMAL + "[robot3]\n", "robot3", ["unknown key"]),
    ("[floor]\nrows = 5.0\ncols = 5\n", "floor.rows", ["integer", "float 5.0"]),
    ("[floor]\nrows = true\ncols = 5\n", "floor.rows", ["integer", "boolean true"]),
    (MINIMAL + "[loop]\nactive = 1\n", "loop.active", ["true or false", "integer 1"]),
    (MINIMAL + "[inference]\nsigma = 'wide'\n", "inference.sigma", ["number", "string"]),
    (MINIMAL + "[inference]\nsigma = nan\n", "inference.sigma", ["finite"]),
    (MINIMAL + "[inference]\nkernels = [0, 4]\nsigma = [1.0, 2.0, 3.0]\n", "inference.sigma",
     ["one width per kernel", "(2)", "got 3"]),
    (MINIMAL + "[inference]\nkernels = [0, 4]\nsigma = [1.0, 0.0]\n", "inference.sigma",
     ["numbers > 0"]),
    (MINIMAL + "[robot1]\nem_tolerance = -0.1\n", "robot1.em_tolerance", [">= 0", "-0.1"]),
    ("[floor]\nrows = 0\ncols = 5\n", "floor.rows", [">= 1", "0"]),
    ("[floor]\nrows = 1\ncols = 1\n", "floor.cols", ["at least 2 cells"]),
    (MINIMAL + "obstacles = [25]\n", "floor.obstacles", ["off the floor", "25", "0..24"]),
    (MINIMAL + "obstacles = [-1]\n", "floor.obstacles", ["off the floor"]),
    (MINIMAL + "obstacles = [3, 3]\n", "floor.obstacles", ["twice"]),
    (MINIMAL + "obstacles = [3]\nshelves = [3]\n", "floor.shelves", ["also an obstacle"]),
    ("[floor]\nrows = 1\ncols = 2\nobstacles = [0]\nshelves = [1]\n", "floor.obstacles",
     ["every cell"]),
    (MINIMAL + "slip = 1.5\n", "floor.slip", ["in [0, 1]", "1.5"]),
    (MINIMAL + "slip = -0.1\n", "floor.slip", ["in [0, 1]"]),
    (MINIMAL + "cell_size = 0\n", "floor.cell_size", ["> 0"]),
    (MINIMAL + "[robot2]\ngoal = 25\n", "robot2.goal", ["off the floor"]),
    (MINIMAL + "obstacles = [4]\n", "robot2.goal", ["obstacle", "sink", "default"]),
    (MINIMAL + "obstacles = [13]\n[robot2]\ngoal = 13\n", "robot2.goal", ["sink"]),
    (MINIMAL + "shelves = [13]\n[robot2]\ngoal = 13\n", "robot2.goal", ["shelf"]),
    (MINIMAL + "[robot2]\npolicy = 'lazy'\n", "robot2.policy", ["goal | repulsive", "lazy"]),
    (MINIMAL + "[robot2]\ngamma = 1.0\n", "robot2.gamma", ["in (0, 1)"]),
    (MINIMAL + "[robot2]\ntemperature = -0.5\n", "robot2.temperature", [">= 0"]),
    (MINIMAL + "[robot2]\nstart = 'random'\n", "robot2.start", ['"uniform"']),
    (MINIMAL + "obstacles = [7]\n[robot2]\nstart = 7\n", "robot2.start", ["sink"]),
    (MINIMAL + "[robot2]\npolicy = 'stuck'\n", "robot2.stuck_cells", ["empty"]),
    (MINIMAL + "shelves = [2]\n[robot2]\nstuck_cells = [2]\n", "robot2.stuck_cells", ["shelf"]),
    (MINIMAL + "[robot2]\npolicy = 'theta'\n", "robot2.theta", ["missing", "125"]),
    (MINIMAL + "[robot2]\npolicy = 'theta'\nkernels = [0, 1]\ntheta = [1, 2, 3]\n",
     "robot2.theta", ["10", "got 3"]),
    (MINIMAL + "[robot2]\npolicy = 'theta'\nkernels = [0]\ntheta = [[1, 2, 3]]\n",
     "robot2.theta", ["arrays of 5"]),
    (MINIMAL + "[robot2]\nmobile_theta = [0, 1]\n", "robot2.mobile_theta", ["5"]),
    (MINIMAL + "[robot2]\nkernels = []\n", "robot2.kernels", ["empty"]),
    (MINIMAL + "[robot2]\npolicy = 'repulsive'\n", "robot2.policy", ["[robot1]"]),
    (MINIMAL + "obstacles = [0]\n[robot1]\n", "robot1.goal", ["sink"]),
    (MINIMAL + "obstacles = [24]\n[robot1]\ngoal = 3\n", "robot1.start", ["sink"]),
    (MINIMAL + "[robot1]\nstart = 30\n", "robot1.start", ["off the floor"]),
    (MINIMAL + "[robot2]\nstart = 24\n[robot1]\n", "robot1.start", ["robot2"]),
    (MINIMAL + "[robot1]\nplanner = 'astar'\n", "robot1.planner", ["em | vi", "astar"]),
    (MINIMAL + "[robot1]\nhorizon = 0\n", "robot1.horizon", [">= 1"]),
    (MINIMAL + "[robot1]\nspeed = 1\n", "robot1.speed", ["unknown key"]),
    ("robot1 = [1]\n" + MINIMAL, "robot1", ["table"]),
    (MINIMAL + "[inference]\ntemperature = 0\n", "inference.temperature", ["> 0", "0.0"]),
    (MINIMAL + "[inference]\ntemperature = -1.0\n", "inference.temperature", ["> 0", "-1.0"]),
    (MINIMAL + "[inference]\nkernels = [0, 99]\n", "inference.kernels", ["off the floor"]),
    (MINIMAL + "[inference]\nkernels = 'some'\n", "inference.kernels", ['"all"']),
    (MINIMAL + "[inference]\nstep = 'fast'\n", "inference.step", ['"auto"']),
    (MINIMAL + "[inference]\nstep = 0\n", "inference.step", ["> 0"]),
    (MINIMAL + "[inference]\nmomentum = 1\n", "inference.momentum", ["in [0, 1)"]),
    (MINIMAL + "[inference]\nlikelihood = 'fuzzy'\n", "inference.likelihood", ["exact"]),
    (MINIMAL + "[inference]\nmobile_kernel = true\n", "inference.mobile_kernel", ["[robot1]"]),
    (MINIMAL + "[inference]\nmin_iterations = 10\nmax_iterations = 5\n",
     "inference.max_iterations", [">= min_iterations"]),
    (MINIMAL + "[loop]\nalgorithm = 'multi'\n", "loop.algorithm", ["[robot1]"]),
    (MINIMAL + "[loop]\nbackend = 'unity'\n", "loop.backend", ["discrete | physics"]),
    (MINIMAL + "[loop]\ntrials = 0\n", "loop.trials", [">= 1"]),
    ("name = ''\n" + MINIMAL, "name", ["non-empty"]),
    ("name = 'a/b'\n" + MINIMAL, "name", ["folder"]),
    ("seed = -3\n" + MINIMAL, "seed", [">= 0"]),
    ("seed = 1.5\n" + MINIMAL, "seed", ["integer"]),
]


@pytest.mark.parametrize("text, key, words", BAD, ids=[f"{k}-{i}" for i, (_, k, _) in
                                                       enumerate(BAD)])
def test_bad_input(tmp_path, text, key, words):
    path = write(tmp_path, text)
    assert_one_line(error_of(path), str(path), key, *words)


def test_first_error_in_file_order_is_reported(tmp_path):
    text = "[floor]\nrows = 0\ncols = 0\n[inference]\ntemperature = 0\n"
    assert error_of(write(tmp_path, text)).key == "floor.rows"


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    assert_one_line(error_of(path), str(path), "-", "cannot read")


def test_directory_is_not_a_file(tmp_path):
    assert_one_line(error_of(tmp_path), str(tmp_path), "-", "cannot read")


def test_non_toml_file(tmp_path):
    path = tmp_path / "image.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    assert_one_line(error_of(path), str(path), "-", "not a TOML file")


def test_text_that_is_not_toml(tmp_path):
    path = write(tmp_path, '{"floor": {"rows": 5}}\n', "x.json")
    assert_one_line(error_of(path), str(path), "-", "invalid TOML")


def test_malformed_toml_names_the_key(tmp_path):
    path = write(tmp_path, "[floor]\nrows = 5 5\ncols = 5\n")
    assert_one_line(error_of(path), str(path), "floor.rows", "invalid TOML", "line 2")


def test_malformed_toml_without_a_key(tmp_path):
    path = write(tmp_path, MINIMAL + "[robot2\n")
    assert_one_line(error_of(path), str(path), "-", "invalid TOML")


def test_duplicate_key_is_a_toml_error(tmp_path):
    path = write(tmp_path, MINIMAL + "rows = 6\n")
    assert_one_line(error_of(path), str(path), "floor.rows", "invalid TOML")


def test_scenario_from_dict_rejects_a_non_table():
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict([1, 2])  # type: ignore[arg-type]
    assert_one_line(info.value, "<dict>", "-", "table")


def test_error_text_stays_one_line_and_pickles():
    err = ScenarioError("a\nb.toml", "k", "bad\u2028value\r\n")
    assert str(err) == "a b.toml: k: bad value"
    assert str(ScenarioError("my  file.toml", "-", "x")) == "my  file.toml: -: x"
    again = pickle.loads(pickle.dumps(err))
    assert (again.file, again.key, again.problem, str(again)) == (
        err.file, err.key, err.problem, str(err))


def test_scenarios_are_frozen():
    s = scenario_from_dict({"floor": {"rows": 2, "cols": 2}})
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.floor.rows = 3  # type: ignore[misc]


def test_kernel_widths_one_per_kernel_round_trip(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL + "[inference]\nkernels = [0, 4]\n"
                            "sigma = [1, 2.5]\n"))
    assert s.inference.sigma == (1.0, 2.5)
    again = load_scenario(write(tmp_path, scenario_to_toml(s), "again.toml"))
    assert again.inference == s.inference


def test_the_readme_is_short_and_points_at_the_generated_key_reference():
    from tests.helpers import ROOT

    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 150
    assert "docs/reference/keys.md" in readme and "make demo" in readme and "make test" in readme
    page = (ROOT / "docs" / "reference" / "keys.md").read_text()
    assert "_generated/keys.md" in page  # written at build time from the sections' docs


@pytest.mark.parametrize("patches, words", [
    ([{"cells": [9], "friction": 0.05}], ["patch 1: cells", "off the floor"]),
    ([{"cells": [4], "friction": 0}], ["patch 1: friction", "> 0"]),
    ([{"cells": [4]}], ["patch 1: missing friction"]),
    ([{"cells": [4], "friction": 1, "colour": "red"}], ["unknown key 'colour'"]),
    ([{"cells": [4], "friction": 1}, {"cells": [5, 4], "friction": 2}],
     ["cell 4 is in patch 1 and patch 2"]),
    (3, ["array of tables"]),
])
def test_floor_patches_are_validated(patches, words):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict({"floor": {"rows": 3, "cols": 3, "patches": patches}})
    assert_one_line(err.value, "<dict>", "floor.patches", *words)


def test_floor_patches_round_trip_and_refuse_shelves():
    raw = {"floor": {"rows": 3, "cols": 3, "friction": 0.9,
                     "patches": [{"cells": [4, 5], "friction": 0.05, "label": "oil"},
                                 {"cells": [0], "friction": 0.4}]}}
    sc = scenario_from_dict(raw)
    assert [p.label for p in sc.floor.patches] == ["oil", "patch"]
    assert scenario_from_dict(tomllib.loads(scenario_to_toml(sc))) == sc
    from proactive.sim.motion import make_floor

    mu = make_floor(sc.floor).cell_friction
    assert mu[4] == mu[5] == 0.05 and mu[0] == 0.4 and mu[1] == 0.9
    raw["floor"]["shelves"] = [5]
    with pytest.raises(ScenarioError, match="cell 5 of patch 'oil' is a shelf"):
        scenario_from_dict(raw)
