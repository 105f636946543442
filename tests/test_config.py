"""Tests of boxpush.config: the paper's defaults and refusal of invalid values."""

import math

import pytest

from boxpush import Config, ConfigError, Map, fig6_map, load_map


def test_defaults_are_the_papers_values():
    """Config() carries every value of Sec. V."""
    c = Config()
    assert (c.beta, c.tau, c.epsilon, c.c_f, c.c_t, c.c_d) == (0.9, 0.9, 0.8, 0.2, 0.02, 0.5)
    assert (c.w1, c.w2, c.w3, c.l, c.max_steps, c.rounds) == (0.7, 0.05, 0.25, 10.0, 5000, 10000)
    assert c.arena_size == (950.0, 700.0) and c.box_size == (120.0, 80.0)
    assert c.robot_radius == 2.0 and c.n_robots == 3 and c.tau_decay == 0.999


@pytest.mark.parametrize(
    "field, value",
    [("beta", -0.1), ("beta", 1.5), ("epsilon", 1.2), ("tau", 0.0), ("tau", -1.0), ("w1", 0.8),
     ("algorithm", "Nash Q"), ("n_robots", 0), ("max_steps", -5), ("glie_c", 2.0), ("push_force", 0.0),
     ("n_obstacles_train", (5, 2)), ("rounds", 2.5)],
)
def test_invalid_values_are_refused_with_field_and_value(field, value):
    """A bad value raises ConfigError naming the field and the value."""
    with pytest.raises(ConfigError) as e:
        Config(**{field: value})
    msg = str(e.value)
    assert (field in msg or "weights" in msg) and (repr(value) in msg or str(value) in msg or "sum" in msg)


def test_weights_must_sum_to_one():
    """w1 + w2 + w3 = 1 (eq. 5) is enforced."""
    with pytest.raises(ConfigError, match="sum to 1"):
        Config(w1=0.5, w2=0.2, w3=0.2)
    Config(w1=0.5, w2=0.25, w3=0.25)


def test_map_with_box_on_an_obstacle_is_refused():
    """A map whose box start overlaps an obstacle is refused when the config is made."""
    bad = Map(box_xy=(200, 200), box_angle=0.0, goal_xy=(700, 500), obstacles=((250, 200, 20),))
    with pytest.raises(ConfigError, match="overlaps obstacle 0"):
        Config(map=bad)


def test_map_with_box_outside_arena_or_overlapping_obstacles_is_refused():
    """Box outside the arena and overlapping obstacles are refused."""
    with pytest.raises(ConfigError, match="inside the"):
        Config(map=Map(box_xy=(20, 20), box_angle=0.0, goal_xy=(700, 500)))
    with pytest.raises(ConfigError, match="overlap"):
        Config(map=Map(box_xy=(200, 200), box_angle=0.0, goal_xy=(700, 500),
                       obstacles=((500, 500, 30), (530, 500, 30))))


def test_friction_holds_one_robot_but_not_two():
    """The default physics constants make one push weaker than friction and two stronger."""
    c = Config()
    assert c.push_force < c.friction_force < 2 * c.push_force
    assert c.l * c.push_force < c.friction_torque < 2 * c.l * c.push_force


def test_config_round_trips_through_dict():
    """to_dict / from_dict give back an equal config, map included."""
    c = Config(tau_min=0.05, map=fig6_map())
    assert Config.from_dict(c.to_dict()) == c
    with pytest.raises(ConfigError, match="unknown"):
        Config.from_dict({"nope": 1})


def test_fig6_map_has_eleven_obstacles():
    """The fixed test map of Figs. 6-7 has 11 obstacles and a far goal."""
    m = fig6_map()
    assert len(m.obstacles) == 11
    assert math.dist(m.box_xy, m.goal_xy) > 500


def test_load_map_refuses_missing_and_corrupt_files(tmp_path):
    """A missing or non-JSON map file gives a ConfigError naming the file."""
    with pytest.raises(ConfigError, match="no such map"):
        load_map(tmp_path / "none.json")
    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(ConfigError, match="bad.json"):
        load_map(p)


def test_a_damaged_shipped_map_is_refused_naming_its_file(tmp_path, monkeypatch):
    """A shipped map (package data) cut in a string, or no map at all, raises ConfigError naming its file
    and where it breaks (json's "Unterminated string starting at: line 6 column 3" named nothing)."""
    import boxpush.config as bc

    text = (bc.maps_dir() / "fig6.json").read_text()
    cut = text[: text.index('"goal_xy"') + 4]  # inside a string
    (tmp_path / "fig6.json").write_text(cut)
    (tmp_path / "fig5.json").write_text('{"name": "fig5"}')
    monkeypatch.setattr(bc, "maps_dir", lambda: tmp_path)
    with pytest.raises(ConfigError, match=r"fig6.json: not a valid JSON map: not valid JSON \(Unterminated string"):
        load_map("fig6")
    with pytest.raises(ConfigError, match=f"{tmp_path / 'fig5.json'}: "):
        load_map("fig5")


def test_shipped_maps_load_by_name_and_by_path():
    """load_map takes a shipped map's name (package data) or a file path; an unknown name is refused."""
    from boxpush import map_names

    assert {"fig5", "fig6"} <= set(map_names())
    assert load_map("fig6") == fig6_map() and len(load_map("fig5").obstacles) == len(load_map("fig5").obstacles)
    assert load_map("data/maps/fig6.json") == fig6_map()  # the repository's old path still works
    with pytest.raises(ConfigError, match="no such map; the shipped maps are fig5, fig6"):
        load_map("fig99")


def test_a_built_wheel_ships_the_maps_and_loads_them_outside_the_repository(tmp_path):
    """`pip wheel .` puts boxpush/data/maps/**.json in the wheel; installed from it, load_map('fig6') works."""
    import subprocess
    import sys
    import zipfile
    from pathlib import Path

    pytest.importorskip("setuptools", minversion="77")  # the test extra installs it
    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "-w", str(tmp_path / "dist"), str(root)], check=True, capture_output=True, cwd=tmp_path)
    (wheel,) = (tmp_path / "dist").glob("boxpush-*.whl")
    with zipfile.ZipFile(wheel) as z:
        assert {"boxpush/data/maps/fig5.json", "boxpush/data/maps/fig6.json",
                "boxpush/data/maps/families/random11.json"} <= set(z.namelist())
        z.extractall(tmp_path / "site")
    code = "import boxpush; print(boxpush.__file__, len(boxpush.load_map('fig6').obstacles))"
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(tmp_path / "site")}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                          check=True)
    where, n = done.stdout.split()
    assert where.startswith(str(tmp_path / "site")) and n == "11"


def test_public_names_are_the_objects_whatever_was_imported_before():
    """boxpush.reward stays the function of eq. 2 after its module is imported; every public name resolves."""
    import subprocess
    import sys

    code = ("import boxpush.engine.reward, boxpush\nassert callable(boxpush.reward) and boxpush.reward.__module__ == "
            "'boxpush.engine.reward', boxpush.reward\nfor n in boxpush.__all__: getattr(boxpush, n)\n"
            "from boxpush import reward\nassert reward.__name__ == 'reward'\nprint('ok')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.strip() == "ok", r.stderr


# --------------------------------------------------------------------------- the learners' own parameters

OLD_KEYS = {  # sha256 of json.dumps(Config().replace(**setting).to_dict()), recorded before the parameters left Config
    "default": "10e9836bb9490763135864fe3ecea6cebe403abad060214b6047f6b80d18d36b",
    "lenient": "32b644e8e76c6d05ce5e30520370a56ba1dd4d3501ce1341f6834cb855e33abe",
    "hysteretic": "cc5d7f039fbc06ee70645434509b2beef460928244be3ce3a6d5b845cf470a72",
    "distributed": "951547ebdc4f72aa756aa482f2c78a8c37aa22aae419492b6cfe6d8314c5da35",
}


def _learner_settings():
    return {"default": {}, "lenient": {"algorithm": "lenient", "lenient_alpha": 0.1, "lenient_theta": 1e7},
            "hysteretic": {"algorithm": "hysteretic", "hysteretic_decrease": 0.8},
            "distributed": {"algorithm": "distributed", "distributed_q0": 1.5}}


def test_config_keys_are_those_of_when_the_learner_parameters_were_config_fields():
    """Config.to_dict gives the same JSON, byte for byte, as when the 11 learner parameters were fields of
    Config (every cache key stays), and old dicts load back to the same config."""
    import hashlib
    import json

    for name, setting in _learner_settings().items():
        config = Config().replace(**setting)
        text = json.dumps(config.to_dict())
        assert hashlib.sha256(text.encode()).hexdigest() == OLD_KEYS[name], name
        assert Config.from_dict(json.loads(text)) == config


def test_config_knows_no_learner_and_each_learner_owns_its_parameters():
    """No Config field is a learner parameter; each learner's Params names them with its prefix and reads
    the config's values; a bad value, or a parameter the config's learner does not read, is refused when the
    learner is made, naming the learner whose parameter it is."""
    import dataclasses

    from boxpush.learners import get_learner
    from boxpush.learners.lenient_q import LenientParams
    from boxpush.learners.registry import check_config, learner_params
    from boxpush.training import seed_streams

    fields = {f.name for f in dataclasses.fields(Config)}
    assert not {f for f in fields if f.startswith(("lenient_", "hysteretic_", "distributed_"))}
    assert LenientParams.names()["lenient_theta"] == "theta"
    config = Config(algorithm="lenient", params=LenientParams(alpha=0.1))
    assert config.params == (("lenient_alpha", 0.1),)
    params = learner_params(get_learner("lenient"), config)
    assert params.alpha == 0.1 and params.theta == 1.0
    assert config == Config(algorithm="lenient").replace(lenient_alpha=0.1) == Config.from_dict(config.to_dict())
    assert Config(params={"lenient_theta": 1.0}) == Config()  # a default of results version 1 is not kept
    assert get_learner("lenient").Params is LenientParams
    with pytest.raises(ConfigError, match=r"Config.lenient_theta = -1 is invalid: must be a number > 0"):
        check_config(Config(algorithm="lenient", params={"lenient_theta": -1}))
    with pytest.raises(ConfigError, match="Config.hysteretic_decrease = 2 is invalid"):
        check_config(Config.from_dict({"algorithm": "hysteretic", "hysteretic_decrease": 2}))
    with pytest.raises(ConfigError, match="lenient_theta: a parameter of learner 'lenient', not of 'single'"):
        check_config(Config(params={"lenient_theta": 2.0}))
    with pytest.raises(ConfigError, match="no field 'lenient_nope' and no learner a parameter"):
        check_config(Config().replace(lenient_nope=1))
    with pytest.raises(ConfigError, match="not of 'single'"):  # making the learner checks the same
        get_learner("single")(Config(params={"lenient_theta": 2.0}), 1, seed_streams([0], Config())[1])
    with pytest.raises(ConfigError, match="unknown Config field 'beta'"):
        Config(params={"beta": 0.5})  # a field is not a learner's parameter


def test_the_results_v1_record_of_config_is_the_learners_own_defaults():
    """Config's record of the parameters of results version 1 (listed in every key) names exactly the
    parameters of the learners marked RESULTS_V1, with their declared defaults, in registration order."""
    from boxpush.config import RESULTS_V1_PARAMS
    from boxpush.learners.registry import learner_parameters

    declared = {name: params.defaults()[name] for name, params in learner_parameters().items() if params.RESULTS_V1}
    assert list(declared.items()) == list(RESULTS_V1_PARAMS.items())


def test_a_new_learner_with_one_parameter_needs_no_edit_of_config(learner_registry):
    """A learner registered with a Params class of one field: Config takes the parameter by name, the registry
    checks it, the learner reads it; a config that does not give it keeps its key."""
    import json
    from dataclasses import dataclass

    from boxpush.learners import registry
    from boxpush.learners.params import LearnerParams
    from boxpush.learners.single_q import SingleQ

    before = json.dumps(Config().to_dict())

    @dataclass(frozen=True)
    class ScaledParams(LearnerParams):
        PREFIX = "scaled_"
        gain: float = 1.0

        def problems(self, config):
            return None if 0 < self.gain <= 10 else self.bad("gain", "a number in (0, 10]")

    class ScaledQ(SingleQ):
        Params = ScaledParams

    learner_registry.register_learner("scaled", ScaledQ)
    config = Config(algorithm="scaled").replace(scaled_gain=2.0)
    assert config.to_dict()["scaled_gain"] == 2.0 and Config.from_dict(config.to_dict()) == config
    assert json.dumps(Config().to_dict()) == before  # a later learner's parameter is listed only when given
    with pytest.raises(ConfigError, match="Config.scaled_gain = 20 is invalid"):
        registry.check_config(config.replace(scaled_gain=20))
    assert ScaledParams.of(config).gain == 2.0
