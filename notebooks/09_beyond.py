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
# # 09 · Beyond the paper: the cooperative learners that came after it
#
# The paper compares two learners: single-agent Q-learning, where every robot learns alone
# over its own six actions, and Team Q-learning over the 6ⁿ joint actions. The field has
# since built learners for exactly the paper's setting, where each robot sees only its own
# action and the shared reward and must still coordinate:
#
# * **Distributed Q** (Lauer & Riedmiller 2000): optimistic values that never decrease, and
#   a policy that changes only when a state's best value strictly improves;
# * **Hysteretic Q** (Matignon, Laurent & Le Fort-Piat 2007): a smaller learning rate for
#   negative TD errors, so a teammate's exploration lowers a value only slowly;
# * **Lenient Q** (LMRL2, Wei & Luke 2016): negative updates forgiven with a probability
#   that cools with the visits of each state-action pair.
#
# Each is one module of `boxpush.learners`, fully distributed (own tables and random stream
# per robot) and run by the same batched engine; their parameters are `Config` fields whose
# docstrings give the source of every default. In the climbing and penalty games of Claus &
# Boutilier (1998) they find the coordinated optimum that independent Q-learners miss
# (their tests, `tests/test_*_q.py`, and docs/decisions.md give the numbers).
#
# Here every learner is trained as the paper trains (random scenes, `companion.SCALES`) and
# then tested on random scenes with 11 obstacles, the same test scenes for every learner.

# %% tags=["parameters", "hide-input"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": 10 seeds x 10,000 rounds; "quick": a smoke test
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise

# %% tags=["hide-input"]
from boxpush import figures as F
from boxpush.study import beyond, companion

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
print(f"scale: {scale}; figures: {figures_dir}")
results = companion.run("beyond", scale)  # read from data/cache; computed only if missing
train, test = results["train"], results["test"]
print(f"{len(beyond.learners_in(train))} learners; {train['seed'].nunique()} seeds x "
      f"{train['round'].max() + 1:,} training rounds; {test['round'].max() + 1} test rounds per seed on random "
      f"scenes with {companion.BEYOND_OBSTACLES} obstacles")

# %% [markdown]
# ## Learning curves
#
# Steps and success per training round (random scenes with 0-11 obstacles), in blocks of
# rounds: each seed faint, the mean over seeds with its 95% bootstrap band.

# %% tags=["hide-input"]
F.publish(beyond.learning_curves(train), "fig9_learning_curves", figures_dir)

# %% [markdown]
# ## After training: success, steps and memory
#
# One value per seed (its mean over the test rounds), the mean over seeds and its 95%
# percentile-bootstrap interval over seeds; the table memory is that of one team of three
# robots (Team Q's grows as 6ⁿ, the others' as n).

# %% tags=["hide-input"]
summary = beyond.after_training(test)
F.publish(beyond.learner_comparison(summary, test), "fig9_after_training", figures_dir)

# %% tags=["hide-input"]
F.table(summary, 3, digits={"steps": 0, "table_mb": 2})

# %% [markdown]
# ## Which learner would the paper's authors have wanted?
#
# The paper asks for a learner whose robots keep their own small tables, need no
# communication and still coordinate. The table above answers at the scale this notebook
# ran at: the learner with the highest success rate after training, and whether its 95%
# interval separates it from single-agent Q, are printed below. At the quick scale (a few
# seeds and rounds) the intervals are wide and the ranking is not a finding.

# %% tags=["hide-input"]
best = summary["success"].idxmax()
single = summary.loc[F.ALGO_LABELS["single"]]
separated = summary.loc[best, "success_low"] > single["success_high"]
print(f"highest success after training: {best} ({summary.loc[best, 'success']:.2f}, 95% interval "
      f"[{summary.loc[best, 'success_low']:.2f}, {summary.loc[best, 'success_high']:.2f}]); single-agent Q "
      f"{single['success']:.2f} [{single['success_low']:.2f}, {single['success_high']:.2f}]; "
      f"{'separated from' if separated else 'not separated from'} single-agent Q; "
      f"{summary.loc[best, 'table_mb']:.1f} MB per team")

# %% [markdown]
# ## The authors' successor: the SQKF verdict
#
# Wang & de Silva's own next learner, SQKF (2010; `learners.sqkf`, docs/decisions.md
# "SQKF"), claims "better performance than the conventional single-agent Q-learning
# algorithm or the team Q-learning algorithm". The claim is judged by a rule registered
# before its results (docs/decisions.md, "The contest and the SQKF verdict"): version 2's
# C3 rule (the unpaired effect of SQKF's trained steps against the other learner's, share of
# the cap, positive = SQKF better, margin 0.2, 95% interval over seeds x maps) on the
# held-out family, SQKF at its documented defaults trained as the confirmatory study trains
# (10 seeds x 10,000 rounds), against that study's single-agent Q and Team Q under R1
# (ε = c/n(s) per robot) and R2 (c/n(s)^(1/3)); success beside it. The contest with every
# learner tuned on an equal budget is the secondary comparison.

# %% tags=["hide-input"]
from boxpush import Config
from boxpush.figures import verdict as VF
from boxpush.study import confirmatory, contest

held = confirmatory.run(scale)
sqkf_log = contest.run_sqkf(scale)
sqkf_verdict = contest.sqkf_verdict(held, sqkf_log, Config().max_steps)
F.table(sqkf_verdict.assign(**{
    "test rounds": sqkf_verdict["learn"].map(VF.LEARN_WORDS),
    "verdict": sqkf_verdict["verdict"].where(sqkf_verdict["metric"] == "steps", "(reported beside)"),
    "effect [seeds x maps]": [f"{e:+.3f} [{lo:+.3f}, {hi:+.3f}]" for e, lo, hi in
                              zip(sqkf_verdict["estimate"], sqkf_verdict["ci_low"], sqkf_verdict["ci_high"])]})[
    ["claim", "against", "test rounds", "metric", "effect [seeds x maps]", "margin", "verdict"]],
    caption="SQKF against the paper's learners on the held-out family (rules v2, C3)",
    colours=VF.OUTCOME_COLOURS, columns=["verdict"])

# %% [markdown]
# ## Why Lenient Q unlearns
#
# Lenient Q's training success rises in its first rounds and then falls (the learning curves
# above). The diagnosis registered in docs/decisions.md ("Lenient Q's unlearning") probes
# three suspected causes with one change each to Wei & Luke (2016)'s defaults, 4 seeds x
# 3,000 rounds, traced every 100 rounds: (a) *cooling into greediness* (MinTemp 10⁻⁶ keeps
# every state Boltzmann), (b) *leniency itself* (θ = 10⁻⁶ applies every negative update),
# (c) *the Boltzmann scale* (ω = 0.02 puts ω·T̄ at the rewards' scale). A probe removes the
# fall when its success over the last 1,000 rounds is within 0.05 of its first 1,000 (that
# measure was written after the defaults' trace, before any probe's).

# %% tags=["hide-input"]
from boxpush.figures import contest as CF

trace = contest.run_lenient_diagnosis(scale)
falls = contest.lenient_falls(trace)
F.table(falls, caption="Lenient Q's fall under each probe (success over the first and last 1,000 rounds)")

# %% tags=["hide-input"]
F.publish(CF.lenient_figure(trace), "lenient_diagnosis", figures_dir)

# %% tags=["hide-input"]
f = falls.set_index("probe")
base = f.loc["defaults"]
names = {"(a) cooling into greediness": "never greedy (MinTemp 1e-6)",
         "(b) leniency itself": "no leniency (theta 1e-6)",
         "(c) the Boltzmann scale": "Boltzmann at the rewards' scale (omega 0.02)"}
for cause, probe in names.items():
    if probe not in f.index:
        continue
    r = f.loc[probe]
    early_drop = r["success, first rounds"] < base["success, first rounds"] - 0.05
    holds = r["fall gone"] and (early_drop if cause.startswith("(c)") else True)
    print(f"{cause}: with {probe} the fall is {r['fall']:+.3f} (defaults {base['fall']:+.3f}); "
          f"{'supported' if holds else 'not supported'}")

# %% [markdown]
# **Reading the diagnosis** (written after its results): the fall goes with the states that
# cool below MinTemp and turn greedy. They are few (under a tenth of the rows Lenient Q
# updated) but they are the states the team visits most. Keeping every state Boltzmann
# removes the fall; applying every negative update (no leniency) does not. At ω = 0.02 the
# early success does not drop, so (c) is not supported as stated: the early rounds' success
# is not exploration's alone. But the Boltzmann scale matched to the rewards is the best
# setting probed, high from the start and with no fall, and a documented fix
# (`lenient_selection = 0.02`).

# %% [markdown]
# ## An equal tuning budget
#
# Each learner gets its defaults plus 16 random-search trials over its own registered ranges
# (docs/decisions.md, "The contest and the SQKF verdict"; `contest.SPACES`), every trial
# trained 4 seeds (100-103, apart from every test seed) x 1,000 rounds and scored on the
# validation family (20 random 11-obstacle maps apart from every test family; 2 rounds per
# seed and map, τ restarting, learning on): the score is the validation success, ties broken
# by steps, then by the earlier trial. The tuned setting is the best of the 17; the contest
# of the tuned settings at paper scale on the held-out family comes next.

# %% tags=["hide-input"]
import pandas as pd

tuning = contest.tuning_table(contest.run_tuning(scale))
best = tuning.loc[tuning.groupby("learner", sort=False)["trial"].idxmax()]
defaults = tuning[tuning["trial"] == 0].set_index("learner")
F.table(pd.DataFrame({
    "learner": [F.ALGO_LABELS[a] for a in best["learner"]],
    "default success": [defaults.loc[a, "success"] for a in best["learner"]],
    "tuned success": best["best so far"].to_numpy(),
    "tuned trial": best["best trial so far"].to_numpy(),
    "tuned setting": [", ".join(f"{k}={v}" for k, v in contest.settings(a, int(k_)).items()) or "defaults"
                      for a, k_ in zip(best["learner"], best["best trial so far"])]}),
    caption="validation success of each learner's defaults and of its tuned setting (4 seeds x 1,000 rounds)")

# %% tags=["hide-input"]
F.publish(CF.tuning_figure(tuning), "contest_tuning", figures_dir)
