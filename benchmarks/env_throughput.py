"""Agent-steps per second of the box-pushing env as the field's libraries drive it, beside mpe2 and VMAS.

One run, one machine, medians of `--repeats` runs of each row, interleaved (row by row within
each repeat, so a change in the machine's load falls on every row alike). An agent-step is one
robot's (one agent's) action applied and its observation returned: an env step of three robots
counts three. Rows:

- boxpush, the raw PettingZoo parallel env (``boxpush.env.parallel_env``), random actions,
  reset when a round ends (rounds of at most 200 steps), observations as the state code and as
  the 13 bits (``observation="bits"``);
- boxpush through SuperSuit (``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``, two
  copies in this process, as docs/examples/sb3_ppo.py runs it), random actions;
- boxpush under Stable-Baselines3 PPO learning (``model.learn``: stepping, rollouts and updates);
- mpe2 ``simple_spread_v4`` (3 agents, its default 25-step episodes), the raw parallel env,
  random actions, the same loop as boxpush's;
- VMAS ``transport`` (its default 4 agents), stepping 1 and 32 worlds in one object, random
  continuous actions, on the CPU.

Both the wall-clock rate and the rate per CPU-second of this process are printed, with the
machine's load average before and after: on a shared machine the wall-clock rate falls with the
load, the CPU rate much less (torch is held to one thread, so the CPU rate is one core's).

Needs the examples' environment (`make test` builds it in build/examples) and, for the two other
simulators, ``build/examples/bin/python -m pip install mpe2==1.2.0 vmas==1.5.2``.
Usage: ``build/examples/bin/python benchmarks/env_throughput.py [--repeats 3] [--seconds 3]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import time

import numpy as np


def random_parallel_steps(env, seconds: float, seed: int = 0) -> tuple[int, float, float]:
    """Step a PettingZoo parallel env with random actions for about `seconds`; (agent-steps, wall s, CPU s)."""
    for agent in env.possible_agents:
        env.action_space(agent).seed(seed)
    env.reset(seed=seed)
    count, wall0, cpu0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - wall0 < seconds:
        for _ in range(50):
            if not env.agents:
                env.reset()
            actions = {a: env.action_space(a).sample() for a in env.agents}
            count += len(actions)
            env.step(actions)
    return count, time.perf_counter() - wall0, time.process_time() - cpu0


def boxpush_raw(observation: str):
    """The boxpush parallel env, rounds of at most 200 steps."""
    from boxpush.env import parallel_env

    return lambda seconds: random_parallel_steps(parallel_env(observation=observation, max_cycles=200), seconds)


def boxpush_supersuit(seconds: float) -> tuple[int, float, float]:
    """Two boxpush copies through SuperSuit's vector env (each robot one slot), random actions."""
    import supersuit as ss

    from boxpush.env import parallel_env

    env = parallel_env(observation="bits", max_cycles=200)
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=0, base_class="stable_baselines3")
    vec.venv.reset(seed=0)
    rng = np.random.default_rng(0)
    count, wall0, cpu0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - wall0 < seconds:
        for _ in range(50):
            vec.step(rng.integers(0, 6, vec.num_envs))
            count += vec.num_envs
    result = count, time.perf_counter() - wall0, time.process_time() - cpu0
    vec.close()
    return result


def boxpush_ppo(seconds: float) -> tuple[int, float, float]:
    """Stable-Baselines3 PPO learning on the boxpush vector env (docs/examples/sb3_ppo.py's settings)."""
    import supersuit as ss
    from stable_baselines3 import PPO

    from boxpush.env import parallel_env

    env = parallel_env(observation="bits", max_cycles=200)
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=0, base_class="stable_baselines3")
    vec.venv.reset(seed=0)
    model = PPO("MlpPolicy", vec, n_steps=128, batch_size=96, n_epochs=4, verbose=0, device="cpu", seed=None)
    steps = 768 * max(1, round(seconds))  # whole rollouts (128 steps x 6 slots)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=steps)
    result = model.num_timesteps, time.perf_counter() - wall0, time.process_time() - cpu0
    vec.close()
    return result


def mpe2_spread(seconds: float) -> tuple[int, float, float]:
    """mpe2's simple_spread_v4 parallel env (3 agents, 25-step episodes), random actions."""
    from mpe2 import simple_spread_v4

    return random_parallel_steps(simple_spread_v4.parallel_env(), seconds)


def vmas_transport(n_worlds: int):
    """VMAS transport, `n_worlds` worlds in one object, random continuous actions on the CPU."""
    def run(seconds: float) -> tuple[int, float, float]:
        import torch
        import vmas

        env = vmas.make_env("transport", num_envs=n_worlds, device="cpu", continuous_actions=True, seed=0)
        env.reset()
        count, wall0, cpu0 = 0, time.perf_counter(), time.process_time()
        while time.perf_counter() - wall0 < seconds:
            for _ in range(20):
                actions = [torch.rand(n_worlds, 2) * 2 - 1 for _ in env.agents]
                _, _, dones, _ = env.step(actions)
                for i in torch.nonzero(dones).flatten().tolist():
                    env.reset_at(i)
                count += n_worlds * len(env.agents)
        return count, time.perf_counter() - wall0, time.process_time() - cpu0
    return run


ROWS = {
    "boxpush, raw parallel env (state code)": boxpush_raw("code"),
    "boxpush, raw parallel env (13 bits)": boxpush_raw("bits"),
    "boxpush, SuperSuit vec env (2 copies)": boxpush_supersuit,
    "boxpush, SB3 PPO learning": boxpush_ppo,
    "mpe2 simple_spread_v4, raw parallel env": mpe2_spread,
    "VMAS transport, 1 world": vmas_transport(1),
    "VMAS transport, 32 worlds": vmas_transport(32),
}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=3.0, help="length of one timed run of a row")
    args = parser.parse_args(argv)
    needed = ("torch", "stable_baselines3", "supersuit", "mpe2", "vmas")
    missing = [m for m in needed if importlib.util.find_spec(m) is None]
    if missing:
        parser.exit(2, f"{parser.prog}: error: {', '.join(missing)} not installed: run it with the examples' venv, "
                       "after build/examples/bin/python -m pip install mpe2==1.2.0 vmas==1.5.2\n")
    import torch

    torch.set_num_threads(1)
    load_before = os.getloadavg()
    for run in ROWS.values():  # warm up: imports, numba's compiled kernels, first allocations
        run(0.2)
    rates = {name: [] for name in ROWS}
    for _ in range(args.repeats):
        for name, run in ROWS.items():
            count, wall, cpu = run(args.seconds)
            rates[name].append((count / wall, count / cpu))
    load_after = os.getloadavg()
    print(f"{os.cpu_count()} cores; load average (1, 5, 15 min) before {load_before[0]:.1f} {load_before[1]:.1f} "
          f"{load_before[2]:.1f}, after {load_after[0]:.1f} {load_after[1]:.1f} {load_after[2]:.1f}; "
          f"medians of {args.repeats} runs of about {args.seconds:g} s each")
    print(f"| {'env, driven by':42} | agent-steps/s (wall) | agent-steps per CPU-s |")
    print(f"|{'-' * 44}|---------------------:|----------------------:|")
    for name, values in rates.items():
        wall = statistics.median(v[0] for v in values)
        cpu = statistics.median(v[1] for v in values)
        print(f"| {name:42} | {wall:20,.0f} | {cpu:21,.0f} |")


if __name__ == "__main__":
    main()
