"""Stable-Baselines3 PPO on the box-pushing env through SuperSuit, with no adapter code.

PPO sees each robot as one slot of a vector env (SuperSuit's ``pettingzoo_env_to_vec_env_v1``):
three robots sharing one policy network, each acting on its own 13 state bits
(``observation="bits"``), all learning from the team reward of eq. (5); ``concat_vec_envs_v1``
runs two copies, and the env's ``TimeLimit.truncated`` info makes PPO bootstrap at the step
limit. `greedy_ppo` is the robots' greedy policy for testing; ``docs/examples/compare.py`` runs
it beside the other learners at a declared scale.

Needs ``pip install torch==2.13.0 stable-baselines3`` (SuperSuit and PettingZoo come with boxpush).
"""

from __future__ import annotations

import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

from boxpush.env import parallel_env


def train_ppo(pushes: int, max_steps: int, seed: int) -> PPO:
    """PPO with one policy shared by the robots, two env copies, trained for `pushes` pushes of each robot."""
    env = parallel_env(observation="bits", max_cycles=max_steps)
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=0, base_class="stable_baselines3")
    set_random_seed(seed)  # torch and numpy; PPO(seed=...) would call vec.seed, which SuperSuit's ConcatVecEnv lacks
    vec.venv.reset(seed=seed)  # copy i starts its scenes from seed + i; later resets go on from there
    model = PPO("MlpPolicy", vec, n_steps=128, batch_size=96, n_epochs=4, verbose=0, device="cpu")
    model.learn(total_timesteps=pushes * env.config.n_robots)
    vec.close()
    return model


def greedy_ppo(model: PPO):
    """The robots' greedy joint policy: observations by robot -> the shared policy's deterministic action for each."""
    return lambda obs: {a: int(model.predict(o, deterministic=True)[0]) for a, o in obs.items()}
