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
# # 10 · Why Team Q fails: the mechanism behind the paper's finding
#
# Notebook 07 found where the paper's result lives: under the textbook GLIE schedule ε =
# c/n(s) (reading R1) Team Q does not improve with training, as the paper reports (claim C2
# *reproduced* on the held-out maps, learning on), under c/n(s)^(1/3) (R2) it does (C2 *not
# reproduced*). The paper explains its result without testing it (Sec. V): "some random
# actions are necessary to solve the local maximum problem", Team Q's "probability of random
# action is still too low", and single-agent Q's peers act as "random noise" that "can help
# the robot team to escape from a local maximum". This notebook tests that explanation and
# the project's own (`docs/decisions.md`, decision 4: robots exploring independently try a
# given joint deviation with probability of order εⁿ, so only Σ εⁿ = ∞ tries every joint
# action infinitely often, which needs p·n ≤ 1).
#
# **What was known when the predictions were written.** The predictions below were
# registered in `docs/decisions.md` ("Predictions for the mechanism") on 2026-12-17, before
# any of these experiments ran; the study's scale was registered after them and before its
# results. The definition of the Fig. 6-7 pattern (question 5) was committed at 23:47 UTC
# that day, after the held-out test rows it reads were in the repository (21:31 and 22:04):
# a description written with those rows available, not a blind prediction. Known then
# (results version 1): at n = 3, Team Q under p = 1 fails on random11 and learns under p =
# 1/3 and 1/6; single-agent Q learns only when τ restarts each round; a box at rest earns
# about +0.255 a step. Nothing had been run at p = 2/3, 1/2 or 1/4, with 2 or 4 robots, with
# the reward shifted, or with correlated or added exploration noise. The second referee
# round's controls and points (`docs/decisions.md`, "The second referee round") were
# registered on 2026-12-24 with every version-1 result of this notebook known and before any
# result of results version 2; they exist under version 2 only. Every result below is
# version 2's (one Chipmunk Space per world); where an outcome is not version 1's, the
# reading at the end says so.
#
# **Scale (declared).** Every experiment trains 8 seeds x 2,000 rounds (a fifth of the
# paper's 10,000) and tests on the 24 maps of random11, 2 rounds per map and seed, τ
# restarting, learning on, trained tables against zero tables; intervals are 95% over seeds
# x maps (`judge.stats.crossed_ci`). The paper-scale points (10 seeds x 10,000 rounds, 5
# test rounds per map) are the exploratory multiverse's n = 3 trainings of p = 1 and p = 1/3
# (notebook 07) and, for n = 2 and 4, one training each at the predicted boundary p = 1/n,
# chosen after the first sweep results had been seen: the git history shows them added at
# 23:59 UTC on 2026-12-17, after the reduced-scale results for n = 3 and n = 2 (every p)
# were in the repository and with the first n = 4 results, so they are a check of the
# reduced scale, not a prediction (docs/decisions.md notes it beside the rule); the second
# referee round added Team Q at n = 4 with p = 1/2 and 2/3 and single-agent Q at n = 2,
# registered before their results. The learners `team_counted` and `single_probed` play Team
# Q and single-agent Q to the bit and also count what they did
# (`boxpush.learners.ablations`).

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": the study's declared scale; "quick": a smoke test
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
decisions_path = "../docs/decisions.md"

# %% tags=["hide-input"]
import re
from pathlib import Path

import pandas as pd
from IPython.display import Markdown, display

from boxpush import figures as F
from boxpush.figures import mechanism as MF
from boxpush.study import confirmatory, mechanism, why

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
text = Path(decisions_path).read_text(encoding="utf-8")
registered = re.search(r"## Predictions for the mechanism.*?(?=\n## )", text, re.S).group(0)
display(Markdown(registered.replace("## Predictions", "### Predictions", 1)))

# %% tags=["hide-input"]
log = why.run(scale)
paper = why.run_paper_points(scale)
results = why.derived(scale)
table = mechanism.outcomes(log)
paper_table = mechanism.outcomes(paper)
cols = ["training", "seeds", "maps", "success before", "success after", "gain", "steps after", "judged"]
print(f"{len(log):,} test rounds of {log['decision'].nunique()} trainings; {log['seed'].nunique()} seeds x "
      f"{log['map'].nunique()} maps")


def show(t, caption):
    return F.table(t[cols].assign(**{
        "success after": [F.percent(v) + f" [{F.percent(lo)}, {F.percent(hi)}]"
                          for v, lo, hi in zip(t["success after"], t["after low"], t["after high"])],
        "gain": [f"{v:+.3f} [{lo:+.3f}, {hi:+.3f}]" for v, lo, hi in zip(t["gain"], t["gain low"], t["gain high"])]}),
        caption=caption)


# %% [markdown]
# ## 1. Where Team Q stops learning
#
# Team Q for n = 2, 3 and 4 robots under ε = c/n(s)ᵖ per robot (c = 1), p from 1 to 1/4.
# *Prediction 1*: the largest p at which Team Q learns is p* = 1/n; supported if for each n
# every p ≤ 1/n learns and every p ≥ 2/n fails, refuted if some p ≤ 1/n fails or some
# p ≥ 2/n learns. A training *learns* when trained success exceeds untrained success by at
# least 0.1 with the interval above 0, and *fails* when trained success is at most 5% with
# the interval's top below 10%.

# %% tags=["hide-input"]
sweep = mechanism.sweep_points(table)
display(show(sweep, "Team Q by team size n and GLIE power p (random11, 95% over seeds x maps)"))
points = mechanism.sweep_points(paper_table)
display(show(points, "paper-scale points: 10 seeds x 10,000 rounds, 5 test rounds per map"))
F.publish(MF.boundary_figure(table, points), "why_boundary", figures_dir)

# %% [markdown]
# Team size changes more than the joint space: fewer robots push the box less far per step,
# and more robots explore more often per step (with n robots each exploring with probability
# ε, some robot explores with probability 1 − (1 − ε)ⁿ ≈ n·ε). The control below, single-agent
# Q with 2 and 4 robots, was added after the sweep's first results showed Team Q learning at
# no p with two robots; it tells whether a team of that size learns the task at all. The
# second referee round added single-agent Q with 2 robots at paper scale (the second table).

# %% tags=["hide-input"]
controls = ["single n=2", "single", "single n=4"]
display(show(table.set_index("training").loc[[c for c in controls if c in set(table["training"])]].reset_index(),
             "control: single-agent Q by team size (random11, 95% over seeds x maps)"))
control_points = paper_table[paper_table["training"].isin(controls)].reset_index(drop=True)
if len(control_points):  # a paper-scale point of results version 2 only
    display(show(control_points, "control at paper scale: 10 seeds x 10,000 rounds, 5 test rounds per map"))

# %% tags=["hide-input"]
boundary = mechanism.judge_boundary(table)
F.table(boundary, caption="prediction 1, per team size")

# %% [markdown]
# The second referee round registered how the paper-scale points are read
# (`docs/decisions.md`, "The second referee round"): "the boundary rises with team size" is
# said only if at n = 4 some p ≥ 1/2 learns while at n = 3 p = 1 fails, and single-agent Q
# at n = 2 learns (else the n = 2 comparison is confounded and says so).

# %% tags=["hide-input"]
if "single n=2" in set(paper_table["training"]):  # its points exist under results version 2 only
    size = mechanism.judge_team_size(paper_table)
    print(f"the boundary rises with team size: {size['rises with team size']} by the registered rule; "
          f"the n = 2 comparison is {size['n = 2']}")

# %% [markdown]
# ## 2. How much of the joint space is ever tried
#
# From the counts of `team_counted` at the end of training: the share of visited states
# whose every joint action was executed at least k times, the median tries per (visited
# state, joint action) pair, and, from the visits n(s), the share of training steps taken
# with ε < 0.01 and the share taken so at states that still had an untried joint action at
# the end (every such step chose among untried actions almost greedily). *Prediction 2*:
# under p = 1 fewer than 10% of visited states have all 216 joint actions tried, and under
# p = 1/3 that share is several times larger; refuted if the two differ by less than a
# factor of 2.

# %% tags=["hide-input"]
cov = results["coverage"]
by = cov.groupby("training", sort=False).mean(numeric_only=True).drop(columns="seed").reset_index()
F.table(by, caption="coverage at the end of training, mean over seeds")

# %% tags=["hide-input"]
three = by.set_index("training")
if {"n=3 p=1", "n=3 p=1/3"} <= set(three.index):
    low, high = three.loc["n=3 p=1", "all tried >= 1"], three.loc["n=3 p=1/3", "all tried >= 1"]
    ratio = high / low if low > 0 else (float("inf") if high > 0 else 1.0)  # (both 0: no difference)
    verdict = "supported" if low < 0.10 and ratio >= 2 else "refuted" if ratio < 2 else "not supported"
    print(f"prediction 2: all 216 joint actions tried in {low:.4%} of visited states under p = 1 and "
          f"{high:.4%} under p = 1/3 (x{ratio:.1f}): {verdict} by the registered rule")
    if high < 0.01:
        print("  but under neither schedule has any but a handful of states had every joint action tried: the "
              "schedules differ in the share of pairs ever tried "
              f"({1 - three.loc['n=3 p=1', 'pairs never tried']:.1%} against "
              f"{1 - three.loc['n=3 p=1/3', 'pairs never tried']:.1%}) and in the steps taken almost greedily "
              f"({three.loc['n=3 p=1', 'steps with eps < 0.01']:.1%} against "
              f"{three.loc['n=3 p=1/3', 'steps with eps < 0.01']:.1%}), not in complete states")
F.publish(MF.tries_figure(results["tries"], ["n=3 p=1", "n=3 p=1/2", "n=3 p=1/3", "n=3 p=1/4"]), "why_tries",
          figures_dir)
F.table(mechanism.epsilon_by_visit(1.0).merge(mechanism.epsilon_by_visit(1 / 3), on="visit k",
                                              suffixes=(" (p = 1)", " (p = 1/3)")),
        caption="GLIE's ε = c / k^p at a state's k-th visit (Sec. III), c = 1")

# %% [markdown]
# ## 3. Is the local maximum the reward's?
#
# A box that does not move earns w2·R_rotation + w3·R_obstacle = 0.05·0.1 + 0.25·1.0 =
# +0.255 a step when nothing is detected (eqs. 3-5), so standing still is a positive-return
# policy. The shifted reward R' = R − 0.255 on every step (`Config.reward_offset`) makes a
# box at rest earn 0 with nothing detected and less beside an obstacle; every other step is
# shifted by the same constant, so a round's return now falls with its length. One more
# effect, which the prediction did not name: Q starts at 0, which under R' is above every
# value a policy can reach, so the untried actions look best (optimism under R'). *Prediction
# 3* (the paper's "local maximum" reading): with R', Team Q under p = 1 learns; refuted if it
# still fails (then the failure is exploration's, not the reward's).

# %% tags=["hide-input"]
pick = ["single", "single R'", "n=3 p=1", "n=3 p=1 R'", "n=3 p=1/3", "n=3 p=1/3 R'"]
display(show(table.set_index("training").loc[[p for p in pick if p in set(table["training"])]].reset_index(),
             "the reward ablation: R against R' (random11, 95% over seeds x maps)"))
F.publish(MF.ablation_figure(table, pick, "The reward ablation: R against R' (random11)"), "why_reward", figures_dir)
judged = table.set_index("training")["judged"]
if "n=3 p=1 R'" in judged:
    r = table.set_index("training").loc["n=3 p=1 R'"]
    print(f"prediction 3: Team Q under p = 1 with R' {r['judged']}: "
          + {"learns": "supported", "fails": "refuted"}.get(r["judged"], "neither supported nor refuted")
          + f" (trained success {F.percent(r['success after'])}, zero tables {F.percent(r['success before'])}: "
          f"gain {r['gain']:+.3f} [{r['gain low']:+.3f}, {r['gain high']:+.3f}])")

# %% [markdown]
# The optimism-matched control (the second referee round): the paper's R with every Q entry
# starting at Q₀ = 0.255/(1 − β) = 2.55 instead of 0 (`Config.q_init`). Shifting every reward
# by −0.255 shifts every Q-value by −0.255/(1 − β), so this control makes the same updates
# and choices as R' from zero tables except at the goal, whose target has no bootstrap term.
# Its registered separating outcome: "an optimistic start" if its trained success is within
# 0.1 of R''s (the difference's interval inside [−0.1, 0.1]), "the at-rest reward" if
# within 0.1 of R's, otherwise inconclusive.

# %% tags=["hide-input"]
separated = mechanism.control_outcomes(log)


def show_controls(names, caption):  # the second round's controls (results version 2 only)
    part = separated[separated["control"].isin(names)].reset_index(drop=True) if len(separated) else separated
    if not len(part):
        return
    ci = {f"minus {w}{end}": part[f"{w} {side}"] for w in ("first", "second") for end, side in
          (("_low", "low"), ("_high", "high"))}
    display(F.table(part.drop(columns=[f"{w} {side}" for w in ("first", "second") for side in ("low", "high")])
                    .assign(**ci), caption=caption))


pick = ["single", "single R'", "single Q0", "n=3 p=1", "n=3 p=1 R'", "n=3 p=1 Q0"]
if "single Q0" in set(table["training"]):
    display(show(table.set_index("training").loc[[p for p in pick if p in set(table["training"])]].reset_index(),
                 "the optimism-matched control (Q0) beside R and R' (random11, 95% over seeds x maps)"))
show_controls(["optimism, single-agent Q", "optimism, Team Q (p = 1)"],
              "the optimism-matched control: trained success against R' (first) and R (second)")

# %% [markdown]
# How often does the box stand still against an obstacle, and for how long? One traced test
# round per seed on each of the first six random11 maps (`mechanism.stillness`): the share
# of steps at rest (the centre moves less than 0.01, the box turns less than 1e-4 rad), the
# share at rest while touching an obstacle, and the longest such spell of a round; for Team Q
# also GLIE's ε over the round's steps (its mean, and the share of steps with ε < 0.01).

# %% tags=["hide-input"]
still = results["stillness"]


def per_step(g, column):  # a per-round share, weighted by the rounds' steps (None where not recorded)
    if column not in g or g[column].isna().any():
        return None
    return (g[column] * g["steps"]).sum() / g["steps"].sum()


summary = still.groupby("training", sort=False).apply(lambda g: pd.Series({
    "rounds": len(g), "success": g["success"].mean(), "steps (mean)": g["steps"].mean(),
    "share of steps at rest": g["at rest"].sum() / g["steps"].sum(),
    "share at rest touching": g["at rest touching"].sum() / g["steps"].sum(),
    "longest spell (median)": g["longest spell"].median(), "longest spell (max)": g["longest spell"].max(),
    "GLIE ε (mean over steps)": per_step(g, "eps (mean)"), "steps with ε < 0.01": per_step(g, "eps < 0.01 (share)")}),
    include_groups=False).reset_index()
display(F.table(summary, digits={"rounds": 0, "steps (mean)": 0, "longest spell (max)": 0},
                caption="the box at rest in traced test rounds of the trained teams"))
F.publish(MF.stillness_figure(summary), "why_stillness", figures_dir)

# %% [markdown]
# ## 4. Is peer noise what saves single-agent Q?
#
# Two ablations of the paper's explanation. (a) Single-agent Q whose robots draw their
# Boltzmann actions from one shared uniform per step (`single_shared`): their random choices
# are correlated, so the peers no longer add independent noise. *Prediction 4a*: a loss;
# refuted if its trained success is within 0.05 of independent single-agent Q's, or higher.
# (b) Team Q under p = 1 whose robots each replace their action by a uniform one at the rate
# at which single-agent Q's robots take non-greedy actions, measured over its training
# (`team_noisy`). *Prediction 4b*: Team Q then learns; refuted if it still fails.

# %% tags=["hide-input"]
probe = results["probe"]
if len(probe):
    rate = probe["non_greedy"].sum() / probe["actions"].sum()
    print(f"single-agent Q's robots took {probe['actions'].sum():,} actions in training, "
          f"{F.percent(rate)} of them not greedy (per seed: "
          + ", ".join(F.percent(v) for v in probe["non_greedy"] / probe["actions"]) + ")")
pick = ["single", "single shared stream", "n=3 p=1", "n=3 p=1 + peer noise"]
part = table.set_index("training").loc[[p for p in pick if p in set(table["training"])]].reset_index()
display(show(part, "peer-noise ablations (random11, 95% over seeds x maps)"))
F.publish(MF.ablation_figure(table, pick, "The peer-noise ablations (random11)"), "why_noise", figures_dir)
t = table.set_index("training")
if {"single", "single shared stream"} <= set(t.index):
    gap = t.loc["single shared stream", "success after"] - t.loc["single", "success after"]
    print(f"prediction 4a: shared-stream minus independent trained success {gap:+.3f}: "
          + ("refuted" if gap >= -0.05 else "supported"))
if "n=3 p=1 + peer noise" in t.index:
    r = t.loc["n=3 p=1 + peer noise"]
    print(f"prediction 4b: Team Q under p = 1 with peer noise {r['judged']}: "
          + {"learns": "supported", "fails": "refuted"}.get(r["judged"], "neither supported nor refuted")
          + f" (trained success {F.percent(r['success after'])}, zero tables {F.percent(r['success before'])}: "
          f"gain {r['gain']:+.3f} [{r['gain low']:+.3f}, {r['gain high']:+.3f}])")

# %% [markdown]
# The correlated-noise control (the second referee round, `single_shifted`): single-agent Q
# whose robots draw from one uniform u per world and step, as in the shared stream, but
# robot i uses (u + i/n) mod 1, so their draws are as dependent as there while robots whose
# rows are equal pick different actions: their pushes are not aligned. Its registered
# separating outcome, on zero-table success: within 0.1 of independent single-agent Q's,
# "coordination"; within 0.1 of the shared stream's, "dependence"; otherwise inconclusive.

# %% tags=["hide-input"]
pick = ["single", "single shared stream", "single shifted stream"]
if "single shifted stream" in set(table["training"]):
    display(show(table.set_index("training").loc[pick].reset_index(),
                 "the correlated-noise control beside the independent and shared streams (random11)"))
show_controls(["correlated noise"],
              "the correlated-noise control: zero-table success against independent (first) and shared (second)")

# %% [markdown]
# ## 5. How map-specific is the paper's Fig. 6-7 pattern?
#
# On the 40 held-out 11-obstacle maps of the confirmatory study (notebook 07; 10 seeds x
# 10,000 rounds, 5 test rounds per seed and map), the share of (seed, map) cells that show
# the paper's whole pattern: single-agent Q from at least 4,000 steps untrained to at most
# 1,500 trained, and Team Q at least 4,750 both untrained and trained (the registered
# definition). That share is the chance that one run on one map, as the lost Fig. 6a shows,
# displays the whole pattern. The definition was committed after the held-out rows it reads
# were in the repository (2026-12-17, above), so it is descriptive, not blind to them. Per
# protocol as registered (learning on, off) and, from results version 2, frozen-greedy too
# (the second referee round; notebook 07).

# %% tags=["hide-input"]
held = confirmatory.run(scale)
shares = mechanism.pattern_share(held)
display(F.table(shares, digits={c: 4 for c in shares.columns if c.startswith("share") or c in ("low", "high")},
                caption="cells of the held-out family showing the Fig. 6-7 pattern"))
F.publish(MF.pattern_figure(shares), "why_pattern", figures_dir)

# %% [markdown]
# ## 6. With learning off entirely
#
# The second referee round tests the ablations, the new controls and their references also
# under the frozen-greedy protocol: tables frozen, every action greedy, each robot's ties
# broken at random from its own test stream, so zero tables are a team pushing uniformly at
# random. The same rule judges each training; the predictions above are judged on the
# headline protocol (learning on) only.

# %% tags=["hide-input"]
frozen = mechanism.outcomes(log, "frozen-greedy")
if len(frozen):  # tested under results version 2 only
    display(show(frozen, "learning off entirely (frozen-greedy; random11, 95% over seeds x maps)"))

# %% [markdown]
# ## What the evidence supports
#
# Generated from the tables above:

# %% tags=["hide-input"]
# NBVAL_IGNORE_OUTPUT
for line in mechanism.answers(table, boundary, by, results["probe"]):
    print("*", line)

# %% tags=["hide-input"]
moved = ["n=3 p=1/4", "n=3 p=1 R'"]  # judged "learns" under results version 1 (the reading below)
display(show(table.set_index("training").loc[[m for m in moved if m in set(table["training"])]].reset_index(),
             "the two rows judged learns under results version 1, as judged here"))

# %% [markdown]
# **Reading the evidence** (written on 2026-12-24 after the results-version-2 results above
# were computed; version 1's numbers are this notebook's as executed under results version 1):
#
# * *Two judged rows and one prediction moved with the physics' last bits.* Under results
#   version 1 Team Q under p = 1 with R' learned (33.9% → 52.1%, gain +0.182 [+0.016,
#   +0.339]) and Team Q at n = 3 under p = 1/4 learned (71.6% → 83.9%, gain +0.122 [+0.052,
#   +0.201]); under version 2 both are *neither* (the table just above), so prediction 3,
#   *supported* under version 1, is now *neither supported nor refuted*. On the held-out
#   family the Fig. 6-7 pattern now shows in 0.25% of cells with learning off under R1 and
#   R3 (version 1: 0%). Every other judged row, paper-scale point and prediction has version
#   1's word. A result that moves with the physics' last bits is fragile, and so is any
#   reading that rests on it.
# * *The boundary does not fall as 1/n; it rises with n* (prediction 1 *refuted* for n = 2
#   and 4, *inconclusive* for n = 3, as under version 1; the second round's reading of the
#   paper-scale points *supported*): at the reduced scale the largest p that learns is 2/3
#   for four robots, 1/2 for three and none for two. At paper scale three robots fail under
#   p = 1, four learn under p = 1/2 and single-agent Q with two robots learns, so the n = 2
#   comparison is not confounded by the registered rule; but four robots under p = 2/3 are
#   *neither* at paper scale, where the reduced scale has them learn. Two things change with
#   n besides the joint space: the chance per step that some robot explores (about n·ε), and
#   the task itself (two robots move the box less far, and single-agent Q with two robots is
#   *neither* at the reduced scale and learns at paper scale only to a low success: the
#   control's tables). The argument of decision 4, that Σ εⁿ = ∞ is needed to try every
#   joint action infinitely often, is about the limit; within 2,000 rounds no training of
#   the sweep at n = 3 or 4, the learning ones included, tried every joint action of more
#   than a small share of its visited states (section 2's table).
# * *Under c/n(s) Team Q is greedy on a table of zeros* (prediction 2 *supported*, as under
#   version 1, though complete states are a handful under either schedule): ε is below 0.01
#   after a state's hundredth visit, so almost every training step is greedy at states whose
#   joint actions are mostly untried; under c/n(s)^(1/3) ε stays above 0.01 for a million
#   visits.
# * *The local maximum and the reward*: the trained c/n(s) team leaves the box at rest on
#   almost every traced step, mostly away from any obstacle (section 3's stillness table), a
#   policy that earns the at-rest +0.255 a step, more than the 0 an untried action promises.
#   With R' Team Q under c/n(s) no longer fails, but its gain over zero tables, which R'
#   lifts as well, falls short of the 0.1 margin with an interval reaching below 0:
#   *neither*, so prediction 3 is *neither supported nor refuted*. The optimism-matched
#   control is *inconclusive* for both learners by its registered rule: for Team Q its zero
#   tables do as R''s do but its trained success is far below R''s and near R's, the
#   interval of that last difference reaching just past 0.1; for single-agent Q it lies
#   between the two, its interval against R''s reaching past −0.1. Whether R' acts through
#   the at-rest reward or through its optimistic start is therefore not decided here.
# * *Peer noise, by the registered rule*: Team Q with single-agent Q's measured rate of
#   non-greedy actions per robot no longer fails, but its gain from learning stays below the
#   0.1 margin: the rule's *neither*, so prediction 4b is *neither supported nor refuted*,
#   as under version 1 (the noise alone lifts even zero tables). Correlating single-agent
#   Q's robots' draws does not hurt it (prediction 4a *refuted*, as under version 1), but
#   the shared stream also makes the robots push the same way. The control that correlates
#   the draws without aligning the pushes is *inconclusive* by its rule: its zero-table
#   success is near independent single-agent Q's and far from the shared stream's, but the
#   interval of the first difference reaches past −0.1. Trained, that control *fails* (a
#   description: nothing was registered on its trained success). That single-agent Q needs
#   its peers' choices to be independent noise is not supported; that random actions help
#   the team is not refuted.
# * *With learning off entirely* (section 6): no team brings the box home with zero tables;
#   trained single-agent Q *fails*, as do Team Q under c/n(s) and the correlated-noise
#   control, while Team Q under c/n(s)^(1/3), Team Q under c/n(s) with R' or with the peer
#   noise, and the shared stream *learn*. Single-agent Q's trained tables, acted on
#   greedily, bring no box home: its success with learning on needs what those test rounds
#   add, exploration and learning.
# * *The Fig. 6-7 pattern is rare map by map*: on the held-out family only a few percent of
#   (seed, map) cells show the whole pattern under R1 and R3 with learning on or
#   frozen-greedy, and a fraction of a percent with learning off; under R2 none with
#   learning on or off (section 5's table). A single map showing it, as Fig. 6a did, was the
#   exception on random 11-obstacle maps.
