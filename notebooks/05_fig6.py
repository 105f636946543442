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
# # 05 · Fig. 6: single-agent Q before and after training (Sec. V-B)
#
# The paper trains single-agent Q for 10,000 rounds on random scenes (Sec. V) and compares
# test rounds on "the same tricky environment with eleven obstacles" (Fig. 6 a) before and
# after: (b) steps per round before training, (c) after, (d) their density. It reports that
# "the total number of steps per round is decreased from 5,000 to 1,000" (5,000 is the step
# limit: a failed round).
#
# The study (`experiments.run("study", scale)`) does this for 10 seeds at paper scale: each
# seed trains its own team, then plays 50 test rounds on `data/maps/fig6.json` from its
# trained tables ("after") and 50 from zero tables ("before"). Test rounds start from the
# same tables each time and the robots go on learning within a round, as the paper's robots
# always do (decision 12 of `docs/decisions.md`). At quick scale the same code runs 3 seeds,
# 20 training rounds and 3 test rounds, which only checks that everything runs.

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": Figs. 6-7 as in the paper; "quick": a smoke test
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
algo = "single"

# %% tags=["hide-input"]
from boxpush import Config, fig6_map
from boxpush import figures as F
from boxpush.study import experiments

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
study = experiments.run("study", scale)  # read from data/cache; computed only if missing
train, test = study["train"], study["test"]
print(f"{train['seed'].nunique()} seeds x {train['round'].max() + 1:,} training rounds; "
      f"{test['round'].max() + 1} test rounds per seed before and after")

# %% tags=["hide-input"]
F.publish(F.scene_map(fig6_map(), Config(), "Fig. 6 (a): the test map, 11 obstacles"), "fig6a", figures_dir)

# %% [markdown]
# ## Steps per test round, before and after training (Fig. 6 b-d)
#
# Each seed is a faint line; the dashed line and band are the mean over seeds and its 95%
# bootstrap interval (the seed, one trained team, is the unit of replication); the dotted
# line is the 5,000-step limit. In place of the paper's density (d), the third panel is the
# empirical distribution function of every test round pooled (bold) and of each seed
# (faint): the failed rounds are a point mass at the limit, which a smooth density would
# draw as a bump below it, while the ECDF jumps there by exactly their share (see the
# decision "Capped distributions as ECDFs").

# %% tags=["hide-input"]
F.publish(F.steps_before_after(test, algo), "fig6", figures_dir)

# %% tags=["hide-input"]
summary = (test[test["algo"] == algo].groupby("after")
           .agg(rounds=("steps", "size"), mean_steps=("steps", "mean"), success=("success", "mean")))
summary.index = summary.index.map({False: "before", True: "after"}).rename("phase")
for phase in ("before", "after"):
    seeds = F.per_seed(test[(test["algo"] == algo) & (test["after"] == (phase == "after"))], "steps")["steps"]
    lo, hi = F.bootstrap_ci(seeds)
    summary.loc[phase, "95% interval"] = f"[{lo:,.0f}, {hi:,.0f}]"
F.table(summary, 3, digits={"mean_steps": 1})

# %% [markdown]
# ## Learning curve
#
# The paper shows only the two ends. The training log shows the way between: steps and
# success per training round (on random scenes, so noisier than the test), in blocks of
# rounds, each seed faint and the mean over seeds with its 95% bootstrap band.

# %% tags=["hide-input"]
F.publish(F.learning_curve(train, [algo]), "fig6_learning_curve", figures_dir)

# %% [markdown]
# ## Beyond one map: the map families
#
# fig6 is one invented map, and the hardest of those we test on (notebook 07). The same
# trained teams (baseline decisions; the single-agent Q tables of this study, kept in the table
# store) play the four map families of the pre-registered multiverse under the headline
# protocol (τ restarting each test round, learning on), before and after training: steps,
# success and the final distance to the goal as shares of the start-goal distance, which
# still moves when every round hits the step cap.

# %% tags=["hide-input"]
from boxpush.figures import multiverse as MF
from boxpush.study import multiverse

worlds = multiverse.run_multiverse(scale, decisions=["baseline"])
families = MF.family_summary(worlds)
F.publish(MF.family_figure(families, [algo], title="single-agent Q: test rounds per map family, before and after "
                           "training (mean over seeds, 95% interval)", seeds=worlds["seed"].unique()),
          "fig6_families", figures_dir)

# %% tags=["hide-input"]
F.table(MF.family_table(families, algo))

# %% [markdown]
# Whether this reproduces the paper's claim is decided in notebook 07, by a rule written
# there and computed from these numbers.
