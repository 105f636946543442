# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 01 · The MDP and single-agent Q-learning (Sec. II)
#
# Wang & de Silva (IROS 2006) give each robot the textbook Q-learning algorithm of their
# Sec. II. This notebook runs that algorithm, as `boxpush` implements it, on a problem small
# enough to check by hand, and draws the exploration schedule the box-pushing robots use.
# Every formula of Sec. II appears once below, next to the library call that computes it.
#
# The paper numbers only eqs. (1)-(5) (Sec. IV, the next notebooks); the formulas of Sec. II
# are unnumbered, so they are named here by what they do.

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper" or "quick"; nothing here depends on it
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise

# %% tags=["hide-input"]
import numpy as np
import pandas as pd

from boxpush import Config, boltzmann_probabilities, q_update
from boxpush import figures as F

scale, figures_dir = F.resolve_parameters(scale, figures_dir)

# %% [markdown]
# ## The MDP
#
# An MDP is the tuple ⟨S, A, T, R, β⟩: states, actions, a transition function, a reward
# function and the discount rate 0 ≤ β < 1. An agent seeks the policy that maximises the
# discounted return (Sec. II, unnumbered)
#
# $$\sum_{i=0}^{\infty} \beta^i r_{t+i}.$$
#
# The worked example has two states and two actions, and is deterministic: action a0 always
# leads to state s0, action a1 to state s1. The rewards R(s, a) favour a1, and most of all
# a1 in s1 (the same MDP the learner tests use, `tests/learners/test_learners.py`).

# %% tags=["hide-input"]
T = np.array([[0, 1], [0, 1]])  # T[s, a] = next state
R = np.array([[0.0, 1.0], [0.5, 2.0]])  # R[s, a]
config = Config()  # the paper's parameters (Sec. V): beta = 0.9, epsilon = 0.8, tau = 0.9
print(pd.DataFrame(R, index=["s0", "s1"], columns=["a0", "a1"]).to_string())

# %% [markdown]
# **By hand.** Always playing a1 is optimal. From s1 it earns 2 per step forever, so
# Q\*(s1, a1) = 2 / (1 − 0.9) = 20; then Q\*(s0, a1) = 1 + 0.9·20 = 19,
# Q\*(s1, a0) = 0.5 + 0.9·19 = 17.6 and Q\*(s0, a0) = 0 + 0.9·19 = 17.1.
#
# **By value iteration** (Sec. II: "the optimal policy can be found through the value
# iteration method"), Q(s, a) ← R(s, a) + β·max_a' Q(T(s, a), a') swept to its fixed point:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
qstar = F.value_iteration(T, R, config.beta)
print(pd.DataFrame(qstar, index=["s0", "s1"], columns=["a0", "a1"]).round(6).to_string())

# %% [markdown]
# ## Action selection: the Boltzmann policy
#
# A robot picks action a_k with probability (Sec. II, unnumbered)
#
# $$P(a_k) = \frac{e^{\hat Q(s, a_k)/\tau}}{\sum_{l=1}^{m} e^{\hat Q(s, a_l)/\tau}}.$$
#
# `boltzmann_probabilities` computes it after subtracting the row maximum, so that
# exp(Q/τ) cannot overflow at small τ (decision 2 of `docs/decisions.md`). For six actions with the Q values below:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
q_example = np.array([1.0, 0.5, 0.0, 0.2, -0.5, 0.8])
taus = [10.0, 0.9, 0.3, 0.05]
probs = pd.DataFrame({f"tau={t:g}": boltzmann_probabilities(q_example, np.float64(t)) for t in taus},
                     index=[f"a{k + 1} (Q={v:g})" for k, v in enumerate(q_example)])
print(probs.round(4).to_string())

# %% tags=["hide-input"]
F.publish(F.boltzmann_policy(q_example, taus), "01_boltzmann", figures_dir)

# %% [markdown]
# ## The update
#
# After acting, the robot receives r, observes s' and updates (Sec. II, unnumbered; ε is
# the learning rate, written 0 ≤ ε < 1 in the paper)
#
# $$\hat Q(s, a_k) = (1 - \varepsilon)\,\hat Q(s, a_k) + \varepsilon\,\bigl(r + \beta \max_a \hat Q[s', a]\bigr).$$
#
# By hand with the paper's ε = 0.8 and β = 0.9: Q = 2, r = 1, max Q' = 5 gives
# 0.2·2 + 0.8·(1 + 0.9·5) = 4.8. At a terminal step (the goal reached) the target is r
# alone (a decision: `docs/decisions.md`), 0.2·2 + 0.8·1 = 1.2.

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
print(f"{q_update(2.0, 1.0, 5.0, False, config.epsilon, config.beta):.4f}",
      f"{q_update(2.0, 1.0, 5.0, True, config.epsilon, config.beta):.4f}")

# %% [markdown]
# ## Q-learning on the worked example
#
# `SingleQ` is the learner every robot runs in the box-pushing experiments; here it drives
# one agent in four independent copies of the MDP (`learn_tiny_mdp`). Q\* is about 20, so
# the temperature must be of that order to keep all actions in play: τ = 20 with a floor of
# 10. All four learners converge to Q\* (dashed):

# %% tags=["hide-input"]
explore = Config(n_robots=1, tau=20.0, tau_min=10.0)
history = F.learn_tiny_mdp(T, R, explore, steps=6000)
F.publish(F.mdp_convergence(history, qstar), "01_mdp_convergence", figures_dir)

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
print("largest error after 6,000 steps:", f"{np.abs(history[-1] - qstar).max():.2e}")

# %% [markdown]
# With the paper's temperature (τ = 0.9, decaying to the floor 0.01 within 4,498 steps) the
# same learner soon stops trying the actions it rates low, and whichever it never tried
# keeps its wrong value: Q-learning converges only if every action keeps being tried. The
# final tables of the four learners:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
paper_tau = F.learn_tiny_mdp(T, R, Config(n_robots=1), steps=6000)
final = paper_tau[-1]
for w, q in enumerate(final):
    greedy = "a1 in both states" if (q.argmax(axis=1) == 1).all() else "not optimal"
    print(f"learner {w}: Q(s0)=[{q[0, 0]:6.2f} {q[0, 1]:6.2f}]  Q(s1)=[{q[1, 0]:6.2f} {q[1, 1]:6.2f}]  "
          f"greedy: {greedy}")

# %% [markdown]
# ## The temperature schedule
#
# The algorithm box sets τ = 0.99 and multiplies it by 0.999 after every step, τ ← 0.999·τ.
# Two things are left open (paper gaps 1-2, `docs/decisions.md`):
#
# * the start: Sec. II says 0.99, the parameter list of Sec. V says τ = 0.9; we follow Sec. V;
# * a floor: 0.9·0.999ᵗ goes below 0.01 after 4,498 steps and underflows to 0 after about
#   744,000 steps (a tenth of one training run), so τ is held at τ_min = 0.01;
# * the restart: each round starts τ again at 0.9 (`tau_reset_each_round`), because without
#   it τ sits on its floor from the first round on and the robots freeze (measured in
#   `docs/decisions.md`, and part of the sensitivity study, notebook 08).

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
to_floor = np.log(config.tau_min / config.tau) / np.log(config.tau_decay)
to_zero = np.log(np.nextafter(0, 1) / config.tau) / np.log(config.tau_decay)
print(f"steps until 0.9*0.999^t < {config.tau_min:g}: {int(np.ceil(to_floor)):,}")
print(f"steps until 0.9*0.999^t underflows to 0: {int(np.ceil(to_zero)):,}")

# %% [markdown]
# The schedule as `SingleQ` runs it (`tau_history` drives the learner over three rounds of
# 1,500, 5,000 and 3,000 steps):

# %% tags=["hide-input"]
rounds = [1500, 5000, 3000]
with_restart = F.tau_history(config, rounds)
without_restart = F.tau_history(config.replace(tau_reset_each_round=False), rounds)
F.publish(F.tau_schedule(with_restart, without_restart, config.tau_min), "01_tau_schedule", figures_dir)
