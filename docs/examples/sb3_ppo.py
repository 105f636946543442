"""Stable-Baselines3 PPO on the box-pushing env through SuperSuit, beside the companion's own learner.

PPO sees each robot as one slot of a vector env (SuperSuit's ``pettingzoo_env_to_vec_env_v1``):
three robots sharing one policy network, each acting on its own 13 state bits
(``observation="bits"``), all learning from the team reward of eq. (5). The companion's
single-agent Q-learner (Sec. III) trains on the same random scenes for as many pushes, and both
are tested greedily on the same maps: the Fig. 6 map and an open one whose goal lies 320 units
ahead (160 pushes of three robots straight on). The scale is declared by the arguments (default:
20,000 pushes per robot = 60,000 PPO agent-steps, rounds of at most 400 steps); the test suite
runs it at a tiny one.

Needs ``pip install torch==2.13.0 stable-baselines3`` (SuperSuit and PettingZoo come with boxpush).
Usage: ``python docs/examples/sb3_ppo.py [--pushes 20000] [--max-steps 400] [--test-rounds 3]``.
"""

from __future__ import annotations

import argparse

import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

import boxpush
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


def test_ppo(model: PPO, scene, rounds: int, max_steps: int) -> dict:
    """Greedy rounds of the PPO team on `scene`: success rate and mean steps."""
    env = parallel_env(observation="bits", max_cycles=max_steps)
    steps, wins = [], 0
    for r in range(rounds):
        obs, _ = env.reset(seed=r, options={"map": scene})
        while env.agents:
            actions = {a: int(model.predict(obs[a], deterministic=True)[0]) for a in env.agents}
            obs, _, _, _, infos = env.step(actions)
        steps.append(env.steps)
        wins += infos["robot_0"]["success"]
    return {"success": wins / rounds, "steps": sum(steps) / rounds}


def test_own(tables, scene, rounds: int, config) -> dict:
    """Greedy test rounds of the companion's learner on `scene` (`boxpush.evaluate`)."""
    log = boxpush.evaluate(tables, scene, rounds=rounds, config=config, exploration="greedy")
    return {"success": float(log.success.mean()), "steps": float(log.steps.mean())}


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pushes", type=int, default=20_000, help="training pushes of each robot")
    parser.add_argument("--max-steps", type=int, default=400, help="step limit of a round")
    parser.add_argument("--test-rounds", type=int, default=3, help="greedy test rounds per map")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    config = boxpush.Config(max_steps=args.max_steps)
    model = train_ppo(args.pushes, args.max_steps, args.seed)
    # the companion's learner: rounds of at most max_steps pushes, as many pushes in all at most
    own = boxpush.train("single", seeds=[args.seed], rounds=max(1, args.pushes // args.max_steps), config=config)
    rows = []
    for name, scene in [("fig6", boxpush.fig6_map()), ("open", boxpush.Map(box_xy=(200, 350), box_angle=0.0,
                                                                          goal_xy=(520, 350), name="open"))]:
        rows.append({"map": name, "learner": "SB3 PPO (shared policy)",
                     **test_ppo(model, scene, args.test_rounds, args.max_steps)})
        rows.append({"map": name, "learner": "boxpush single", **test_own(own.tables, scene, args.test_rounds, config)})
    for row in rows:
        print(f"{row['map']:5}  {row['learner']:24}  success {row['success']:.2f}  mean steps {row['steps']:.0f}")
    return rows


if __name__ == "__main__":
    main()
