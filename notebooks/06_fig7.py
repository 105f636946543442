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
# # 06 · Fig. 7: Team Q before and after training (Sec. V-B)
#
# The same comparison as Fig. 6 for Team Q: (a) steps per test round before training,
# (b) after, (c) their density, on the 11-obstacle map of Fig. 6 (a). The paper concludes
# that "training is not required in the Team Q-learning algorithm. The robots do not learn
# any useful policy for pushing the box", and that "the total number of steps per round has
# a high probability of 5,000 before and after training".
#
# The data are the Team Q half of the study of notebook 05 (`experiments.run("study", scale)`):
# the same seeds, training rounds and test protocol, with Team Q learners (GLIE exploration
# ε = 1/n(s)^(1/3), a decision: notebooks 02 and 08).

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": Figs. 6-7 as in the paper; "quick": a smoke test
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
algo = "team"

# %% tags=["hide-input"]
from boxpush import figures as F
from boxpush.study import experiments

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
study = experiments.run("study", scale)  # read from data/cache; computed only if missing
train, test = study["train"], study["test"]
print(f"{train['seed'].nunique()} seeds x {train['round'].max() + 1:,} training rounds; "
      f"{test['round'].max() + 1} test rounds per seed before and after")

# %% [markdown]
# ## Steps per test round, before and after training (Fig. 7 a-c)
#
# Drawn as in notebook 05: each seed faint, the mean over seeds with its 95% bootstrap
# interval, the 5,000-step limit dotted, and in place of the paper's density (c) the
# empirical distribution function of the test rounds, which jumps at the limit by the share
# of failed rounds.

# %% tags=["hide-input"]
F.publish(F.steps_before_after(test, algo), "fig7", figures_dir)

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
# ## Learning curves of both algorithms
#
# Steps and success per training round (random scenes), in blocks of rounds, Team Q beside
# single-agent Q: each seed faint, the mean over seeds with its 95% bootstrap band.

# %% tags=["hide-input"]
F.publish(F.learning_curve(train), "fig7_learning_curves", figures_dir)

# %% [markdown]
# ## Beyond one map: the map families
#
# fig6 is one invented map, and the hardest of those we test on (notebook 07). The same
# trained teams (baseline decisions; the Team Q tables of this study, kept in the table
# store) play the four map families of the pre-registered multiverse under the headline
# protocol (τ restarting each test round, learning on), before and after training: steps,
# success and the final distance to the goal as shares of the start-goal distance, which
# still moves when every round hits the step cap.

# %% tags=["hide-input"]
from boxpush.figures import multiverse as MF
from boxpush.study import multiverse

worlds = multiverse.run_multiverse(scale, decisions=["baseline"])
families = MF.family_summary(worlds)
F.publish(MF.family_figure(families, [algo], title="Team Q: test rounds per map family, before and after "
                           "training (mean over seeds, 95% interval)", seeds=worlds["seed"].unique()),
          "fig7_families", figures_dir)

# %% tags=["hide-input"]
F.table(MF.family_table(families, algo))

# %% [markdown]
# The comparison of the two algorithms after training (Fig. 6 d against Fig. 7 c) and the
# verdict on each claim are in notebook 07.
