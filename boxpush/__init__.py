"""boxpush: a reproducible companion to Wang & de Silva (IROS 2006), multi-robot box-pushing
with single-agent Q-learning vs. Team Q-learning.

Public API::

    import boxpush
    cfg = boxpush.Config()                                   # the paper's parameters
    res = boxpush.train("single", seeds=[0, 1, 2], rounds=500)
    res.log                                                  # one row per round
    test = boxpush.evaluate(res.tables, boxpush.fig6_map(), rounds=50)
"""

import sys as _sys

if _sys.argv[:1] == ["-m"]:  # `python -m boxpush ...`: the package is imported before the CLI runs
    import os as _os
    import signal as _signal

    def _interrupted_early(signum, frame):  # Ctrl-C while the libraries load: one line, no traceback
        _os.write(2, b"python -m boxpush: interrupted; nothing was written\n")
        _os._exit(130)

    _signal.signal(_signal.SIGINT, _interrupted_early)


# The public API, loaded on first use (PEP 562): `import boxpush` and `python -m boxpush --help`
# then cost a few hundred milliseconds, not the seconds that numba, pandas and pymunk take.
_EXPORTS = {
    "config": ("Config", "ConfigError", "Map", "fig6_map", "load_map", "map_names"),
    "env": ("BoxPushingEnv",),
    "evaluation": ("evaluate", "rounds_to_success"),
    "io.files": ("FileFormatError", "load_tables", "save_tables"),
    "io.logs": ("load_log", "save_log"),
    "learners": ("Learner", "SingleQ", "TabularLearner", "TeamQ", "boltzmann_probabilities", "glie_epsilon",
                 "q_update"),
    "study.maps": ("test_maps",),
    "study.multiverse": ("study_tables",),
    "study.pretrained": ("pretrained",),
    "learners.registry": ("get_learner", "learner_names", "register_learner"),
    "figures.rendering": ("draw_frame", "render_round", "save_gif", "save_png"),
    "engine.reward": ("r_distance", "r_obstacle", "r_rotation", "reward", "rewards", "total_reward"),
    "study.schedule": ("Progress", "job_cost"),
    "engine.state": ("N_STATES", "decode_state", "encode_state", "encode_states"),
    "study.sweep": ("Job", "SweepError", "make_jobs", "run_sweep"),
    "training": ("Tables", "Trainer", "TrainResult", "train"),
    "engine.world": ("ACTION_LAYOUT", "ACTION_NAMES", "N_ACTIONS", "Worlds", "action_geometry", "random_map"),
}
_HOME = {name: module for module, names in _EXPORTS.items() for name in names}



def __getattr__(name: str):
    """Load a public name's module the first time the name is used."""
    module = _HOME.get(name)
    if module is None:
        raise AttributeError(f"module 'boxpush' has no attribute {name!r}")
    from importlib import import_module

    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))


__version__ = "0.1.0"

__all__ = [
    "ACTION_LAYOUT",
    "ACTION_NAMES",
    "BoxPushingEnv",
    "Job",
    "Learner",
    "TabularLearner",
    "SweepError",
    "N_ACTIONS",
    "N_STATES",
    "Config",
    "FileFormatError",
    "ConfigError",
    "Map",
    "Progress",
    "SingleQ",
    "Tables",
    "TeamQ",
    "TrainResult",
    "Trainer",
    "Worlds",
    "__version__",
    "action_geometry",
    "boltzmann_probabilities",
    "decode_state",
    "draw_frame",
    "encode_state",
    "encode_states",
    "evaluate",
    "fig6_map",
    "get_learner",
    "glie_epsilon",
    "job_cost",
    "learner_names",
    "load_log",
    "load_map",
    "load_tables",
    "map_names",
    "make_jobs",
    "q_update",
    "register_learner",
    "r_distance",
    "r_obstacle",
    "r_rotation",
    "random_map",
    "render_round",
    "reward",
    "rewards",
    "rounds_to_success",
    "run_sweep",
    "save_gif",
    "save_log",
    "save_png",
    "save_tables",
    "total_reward",
    "pretrained",
    "study_tables",
    "test_maps",
    "train",
]
