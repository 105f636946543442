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
# # 07 · The verdict: the claims of Secs. V-VI, one by one
#
# Each row below is one claim of the paper, what the paper shows for it, what this
# reproduction measures (with 95% bootstrap intervals over seeds), and a verdict:
# **reproduced**, **partly** or **not reproduced**. The verdicts are computed from the
# numbers by the rules printed with them (`figures.VerdictRules` holds the thresholds,
# `figures.verdict_table` applies them); none is written by hand. "Not reproduced" is a
# result like any other: the paper's figures are lost and its physics unstated, so a claim
# that fails here may fail because of a decision of ours; notebook 08 tests the decisions
# that could matter.
#
# The rules, in words:
#
# * an **interval rule** for a claim that a quantity exceeds (or stays below) a threshold:
#   reproduced when the whole 95% interval is on the paper's side, partly when only the
#   estimate is, not reproduced otherwise;
# * an **effect rule** for a claimed improvement of a given size: reproduced when the
#   interval excludes no improvement *and* the estimate reaches the size; partly when only
#   one holds; not reproduced when neither does;
# * a claim about **both algorithms** is reproduced if both parts are, not reproduced if
#   neither part is even partly, and partly otherwise.

# %% tags=["parameters"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": the verdict; "quick": a smoke test of the code
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
map_path = "../data/maps/fig5.json"  # the Fig. 5 scene (notebook 04)
fig5_seeds = list(range(10))

# %%
import pandas as pd
from IPython.display import display

from boxpush import Config, companion, load_map, train
from boxpush import figures as F

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
print(f"scale: {scale}; figures: {figures_dir}")
rules = F.VerdictRules()
print(rules)

# %% [markdown]
# The data: the study of notebooks 05-06 and the untrained Fig. 5 runs of notebook 04
# (recomputed here, as there: one round per seed, tracing state 5).

# %%
study = companion.run("study", scale)
scene = load_map(map_path)
fig5_runs = {algo: train(algo, fig5_seeds, 1, Config(map=scene), trace_state=5) for algo in F.ALGOS}
fig5 = F.fig5_summary(fig5_runs, 5)
test = study["test"]
print(f"study: {test['seed'].nunique()} seeds per algorithm, {test['round'].max() + 1} test rounds each "
      f"before and after {study['train']['round'].max() + 1:,} training rounds; Fig. 5: {len(fig5_seeds)} seeds")

# %% [markdown]
# ## The table

# %%
verdict = F.verdict_table(test, fig5, rules)
with pd.option_context("display.max_colwidth", None):
    display(verdict[["claim", "paper", "measured", "verdict"]])

# %% [markdown]
# The rule applied to each claim, and the numbers it was applied to (for the two-algorithm
# claims, those of the weaker algorithm):

# %%
with pd.option_context("display.max_colwidth", None):
    display(verdict[["claim", "rule", "estimate", "ci_low", "ci_high", "verdict"]].round(3))

# %% [markdown]
# ## The comparison behind claims 2-4
#
# Mean steps per test round for every seed, before and after training, for both
# algorithms; black squares are the means over seeds with their 95% bootstrap intervals.

# %%
F.publish(F.compare_conditions(test), "verdict_conditions", figures_dir)

# %% [markdown]
# ## A second view of "improves with training"
#
# The test rounds measure improvement on the one 11-obstacle map. The training log measures
# it on the random scenes the robots trained on: the relative drop in mean steps per round
# from the first to the last 10% of training rounds, judged by the same rules. This is
# also the measure notebook 08 uses, since its variants test only after training.

# %%
train_log = study["train"]
second = pd.DataFrame([
    {"claim": "single-agent Q improves (training rounds)",
     **F.claim_single_improves(F.training_drop(train_log[train_log["algo"] == "single"]), rules, "training")},
    {"claim": "Team Q does not improve (training rounds)",
     **F.claim_team_flat(F.training_drop(train_log[train_log["algo"] == "team"]), rules, "training")},
])
with pd.option_context("display.max_colwidth", None):
    display(second[["claim", "measured", "rule", "verdict"]])

# %% [markdown]
# ## Is the 11-obstacle map solvable at all?
#
# Neither learner ever brings the box home on the map of Fig. 6 (a). That could be the
# learners or the map. `boxpush.planner` answers it without learning: a breadth-first
# search in the box's configuration space (5-unit grid, 15° turns, 1 unit clear of every
# obstacle) finds a path, and a scripted team of three robots follows it with the same six
# pushes in the same pymunk world, turning the box on the spot with a3+a6+a3 or a4+a5+a4
# and translating it with pushes that do not turn it.

# %%
# NBVAL_CHECK_OUTPUT
import numpy as np

from boxpush import fig6_map, planner

path = planner.plan(fig6_map())
scripted = planner.follow(path, fig6_map())
turns = sorted({int(round(a)) for a in np.degrees(path[:, 2])})
print(f"plan: {len(path)} waypoints, box orientations used (degrees): {turns}")
print(f"scripted team: success {scripted['success']} after {scripted['steps']} steps (limit 5,000)")

# %% [markdown]
# So the map can be solved within the step limit with the six pushes, but only by turning
# the box through narrow gaps (the gaps are 85-155 units wide for a box 80 wide); the
# learners' failure there is the learners'.
#
# ## Summary

# %%
counts = verdict["verdict"].value_counts().reindex(list(F.OUTCOMES), fill_value=0)
print(f"At {scale} scale: " + ", ".join(f"{n} {v}" for v, n in counts.items()) + f" of {len(verdict)} claims.")
if scale != "paper":
    print("This is the quick scale: a test that the code runs, not a verdict on the paper.")
