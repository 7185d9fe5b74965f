import tomllib

import pytest

from sourceseek import ScenarioError, UnknownNameError
from sourceseek.scenarios.running import run_scenario
from sourceseek.scenarios.scenario import builtin_names, load_scenario, parse_scenario


def test_builtin_scenarios_load_and_round_trip():
    assert "paper-sim" in builtin_names()
    for name in builtin_names():
        sc = load_scenario(name)
        again = parse_scenario(tomllib.loads(sc.to_toml()), name)
        assert again == sc


def test_paper_sim_has_the_papers_numbers():
    sc = load_scenario("paper-sim")
    g = sc.controllers["gekf"]
    assert (g["dither_frequency"], g["objective_gain"], g["turn_rate"], g["hpf_gain"]) == (
        120.0,
        0.3,
        3.0,
        1.0,
    )
    assert (g["initial_amplitude"], g["adaptation_rate"], g["stop_threshold"]) == (
        1.0,
        0.0105,
        0.01,
    )
    assert (
        g["sample_time"],
        g["substeps"],
        g["process_noise"],
        g["measurement_noise"],
        g["initial_covariance"],
    ) == (0.01, 10, 0.0005, 0.00999, 4.0)
    assert sc.robot.start == (2.0, 2.0) and sc.duration == 600.0 and sc.clock == "continuous"


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


BASE = load_scenario("paper-sim").to_toml()


def test_unknown_key_fails_naming_it(tmp_path):
    p = _write(tmp_path, BASE.replace("[robot]\n", "[robot]\nstrat = [1.0, 1.0]\n"))
    with pytest.raises(ScenarioError, match="robot.strat"):
        load_scenario(p)


def test_unknown_controller_parameter_fails_naming_it(tmp_path):
    p = _write(tmp_path, BASE.replace("[controllers.gekf]\n", "[controllers.gekf]\nlamda = 1.0\n"))
    with pytest.raises(ScenarioError, match="lamda"):
        load_scenario(p)


def test_wrong_type_fails_naming_key(tmp_path):
    p = _write(tmp_path, BASE.replace("duration = 600.0", 'duration = "long"'))
    with pytest.raises(ScenarioError, match="duration"):
        load_scenario(p)


def test_invalid_controller_value_fails(tmp_path):
    p = _write(tmp_path, BASE.replace("dither_frequency = 120.0", "dither_frequency = -1.0", 1))
    with pytest.raises(ScenarioError, match="dither_frequency"):
        load_scenario(p)


def test_unknown_controller_in_file(tmp_path):
    p = _write(tmp_path, BASE + "\n[controllers.zhang2]\n")
    with pytest.raises(ScenarioError, match="zhang2"):
        load_scenario(p)


def test_not_toml(tmp_path):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(_write(tmp_path, "name = [unclosed"))


def test_unknown_scenario_name_lists_builtins():
    with pytest.raises(UnknownNameError, match="paper-sim"):
        load_scenario("paper-sims")


def test_missing_file():
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario("nowhere/x.toml")


def test_unknown_controller_at_run_time():
    with pytest.raises(UnknownNameError, match="controller"):
        run_scenario(load_scenario("paper-sim"), ["gekf", "nope"], duration=1.0)


def test_run_override_duration_and_seed():
    runs = run_scenario(load_scenario("paper-sim"), ["durr"], duration=2.0, seed=5)
    assert runs[0].time[-1] == pytest.approx(2.0) and runs[0].seed == 5


def test_a_folder_named_like_a_builtin_does_not_hide_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper-sim").mkdir()  # e.g. made by `--out paper-sim`
    assert load_scenario("paper-sim").name == "paper-sim"


def test_a_map_field_is_read_once_per_scenario(tmp_path, monkeypatch):
    import numpy as np

    from sourceseek.designs import Durr
    from sourceseek.world import fields

    grid = tmp_path / "g.npy"
    np.save(grid, np.add.outer(np.arange(5.0), np.arange(5.0)))
    data = load_scenario("paper-sim").model_dump(mode="json", exclude_none=True)
    data["field"] = {"type": "map", "path": str(grid), "spacing": 1.0}
    sc = parse_scenario(data)
    calls = []
    real = fields.MapField.from_file.__func__
    monkeypatch.setattr(
        fields.MapField,
        "from_file",
        classmethod(lambda cls, *a, **k: calls.append(1) or real(cls, *a, **k)),
    )
    for seed in range(3):
        sc.simulate(Durr(), seed=seed, duration=0.5)
    assert len(calls) == 1


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("name", "../../x", "name: must be 1-100 letters"),
        ("name", "/tmp/abs", "name: must be 1-100 letters"),
        ("name", "", "name: must be 1-100 letters"),
        ("name", "a..b", "without '..'"),
        ("duration", True, "duration: must be a number, not bool True"),
        ("duration", "10", "duration: must be a number, not str '10'"),
        ("duration", float("inf"), "duration: Input should be a finite number"),
        ("plant_step", float("nan"), "plant_step: Input should be a finite number"),
    ],
)
def test_unsafe_names_and_coerced_or_non_finite_numbers_fail_at_load(key, value, needle):
    data = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)
    data[key] = value
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(data)
    assert needle in str(exc.value)
    assert all(len(line) < 300 for line in str(exc.value).splitlines())  # one short line each


def test_design_parameters_refuse_strings_booleans_and_non_finite_values():
    from sourceseek.designs import GekfEsc
    from sourceseek.errors import ParameterError

    for kw, needle in (
        ({"sample_time": "0.1"}, "sample_time = '0.1'"),
        ({"substeps": True}, "substeps = True"),
        ({"turn_rate": float("nan")}, "turn_rate = nan; allowed: a finite number"),
        ({"adaptation_rate": float("inf")}, "adaptation_rate = inf"),
    ):
        with pytest.raises(ParameterError, match=needle.replace("(", r"\(").replace(".", r"\.")):
            GekfEsc(**kw)
