"""The learner registry: names, registration from user code, and the checks it makes."""

import numpy as np
import pytest

from boxpush import Config, ConfigError, Learner, Map, get_learner, learner_names, register_learner
from boxpush.learners import EXPLORATION_MODES, SingleQ, TeamQ
from boxpush.training import seed_streams


def test_the_builtin_learners_are_registered_paper_first():
    """The paper's two learners come first, and every name maps to a class of the protocol."""
    names = learner_names()
    assert names[:2] == ("single", "team")
    assert get_learner("single") is SingleQ and get_learner("team") is TeamQ
    for name in names:
        assert get_learner(name).algorithm == name


@pytest.mark.parametrize("name", learner_names())
@pytest.mark.parametrize("exploration", EXPLORATION_MODES)
def test_every_learner_follows_the_protocol(name, exploration):
    """Each registered learner acts, learns, starts rounds, exports and restores its arrays as declared."""
    config = Config(algorithm=name, n_robots=2)
    cls = get_learner(name)
    B, S, m = 3, 4, 3
    learner = cls(config, B, seed_streams(range(B), config)[1], exploration=exploration, n_states=S, n_actions=m)
    assert isinstance(learner, Learner)
    specs = cls.array_specs(config, B, n_states=S, n_actions=m)
    assert list(specs)[0] == "q"
    saved = learner.export()
    got = {k: (v.shape, str(v.dtype)) for k, v in saved.items()}
    assert got == {k: (tuple(sh), dt) for k, (sh, dt) in specs.items()}
    rng = np.random.default_rng(0)
    on = np.ones(B, bool)
    learner.new_round(on)
    s = np.zeros(B, np.int64)
    for _ in range(20):
        a = learner.act(s, on)
        assert a.shape == (B, 2) and a.dtype == np.int64 and ((0 <= a) & (a < m)).all()
        s2 = rng.integers(0, S, B)
        learner.update(s, a, rng.normal(size=B), s2, np.zeros(B, bool), on)
        s = s2
    assert learner.greedy_actions(s).shape == (B, 2)
    assert any(not np.array_equal(saved[k], v) for k, v in learner.export().items())
    learner.restore(saved)
    assert all(np.array_equal(saved[k], v) for k, v in learner.export().items())
    assert cls.table_bytes(2, n_states=S, n_actions=m) > 0


def test_config_algorithm_validates_against_the_registry():
    """An unregistered algorithm is refused with the known names when its learner is checked (Config, which
    imports no learner, takes any well-formed name), and a malformed name by Config itself."""
    from boxpush.learners.registry import check_config

    with pytest.raises(ConfigError, match="single"):
        check_config(Config(algorithm="nope"))
    with pytest.raises(ConfigError, match="algorithm"):
        Config(algorithm="No pe")


def test_registration_refuses_bad_names_taken_names_and_non_learners():
    """A bad name, a taken name or a class missing protocol methods is refused."""
    with pytest.raises(ValueError, match="invalid"):
        register_learner("Bad Name", SingleQ)
    with pytest.raises(ValueError, match="taken"):
        register_learner("single", type("Other", (SingleQ,), {}))
    with pytest.raises(TypeError, match="lacks"):
        register_learner("empty", type("Empty", (), {}))
    with pytest.raises(KeyError, match="known"):
        get_learner("nope")


EASY = Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(420, 350), obstacles=((360, 520, 30),), name="easy")


def check_full_cycle(algo: str, tmp_path) -> None:
    """Train, checkpoint, resume, save, load, evaluate (every exploration mode) and render one learner."""
    import boxpush.io.files as bf
    from boxpush import Trainer, evaluate, load_tables, render_round, save_tables

    config = Config(max_steps=40, sync_rounds=2)
    straight = Trainer(algo, [0, 1], 4, config).run()
    t = Trainer(algo, [0, 1], 4, config)
    t.run_chunk()
    bf.save_checkpoint(tmp_path, t)
    resumed = bf.trainer_from_checkpoint(tmp_path).run()
    for name, a in straight.tables.arrays.items():
        assert resumed.tables.arrays[name].tobytes() == a.tobytes(), name
    assert resumed.log.equals(straight.log)
    save_tables(tmp_path / "t.npz", straight.tables)
    tables = load_tables(tmp_path / "t.npz", algo=algo)
    assert tables.config.rounds == 4 and set(tables.arrays) == set(straight.tables.arrays)
    for mode in EXPLORATION_MODES:
        ev = evaluate(tables, EASY, rounds=2, config=config, exploration=mode)
        assert len(ev) == 4 and ev.steps.between(1, 40).all()
    out = render_round(tables, EASY, path=tmp_path / "r.gif", every=20, dpi=20)
    assert out["frames"] >= 2 and (tmp_path / "r.gif").exists()


@pytest.mark.parametrize("algo", learner_names())
def test_every_registered_learner_trains_resumes_saves_evaluates_and_renders(algo, tmp_path):
    """The engine has no learner-specific branch: each registered learner goes through every stage."""
    check_full_cycle(algo, tmp_path)


def readme_learner_example() -> str:
    """The code block of docs/extending.md that follows the own-learner marker."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "extending.md").read_text(encoding="utf-8")
    after = text.split("<!-- example: own-learner -->", 1)[1]
    return after.split("```python\n", 1)[1].split("```", 1)[0]


def test_the_readme_learner_example_runs_and_its_learner_does_everything_a_builtin_does(tmp_path, monkeypatch,
                                                                                       capsys, learner_registry):
    """The book's own-learner block runs as written; its learner then trains, resumes from the CLI,
    saves, evaluates and renders like the built-in ones."""
    from boxpush.cli import app as cli

    monkeypatch.chdir(tmp_path)
    exec(compile(readme_learner_example(), "docs/extending.md", "exec"), {"__name__": "readme_example"})
    assert "egreedy" in learner_names() and (tmp_path / "runs" / "egreedy.npz").exists()
    assert "success" in capsys.readouterr().out
    check_full_cycle("egreedy", tmp_path)
    import boxpush.io.files as bf
    from boxpush import Trainer, load_tables

    flags = ["--algo", "egreedy", "--rounds", "4", "--max-steps", "30", "--checkpoint-every", "2"]
    assert cli.main(["train", *flags, "--out", str(tmp_path / "straight")]) == 0
    stopped = Trainer("egreedy", [0], 4, Config(max_steps=30, sync_rounds=2))
    stopped.run_chunk()  # a run stopped after its first chunk
    (tmp_path / "resumed").mkdir()
    bf.save_checkpoint(tmp_path / "resumed", stopped)
    assert cli.main(["train", *flags, "--out", str(tmp_path / "resumed"), "--resume"]) == 0
    a, b = (load_tables(tmp_path / d / "tables.npz") for d in ("straight", "resumed"))
    assert a.q.tobytes() == b.q.tobytes()


def test_entry_points_of_the_group_register_their_learners(learner_registry):
    """An installed package's entry point in group boxpush.learners becomes an algorithm name."""
    from importlib.metadata import EntryPoint

    from boxpush.learners import registry

    ep = EntryPoint("plugged", "boxpush.learners.hysteretic_q:HystereticQ", registry.ENTRY_POINT_GROUP)
    registry.register_entry_points([ep])
    assert "plugged" in learner_names() and Config(algorithm="plugged").algorithm == "plugged"
    assert get_learner("hysteretic").algorithm == "hysteretic"  # the built-in keeps its name
