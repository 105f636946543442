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
# # 09 · Beyond the paper: a fair contest of the learners that came after it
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
#   that cools with the visits of each state-action pair;
# * **SQKF** (Wang & de Silva 2010), the paper's authors' own successor: the robots decide in
#   a predefined sequence, and each learns from a local reward that a Kalman filter extracts
#   from the global one (Chang, Ho & Kaelbling 2003); docs/decisions.md, "SQKF", gives every
#   detail the sources leave open.
#
# Each is one module of `boxpush.learners`, fully distributed (own tables and random stream
# per robot) and run by the same batched engine; each declares its own parameters beside it
# (its ``Params``, e.g. `boxpush.learners.lenient_q.LenientParams`, given to a `Config` by name
# as ``lenient_alpha``), whose docstrings give the source of every default. In the climbing and penalty games of Claus &
# Boutilier (1998) they find the coordinated optimum that independent Q-learners miss
# (their tests, `tests/test_*_q.py`, and docs/decisions.md give the numbers).
#
# A contest between them is fair only if every learner is tuned alike and all are tested on
# the same maps with the same protocol. The design below (the tuning budget, the test bed,
# the SQKF verdict) was registered in docs/decisions.md ("The contest and the SQKF verdict")
# before any tuning trial or held-out test round ran; what was known then is listed there.

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": 10 seeds x 10,000 rounds; "quick": a smoke test
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise

# %% tags=["hide-input"]
import pandas as pd

from boxpush import Config
from boxpush import figures as F
from boxpush.figures import contest as CF
from boxpush.figures import verdict as VF
from boxpush.study import beyond, confirmatory, contest, experiments, lenient, rerank, versions

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
max_steps = Config().max_steps

# %% [markdown]
# ## At their defaults
#
# First every learner at its source's defaults, trained as the paper trains (random scenes
# with 0-11 obstacles, `experiments.SCALES`). Steps and success per training round, in blocks
# of rounds: each seed faint, the mean over seeds with its 95% bootstrap band. Lenient Q's
# success rises in its first rounds and then falls; its diagnosis follows the tuning budget.

# %% tags=["hide-input"]
results = experiments.run("beyond", scale)  # read from data/cache; computed only if missing
train, test = results["train"], results["test"]
print(f"{len(beyond.learners_in(train))} learners at their defaults; {train['seed'].nunique()} seeds x "
      f"{train['round'].max() + 1:,} training rounds")
F.publish(F.learning_curve(train, algos=beyond.learners_in(train)), "fig9_learning_curves", figures_dir)

# %% [markdown]
# After that training, on random test scenes with 11 obstacles (start–goal ≥ 300), one value
# per seed, the mean over seeds and its 95% interval over seeds. These scenes are not the
# verdict's map families and the settings are untuned, so this table is where the contest
# starts, not its result.

# %% tags=["hide-input"]
F.table(beyond.after_training(test), 3, digits={"steps": 0, "table_mb": 2},
        caption="at their defaults, after training, on random 11-obstacle scenes (95% over seeds)")

# %% [markdown]
# ## An equal tuning budget
#
# Each learner gets its defaults plus 16 random-search trials over its own registered ranges
# (docs/decisions.md, "The contest and the SQKF verdict"; `contest.SPACES`), every trial
# trained 4 seeds (100-103, apart from every test seed) x 1,000 rounds and scored on the
# validation family (20 random 11-obstacle maps apart from every test family; 2 rounds per
# seed and map, τ restarting, learning on): the score is the validation success, ties broken
# by steps, then by the earlier trial. The tuned setting is the best of the 17
# (`contest.TUNED`, checked against the trials by the tests).

# %% tags=["hide-input"]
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

# %% [markdown]
# ## Why Lenient Q unlearns
#
# Lenient Q's training success at its defaults rises and then falls (the learning curves
# above). The diagnosis registered in docs/decisions.md ("Lenient Q's unlearning") probes
# three suspected causes with one change each to Wei & Luke (2016)'s defaults, 4 seeds x
# 3,000 rounds, traced every 100 rounds: (a) *cooling into greediness* (MinTemp 10⁻⁶ keeps
# every state Boltzmann), (b) *leniency itself* (θ = 10⁻⁶ applies every negative update),
# (c) *the Boltzmann scale* (ω = 0.02 puts ω·T̄ at the rewards' scale). A probe removes the
# fall when its success over the last 1,000 rounds is within 0.05 of its first 1,000 (that
# measure was written after the defaults' trace, before any probe's).

# %% tags=["hide-input"]
trace = lenient.run_lenient_diagnosis(scale)
falls = lenient.lenient_falls(trace)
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
# **Reading the diagnosis** (written on 2026-12-24 after the results-version-2 rounds above;
# the first reading, on version 1's, said the same of (a) and (b)): the fall goes with the
# states that cool below MinTemp and turn greedy. They are few (under a tenth of the rows
# Lenient Q updated) but they are the states the team visits most. Keeping every state
# Boltzmann removes the fall; applying every negative update (no leniency) does not. At
# ω = 0.02 the early success does not drop, so (c) is not supported as stated: the early
# rounds' success is not exploration's alone. The Boltzmann scale matched to the rewards is
# still the best setting probed, high from the start, but under version 2 it keeps a small
# fall, just over the registered 0.05 (under version 1 it had none), so "a documented fix"
# (`lenient_selection = 0.02`) is too strong: it is the best of the probes, not a cure. The
# tuning budget's best trial (4 seeds x 1,000 rounds) cools from MaxTemp 7.8 to 3.7 with
# ω ≈ 0.045; trained for 10,000 rounds in the contest below it unlearns, as the defaults do.
# %% [markdown]
# ## The contest: the tuned learners on the held-out family
#
# Every learner at its tuned setting, trained as the confirmatory study trains its learners
# (10 seeds x 10,000 rounds on random scenes), then tested with the verdict's protocol on
# the held-out family (40 maps, 20 blocked and 20 open, drawn apart from every map the
# project had looked at): 5 rounds per seed and map, τ restarting (Team Q and Distributed Q:
# GLIE from the saved visits), with learning on in the test rounds (the headline, as the
# paper's robots go on learning) and off. Intervals are 95% bootstrap over seeds x maps, so
# they hold for other maps drawn the same way, not just these. The memory is what one team
# keeps, measured from the learner's arrays at its tuned setting.

# %% tags=["hide-input"]
first_round = contest.run_contest(scale)
again = rerank.run(scale)  # the second round's frozen-greedy rounds and added seeds (results version 2 on)
contest_log = rerank.full_contest(first_round, again)
table = contest.contest_table(contest_log)
held_table = table[table["family"] == "heldout"].assign(
    learner=lambda t: t["learner"].map(F.ALGO_LABELS), **{"test rounds": lambda t: t["test"]})
F.table(held_table[["learner", "test rounds", "success", "success_low", "success_high", "steps", "steps_low",
                    "steps_high", "MB per team"]],
        3, digits={"steps": 0, "MB per team": 2},
        caption="the tuned learners on the held-out family (95% over seeds x maps)")

# %% tags=["hide-input"]
n_maps = int(contest_log.loc[contest_log["family"] == "heldout", "map"].nunique())
F.publish(CF.contest_figure(table, "heldout", max_steps, n_maps), "contest_heldout", figures_dir)

# %% [markdown]
# ### On the exploratory families
#
# The same trainings on the families the project explored before the held-out one was drawn
# (fig6's invented map, the ladder of its variants, random11's 24 maps like fig6, and the
# obstacle-count family with 0-15 obstacles): success per test round with learning on, 95%
# over seeds x maps (fig6 is one map, so its interval is over seeds only).

# %% tags=["hide-input"]
on = table[table["test"] == "learning on"]
wide = on.assign(cell=[f"{s:.2f} [{lo:.2f}, {hi:.2f}]" for s, lo, hi in
                       zip(on["success"], on["success_low"], on["success_high"])])
wide = wide.pivot(index="learner", columns="family", values="cell")
wide = wide.reindex([a for a in contest.LEARNERS if a in wide.index])[
    [f for f in contest.CONTEST_FAMILIES["paper"] if f in wide.columns]]
wide.index = [F.ALGO_LABELS[a] for a in wide.index]
F.table(wide.rename_axis("learner").reset_index(),
        caption="success with learning on, per family (95% over seeds x maps)")

# %% [markdown]
# ## The authors' successor: the SQKF verdict
#
# SQKF claims "better performance than the conventional single-agent Q-learning algorithm or
# the team Q-learning algorithm" (Wang & de Silva 2010). The rule, registered before its
# results: version 2's C3 rule (the unpaired effect of SQKF's trained steps against the other
# learner's, share of the cap, positive = SQKF better, margin 0.2, 95% interval over seeds x
# maps) on the held-out family, success beside it. *Primary*: SQKF at its documented
# defaults, trained as the confirmatory study trains, against that study's single-agent Q and
# Team Q under R1 (ε = c/n(s) per robot: the textbook GLIE example, which per robot is not
# GLIE over joint actions, decision 4) and R2 (c/n(s)^(1/3)). *Secondary*: every learner at its tuned setting, SQKF against tuned
# single-agent Q and tuned Team Q (whose tuning chose its exploration reading among the
# registered ranges). The claim is reproduced against a learner only if that comparison is.

# %% tags=["hide-input"]
held = confirmatory.run(scale)
primary = contest.sqkf_verdict(held, contest.run_sqkf(scale), max_steps).assign(setting="defaults (primary)")
held_contest = contest_log[contest_log["family"] == "heldout"]
secondary = contest.sqkf_verdict(held_contest, held_contest[held_contest["decision"] == "tuned sqkf"], max_steps,
                                 against=("tuned single", "tuned team")).assign(setting="tuned (secondary)")
sqkf_verdict = pd.concat([primary, secondary], ignore_index=True)
F.table(sqkf_verdict.assign(**{
    "test rounds": sqkf_verdict["test"],
    "verdict": sqkf_verdict["verdict"].where(sqkf_verdict["metric"] == "steps", "(reported beside)"),
    "effect [seeds x maps]": [f"{e:+.3f} [{lo:+.3f}, {hi:+.3f}]" for e, lo, hi in
                              zip(sqkf_verdict["estimate"], sqkf_verdict["ci_low"], sqkf_verdict["ci_high"])]})[
    ["setting", "claim", "against", "test rounds", "metric", "effect [seeds x maps]", "margin", "verdict"]],
    caption="SQKF against the paper's learners on the held-out family (rules v2, C3)",
    colours=VF.OUTCOME_COLOURS, columns=["verdict"])

# %% [markdown]
# ## Which learner would the paper's authors have wanted?
#
# The paper asks for a learner whose robots keep their own small tables, need no
# communication and still coordinate. The rule (written with the contest's code, before the
# contest's own results, but on 2026-12-18 after the tuning results, in which Team Q led on
# exactly this metric): on the held-out family with learning on, the learner with the highest mean
# success; it is *ahead of* another learner when the 95% interval (seeds x maps) of its
# success effect against it lies above 0, *tied with* it otherwise; its memory per team and
# what its robots must know of each other are printed beside. At the quick scale (a few seeds
# and rounds) the intervals are wide and the ranking is not a finding.
#
# **Disclosed beside the contest** (registered in docs/decisions.md, "The second referee
# round"): Team Q's default GLIE power p = 1/3 was chosen on version-1 multiverse results
# (decision 4), before the contest.

# %% tags=["hide-input"]
ranking = contest.best_learner(contest_log, max_steps)
if len(ranking):
    winner = ranking["best"].iloc[0]
    F.table(ranking.assign(against=ranking["against"].map(F.ALGO_LABELS),
                           best=ranking["best"].map(F.ALGO_LABELS))[
        ["best", "against", "estimate", "ci_low", "ci_high", "ahead"]],
        caption="the best learner's success effect against each other learner (held-out, learning on)")
    needs = {"team": "every robot observes the others' actions (joint-action tables)",
             "sqkf": "a predefined order; at its tuned setting a robot observes no earlier robot"}
    mb = table.loc[(table["learner"] == winner) & (table["family"] == "heldout"), "MB per team"].iloc[0]
    ahead = [F.ALGO_LABELS[a] for a in ranking.loc[ranking["ahead"], "against"]]
    tied = [F.ALGO_LABELS[a] for a in ranking.loc[~ranking["ahead"], "against"]]
    print(f"highest success on the held-out family: {F.ALGO_LABELS[winner]}; ahead of "
          f"{', '.join(ahead) or 'none'}; tied with {', '.join(tied) or 'none'}; {mb:.2f} MB per team; "
          f"{needs.get(winner, 'each robot sees only its own action and the shared reward')}")

# %% [markdown]
# **The same rule under the other test modes** (registered in the second referee round): with
# learning off in the test rounds (exploring as in training, no updates), and with learning
# off entirely (frozen-greedy) once its test rounds exist; the rule is unchanged. On the
# exploratory families the rule's best learner per mode is listed beside.

# %% tags=["hide-input"]
modes = rerank.rankings(contest_log, max_steps)
F.table(modes.assign(against=modes["against"].map(F.ALGO_LABELS), best=modes["best"].map(F.ALGO_LABELS))[
    ["test", "best", "against", "estimate", "ci_low", "ci_high", "ahead"]],
    caption="the registered ranking rule on the held-out family, per test mode")
per_family = pd.concat([rerank.rankings(contest_log, max_steps, f).assign(family=f)
                        for f in contest.CONTEST_FAMILIES[scale][1:]], ignore_index=True)
F.table(per_family.groupby(["family", "test"], sort=False)["best"].first().map(F.ALGO_LABELS).reset_index(),
        caption="the rule's best learner per exploratory family and test mode")

# %% [markdown]
# **The four best at 20 seeds** (registered in the second referee round): the learning-on
# contest's four highest, trained again with 10 more seeds at their tuned settings and
# tested alike; the same rule over all the seeds.

# %% tags=["hide-input"]
twenty = rerank.twenty_seeds(first_round, again, max_steps)
if len(twenty):
    F.table(twenty.assign(against=twenty["against"].map(F.ALGO_LABELS), best=twenty["best"].map(F.ALGO_LABELS))[
        ["test", "best", "against", "estimate", "ci_low", "ci_high", "ahead"]],
        caption="the registered ranking rule over every seed of the four best (held-out family)")
else:
    print("no second round under this results version")

# %% [markdown]
# **Results version 1 beside version 2** (`boxpush.study.versions`; the contest's rankings of
# version 1 are kept in `data/results_v1`): per protocol, each learner's standing against the
# best under both versions, and whether it moved. At the quick scale there is nothing to
# compare.

# %% tags=["hide-input"]
if scale == "paper":
    ranks = modes[modes["test"].isin(versions.COMPARED_MODES)]
    both = versions.ranking_side_by_side(versions.read_snapshot()["contest"],
                                         ranks.assign(learn=ranks["test"] == "learning on"))
    F.table(both.assign(**{c: both[c].map(F.ALGO_LABELS, na_action="ignore") for c in ("against", "best v1", "best v2")}),
            caption="the contest's ranking under results version 1 and 2 (held-out family)")

# %% [markdown]
# **Reading the contest** (written on 2026-12-24 after the results-version-2 contest above;
# the first reading, on version 1's, is in the git history). Tuned alike and tested on the
# same held-out maps, no learner of the top four is ahead of the others with learning on:
# Hysteretic Q has the highest mean success, tied with single-agent Q, Team Q and SQKF, and
# at 20 seeds still tied with single-agent Q and Team Q. Under version 1 Team Q was ahead of
# every other learner; that outcome is fragile: it moved with the physics' last bits and the
# tuning choices that followed them (version 2's tuning kept Team Q's defaults, under which
# it is the confirmatory study's R2, and chose other settings for single-agent Q and Lenient
# Q). The expectation registered before the version-2 results (docs/decisions.md, "Results
# version 2: what is expected to move") was that Team Q would stay first with at least one of
# its leads becoming a tie; Team Q is no longer first by mean success, though tied with the
# learner that is, and that expectation did not foresee the tuning choosing other settings.
# What holds in both versions: the paper's finding that Team Q fails among many obstacles
# belongs to two of the three readings of its unstated exploration schedule (R1 and R3, whose
# ε decays as 1/n(s); R3, the literal reading, is GLIE), not to Team Q, which learns under
# c/n(s)^(1/3) as well as the best learners of the contest. The paper's authors wanted small,
# separate tables and no communication; Team Q gives neither (its tables are the largest, and
# every robot must see the others' actions), while Hysteretic Q and single-agent Q, at the
# top with it, give both. When learning stops (learning off, or frozen-greedy) Distributed
# Q, whose optimistic updates make its greedy policy the learned one, is ahead of every
# other learner, though with learning on it trails the top four. SQKF reaches single-agent
# Q's success at about twice its steps, so the authors' own successor does not beat the
# learner it was built to improve on. Lenient Q at its tuned setting unlearns over the
# contest's 10,000 rounds (above).
