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
# # 04 · Fig. 5: untrained robots in a simple environment (Sec. V-A)
#
# Fig. 5 shows robots with no training at all pushing the box to the goal, once with
# single-agent Q and once with Team Q: (a) the box's path, (b) the Q-value history of
# state 5, (c) the reward per step. The paper concludes that "both Q-learning algorithms can
# successfully push the box to the goal location in a simple unknown environment" and that
# "the Q values converge to fixed values".
#
# Its scene is lost. `data/maps/fig5.json` is ours, fixed before any run: the box at the
# lower left, tilted 30°, the goal 500 units away, three obstacles near but not on the
# straight path. The box starts in state 5 (goal bin 5, nothing detected), so the traced
# state is visited at least once. Each algorithm runs one round (at most 5,000 steps) from
# zero tables for 10 seeds; seed 0 (chosen before looking) is drawn bold, the others
# faintly. These runs are cheap and do not depend on the scale.
#
# Panel labels follow the caption, (a1)/(a2) the pushing process, (b1)/(b2) the Q history
# and (c1)/(c2) the rewards; the paper's text cites them by column instead (decision 3 of `docs/decisions.md`).

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper" or "quick"; Fig. 5 is the same at both
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
map_path = "../data/maps/fig5.json"
seeds = list(range(10))
seed = 0  # drawn bold
state = 5  # the state Fig. 5 (b) traces

# %% tags=["hide-input"]
import pandas as pd

from boxpush import Config, load_map, train
from boxpush import figures as F

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
scene = load_map(map_path)
config = Config(map=scene)
F.publish(F.scene_map(scene, config, "the Fig. 5 scene (data/maps/fig5.json)"), "fig5_map", figures_dir)

# %% [markdown]
# One untrained round per seed and algorithm, tracing the Q values of state 5 at every step
# (`train(algo, seeds, 1, Config(map=scene), trace_state=5)`):

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
runs = {algo: train(algo, seeds, 1, config, trace_state=state) for algo in F.ALGOS}
summary = F.fig5_summary(runs, state)
view = summary.assign(settle_ratio=summary["settle_ratio"].round(3))
print(view.to_string(index=False))

# %% [markdown]
# `visits` counts the steps spent in state 5, `most_visited` names each round's most
# frequent state, and `settle_ratio` compares the size of the Q updates of state 5 over the
# last third of its visits with the first third (below 1: the values settle).
#
# If the bold seed never visited state 5 in either algorithm, its panel (b) would be flat;
# in that case, and whenever state 5 is not the bold seed's most visited state, the figure
# adds a row (b′) with the Q history of the most visited state (a second run of the same
# seeds, which repeats the same trajectories).

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
bold = summary[summary["seed"] == seed].set_index("algo")
extra = {}
for algo in F.ALGOS:
    visits, top = int(bold.loc[algo, "visits"]), int(bold.loc[algo, "most_visited"])
    if visits == 0:
        print(f"{F.ALGO_LABELS[algo]}: seed {seed} never visits state {state}")
    if top != state:
        extra[algo] = (top, train(algo, seeds, 1, config, trace_state=top))
    print(f"{F.ALGO_LABELS[algo]}: seed {seed} visits state {state} {visits} times; most visited state {top}")

# %% tags=["hide-input"]
F.publish(F.fig5(runs, scene, config, seed, state, extra or None), "fig5", figures_dir)

# %% [markdown]
# ## What the runs show
#
# Success and length of the untrained rounds, over the 10 seeds (95% bootstrap intervals):

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
rows = []
for algo, g in summary.groupby("algo", sort=False):
    lo, hi = F.bootstrap_ci(g["success"].astype(float))
    steps_lo, steps_hi = F.bootstrap_ci(g["steps"])
    rows.append({"algorithm": F.ALGO_LABELS[algo], "success": f"{g['success'].mean():.0%} [{lo:.0%}, {hi:.0%}]",
                 "steps": f"{g['steps'].mean():,.0f} [{steps_lo:,.0f}, {steps_hi:,.0f}]"})
print(pd.DataFrame(rows).to_string(index=False))

# %% [markdown]
# The reward panels (c) make a mechanism visible. A box that does not move earns
# w2·0.1 + w3·1.0 = 0.255 per step (eqs. 3-5 with no motion and no obstacle, notebook 03),
# which is positive. Once τ has decayed, robots whose greedy pushes cancel out keep pushing
# a box that stays put and keep being paid 0.255: a flat reward at 0.255 in (c) is such a
# stalemate. The share of steps after step 2,000 whose reward is within 0.001 of 0.255, per
# algorithm and seed:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
still = {algo: r.trace[r.trace["step"] > 2000].groupby("seed")["reward"].apply(
    lambda x: (abs(x - 0.255) < 1e-3).mean()) for algo, r in runs.items()}
print(pd.DataFrame(still).round(2).rename(columns=F.ALGO_LABELS).to_string())

# %% [markdown]
# Rows with no value are seeds whose round ended before step 2,000. The verdict on the two
# Fig. 5 claims, with its rules, is computed in notebook 07 from `summary`.
