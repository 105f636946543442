"""skrl's independent PPO (IPPO) on the box-pushing env: each robot its own policy and value network.

skrl's PettingZoo wrapper takes the parallel env as it is (``observation="bits"``: the 13 state
bits of Sec. IV-A as a float32 Box); its IPPO gives each robot its own policy and its own value
network, each seeing only that robot's observation and learning from the team reward of eq. (5)
(skrl's MAPPO would give the value networks a shared observation instead). skrl's SequentialTrainer
steps the env and resets it when a round ends; `greedy_ippo` is the
robots' greedy policy (each its most probable action) for testing. ``docs/examples/compare.py`` runs it beside
the other learners at a declared scale.

Needs ``pip install torch==2.13.0 skrl==1.4.3`` (PettingZoo comes with boxpush; skrl 2.0 and 2.1
refuse IPPO's default configuration: its empty keyword dicts fail their own per-agent check).
"""

from __future__ import annotations

import torch
from skrl.envs.wrappers.torch import wrap_env
from skrl.memories.torch import RandomMemory
from skrl.multi_agents.torch.ippo import IPPO, IPPO_DEFAULT_CONFIG
from skrl.trainers.torch import SequentialTrainer
from skrl.utils import set_seed
from skrl.utils.model_instantiators.torch import categorical_model, deterministic_model

from boxpush.env import parallel_env

NETWORK = [{"name": "net", "input": "STATES", "layers": [64, 64], "activations": "tanh"}]  # skrl 1.x: "states"
# are each robot's own observations (its MAPPO adds shared_observation_spaces, which env.state() would fill)


def train_ippo(pushes: int, max_steps: int, seed: int) -> IPPO:
    """IPPO, one policy and one value network per robot, trained for `pushes` pushes of each robot."""
    set_seed(seed)  # torch and numpy
    penv = parallel_env(observation="bits", max_cycles=max_steps)
    penv.reset(seed=seed)  # skrl's wrapper resets unseeded: the scenes go on from this seed
    env = wrap_env(penv, wrapper="pettingzoo")
    models = {uid: {"policy": categorical_model(observation_space=env.observation_space(uid),
                                                action_space=env.action_space(uid), device=env.device,
                                                network=NETWORK, output="ACTIONS"),
                    "value": deterministic_model(observation_space=env.observation_space(uid),
                                                 action_space=env.action_space(uid), device=env.device,
                                                 network=NETWORK, output="ONE")}
              for uid in env.possible_agents}
    memories = {uid: RandomMemory(memory_size=128, num_envs=env.num_envs, device=env.device)
                for uid in env.possible_agents}
    cfg = {**IPPO_DEFAULT_CONFIG, "rollouts": 128, "learning_epochs": 4, "mini_batches": 2, "learning_rate": 3e-4,
           "experiment": {**IPPO_DEFAULT_CONFIG["experiment"], "write_interval": 0, "checkpoint_interval": 0}}
    agent = IPPO(possible_agents=env.possible_agents, models=models, memories=memories, cfg=cfg,
                 observation_spaces=env.observation_spaces, action_spaces=env.action_spaces, device=env.device)
    trainer = SequentialTrainer(env=env, agents=agent, cfg={"timesteps": pushes, "headless": True,
                                                            "disable_progressbar": True})
    trainer.train()
    return agent


def greedy_ippo(agent: IPPO):
    """The robots' greedy joint policy: observations by robot -> each robot's most probable action."""
    def act(obs: dict) -> dict:
        with torch.no_grad():
            return {a: int(agent.policies[a].compute({"states": torch.as_tensor(o)[None]}, role="policy")[0].argmax())
                    for a, o in obs.items()}
    return act
