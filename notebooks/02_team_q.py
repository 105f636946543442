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
# # 02 · The stochastic game and Team Q-learning (Sec. III)
#
# In Sec. III every robot learns over *joint* actions: the tuple
# ⟨S, A₁, …, Aₙ, T, R₁, …, Rₙ, β⟩ of a stochastic game, where the joint action of all n
# robots sets the next state and the rewards. Box-pushing is purely cooperative (every robot
# receives the same reward, Sec. IV-C), which is the case of Littman's Team Q-learning. This
# notebook shows what that costs (a table that grows as 6ⁿ), the exploration schedule the
# paper names but does not give (GLIE), and what Team Q buys on a game built to defeat
# independent learners.

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper" or "quick": only the n-robot section uses it
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise

# %% tags=["hide-input"]
import numpy as np
import pandas as pd

from boxpush import Config, glie_epsilon
from boxpush import figures as F
from boxpush.learners import joint_actions, joint_index, table_bytes

scale, figures_dir = F.resolve_parameters(scale, figures_dir)

# %% [markdown]
# ## Team Q-learning
#
# Each robot keeps Q over the state and the joint action, plays its part of the greedy joint
# action (Sec. III, unnumbered)
#
# $$(a_1^*, \dots, a_n^*) = \arg\max_{(a_1, \dots, a_n)} Q(s, a_1, \dots, a_n),$$
#
# and after the step updates the joint action executed (Sec. III, unnumbered)
#
# $$\hat Q(s, a_1^*, \dots, a_n^*) = (1 - \varepsilon)\,\hat Q(s, a_1^*, \dots, a_n^*)
#   + \varepsilon\,\bigl(r + \beta \max_{a_1, \dots, a_n} \hat Q[s', a_1, \dots, a_n]\bigr).$$
#
# The update is the single-agent one of notebook 01 (`q_update`) applied to a joint-action
# column. `TeamQ` stores the 6ⁿ joint actions of a state as one row; `joint_index` maps a
# joint action to its column, robot 0 the most significant base-6 digit:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
examples = np.array([[0, 0, 0], [0, 2, 5], [5, 5, 5]])  # (a1, a1, a1), (a1, a3, a6), (a6, a6, a6)
for a, k in zip(examples, joint_index(examples)):
    back = joint_actions(k, 3)
    print("(" + ", ".join(f"a{i + 1}" for i in a) + f") -> column {k:3d} -> " + str([f"a{i + 1}" for i in back]))

# %% [markdown]
# Ties in the argmax go to the lowest column, the same rule for every robot, so that robots
# who cannot talk still pick the same joint action (a decision, `docs/decisions.md`).
#
# ## The table grows as 6ⁿ
#
# Single-agent Q stores 8192 states × 6 actions per robot; Team Q stores 8192 × 6ⁿ per
# table. The robots of a team all see the same states, joint actions and rewards and apply
# the same update, so their tables are identical and `boxpush` keeps one copy per team
# (`table_bytes(..., shared=True)`; a test checks the copies stay equal). Memory of one team:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
n = np.arange(1, 6)
tables = pd.DataFrame({"robots": n,
                       "single (n tables)": [table_bytes("single", k) for k in n],
                       "Team Q (one shared)": [table_bytes("team", k) for k in n],
                       "Team Q (one per robot)": [table_bytes("team", k, shared=False) for k in n]})
print(tables.to_string(index=False, formatters={c: "{:,}".format for c in tables.columns[1:]}))

# %% tags=["hide-input"]
F.publish(F.table_growth(n, tables["single (n tables)"], tables["Team Q (one shared)"]), "02_table_growth",
          figures_dir)

# %% [markdown]
# With three robots a Team Q table has 1.77 million entries (14 MB). Each is learned only
# from the visits where that very joint action was played in that very state, which is the
# paper's explanation (Sec. V-B) of why Team Q needs more training to pay off.
#
# ## GLIE exploration
#
# The algorithm box of Sec. III is purely greedy; the text then says "the GLIE policy" is
# used, with no schedule (decision 4 of `docs/decisions.md`). GLIE (Singh et al. 2000) asks that every action be
# tried infinitely often in every state visited infinitely often, and that the policy become
# greedy in the limit. `boxpush` lets each robot explore on its own: with probability
#
# $$\varepsilon(s) = c \,/\, n(s)^p$$
#
# (n(s) the visits to s so far) it plays a uniformly random action instead of its part of
# the greedy joint action (`glie_epsilon`). The textbook choice is p = 1. But the robots
# explore independently, so a particular joint action off the greedy path needs all n
# robots to explore at once, with probability about εⁿ; it is tried infinitely often only if
# Σ εⁿ diverges. With p = 1 and n ≥ 2 the sum converges; with p = 1/n it diverges (like the
# harmonic series), so `boxpush` uses c = 1, p = 1/n (a decision, tested in notebook 08).

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
visits = np.arange(1, 1_000_001)
rows = []
for p, label in ((1.0, "p = 1"), (1 / 3, "p = 1/3")):
    cumulative = np.cumsum(glie_epsilon(visits, 1.0, p) ** 3)
    rows.append([label] + [f"{cumulative[k - 1]:.3f}" for k in (10, 1_000, 100_000, 1_000_000)])
print(pd.DataFrame(rows, columns=["three robots", "sum to 10", "to 1e3", "to 1e5", "to 1e6"]).to_string(index=False))

# %% tags=["hide-input"]
F.publish(F.glie_schedules(visits, 1.0, 3), "02_glie", figures_dir)

# %% [markdown]
# ## What Team Q is for: the climbing game
#
# Two robots, three actions, one state, a common payoff (Claus & Boutilier 1998). The best
# joint action (a0, a0) = 11 sits beside two −30 penalties, so an independent learner that
# averages over what its peer happens to do rates a0 badly and drifts to the safe (a2, a2)
# = 5 or to (a1, a1) = 7. Team Q learns each joint action's own value. Each setting below
# runs 20 independent pairs (`climbing_game`, every play a one-shot round); the counts are
# the runs whose final greedy joint action earns each payoff.

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
pair = Config(n_robots=2)
settings = {
    "Team Q, p = 1/n (= 1/2)": ("team", pair),
    "Team Q, p = 1": ("team", pair.replace(glie_exponent=1.0)),
    "Team Q, p = 1/4": ("team", pair.replace(glie_exponent=0.25)),
    "independent Q, tau = 10 -> 0.05": ("single", pair.replace(tau=10.0, tau_decay=0.998, tau_min=0.05)),
    "independent Q, paper tau": ("single", pair),
}
outcomes, rows = {}, []
for plays in (3_000, 30_000):
    for label, (learner, cfg) in settings.items():
        final = F.climbing_game(learner, cfg, runs=20, steps=plays)
        payoff = F.CLIMBING[final[:, 0], final[:, 1]]
        rows.append({"plays": plays, "learner": label,
                     **{f"ends at {v:g}": int((payoff == v).sum()) for v in (11, 7, 6, 5, 0)}})
        if plays == 30_000:
            outcomes[label] = final
climbing = pd.DataFrame(rows)
print(climbing.to_string(index=False))

# %% tags=["hide-input"]
F.publish(F.climbing_outcomes(outcomes), "02_climbing", figures_dir)

# %% [markdown]
# How to read the table:
#
# * Team Q finds the optimum far more often than independent learners, whose greedy actions
#   settle on a safe but worse joint action: this is the theoretical advantage the paper
#   credits Team Q with.
# * The GLIE power matters. The counts show how many of the 20 runs each schedule brings to
#   the optimum after 3,000 and after 30,000 plays. Σεⁿ diverges for p = 1/n only like a
#   logarithm, so the difference between p = 1/n and p = 1 builds up slowly; a smaller power
#   (p = 1/4) explores enough within 3,000 plays. Notebook 08 measures what the schedule
#   does in box-pushing.

# %% [markdown]
# ## More robots: does Team Q's learning space explode?
#
# The introduction argues that Team Q's learning space explodes with the number of robots
# while single-agent Q's stays fixed. `experiments.run("robots", scale)` trains both learners
# with n = 2, 3, 4 and 5 robots on random scenes (3 seeds, 200 rounds at paper scale) and
# we count the rounds until a team first succeeds in half of 50 consecutive rounds. The
# training speed comes from the benchmark (`python benchmarks/bench.py --robots 2 3 4 5
# --batches 16 --json > data/bench_robots.jsonl`, 16 worlds in one batch, one core).
# A 5-robot Team Q table has 8192 × 7776 entries, 510 MB per team in float64; it fits
# because a team's robots share one provably identical table.

# %% tags=["hide-input"]
from pathlib import Path

from boxpush.study import experiments

robots = experiments.run("robots", scale)["train"]
summary = F.robots_summary(robots)
bench_file = Path("../data/bench_robots.jsonl")
speed = pd.read_json(bench_file, lines=True) if bench_file.exists() else None
rounds = experiments.ROBOTS["quick" if scale == "quick" else "paper"]["rounds"]
F.table(summary.groupby(["algo", "n_robots"])[["table_mb", "success", "steps", "rounds_to_success"]]
        .agg({"table_mb": "first", "success": "mean", "steps": "mean", "rounds_to_success": "median"}), 2)

# %% tags=["hide-input"]
F.publish(F.robots_scaling(summary, speed, rounds), "02_robots", figures_dir)
