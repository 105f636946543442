"""Stable-Baselines3 PPO, skrl's IPPO and the companion's own learners on the same maps and budget.

Each learner trains on the same random scenes (the env's and the companion's scene generator,
from one seed) for the same budget: `--rounds` rounds of at most `--max-steps` steps. The
companion's single-agent Q (Sec. III) and Team Q (Sec. IV) train for those rounds
(`boxpush.train`); PPO and IPPO, which count in steps, for rounds x max-steps pushes of each
robot (as many as the companion's learners make at most: their rounds end early at the goal).
Every learner is then tested greedily on the same two maps, the Fig. 6 map and an open one
whose goal lies 320 units ahead (160 pushes of three robots straight on), in `--test-rounds`
rounds of each map: the success rate and the mean steps of a round (the step limit when the box
never arrives), as `boxpush.evaluate` counts them, and each learner's training in CPU-seconds
(torch held to one thread).

Needs ``pip install torch==2.13.0 stable-baselines3 skrl==1.4.3``.
Usage: ``python docs/examples/compare.py [--rounds 50] [--max-steps 200] [--test-rounds 3]``.
"""

from __future__ import annotations

import argparse
import time

from sb3_ppo import greedy_ppo, train_ppo
from skrl_ippo import greedy_ippo, train_ippo

import boxpush
from boxpush.env import parallel_env

MAPS = {"fig6": boxpush.fig6_map(),
        "open": boxpush.Map(box_xy=(200, 350), box_angle=0.0, goal_xy=(520, 350), name="open")}
LEARNERS = ("sb3-ppo", "skrl-ippo", "single", "team")


def test_policy(act, scene, rounds: int, max_steps: int) -> dict:
    """Greedy rounds of a joint policy `act` (observations by robot -> actions by robot) on `scene`."""
    env = parallel_env(observation="bits", max_cycles=max_steps)
    steps, wins = [], 0
    for r in range(rounds):
        obs, _ = env.reset(seed=r, options={"map": scene})
        while env.agents:
            obs, _, _, _, infos = env.step(act(obs))
        steps.append(env.steps)
        wins += infos["robot_0"]["success"]
    return {"success": wins / rounds, "steps": sum(steps) / rounds}


def test_own(tables, scene, rounds: int, config) -> dict:
    """Greedy test rounds of a companion learner's tables on `scene` (`boxpush.evaluate`)."""
    log = boxpush.evaluate(tables, scene, rounds=rounds, config=config, exploration="greedy")
    return {"success": float(log.success.mean()), "steps": float(log.steps.mean())}


def trained(learner: str, args) -> tuple[str, callable]:
    """Train `learner` for the budget of `args`; its label and a function testing it on a scene."""
    pushes, config = args.rounds * args.max_steps, boxpush.Config(max_steps=args.max_steps)
    if learner == "sb3-ppo":
        act = greedy_ppo(train_ppo(pushes, args.max_steps, args.seed))
        return "SB3 PPO (shared policy)", lambda scene: test_policy(act, scene, args.test_rounds, args.max_steps)
    if learner == "skrl-ippo":
        act = greedy_ippo(train_ippo(pushes, args.max_steps, args.seed))
        return "skrl IPPO", lambda scene: test_policy(act, scene, args.test_rounds, args.max_steps)
    tables = boxpush.train(learner, seeds=[args.seed], rounds=args.rounds, config=config).tables
    return f"boxpush {learner}", lambda scene: test_own(tables, scene, args.test_rounds, config)


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=50, help="training rounds (PPO, IPPO: rounds x max-steps pushes)")
    parser.add_argument("--max-steps", type=int, default=200, help="step limit of a round")
    parser.add_argument("--test-rounds", type=int, default=3, help="greedy test rounds per map")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--learners", nargs="+", choices=LEARNERS, default=list(LEARNERS))
    args = parser.parse_args(argv)
    import torch

    # one thread: CPU-seconds are then one core's work, as the companion's learners' are (torch's
    # idle threads spin, so on a shared machine a multi-threaded run's CPU-seconds swell)
    torch.set_num_threads(1)
    rows = []
    for learner in args.learners:
        start = time.process_time()
        label, test = trained(learner, args)
        seconds = time.process_time() - start
        for name, scene in MAPS.items():
            rows.append({"map": name, "learner": label, "train_cpu_s": seconds, **test(scene)})
    print(f"{args.rounds} rounds of at most {args.max_steps} steps, seed {args.seed}, "
          f"{args.test_rounds} greedy test rounds per map")
    for row in sorted(rows, key=lambda r: r["map"]):
        print(f"{row['map']:5}  {row['learner']:24}  success {row['success']:.2f}  mean steps {row['steps']:5.0f}"
              f"  training {row['train_cpu_s']:6.1f} CPU-s")
    return rows


if __name__ == "__main__":
    main()
