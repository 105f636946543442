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
# # 07 · The verdict: the claims of Secs. V-VI, judged before their results
#
# A claim of the paper holds here only if it survives the referee's question: *is that the
# map, the protocol, or a decision of ours?* This notebook gives the verdict by the rules of
# **version 2** (`docs/decisions.md`, "Verdict rules, version 2 (pre-registered)"), and
# beside it the verdict of **version 1** (the first pre-registered rules), which stays
# reproducible.
#
# **Version 2** answers a referee's review of version 1:
#
# * intervals resample **seeds and maps** (a trained team and a map are crossed random
#   effects: the two-way "pigeonhole" bootstrap of Owen 2007), since the claim is about
#   maps like these, not about these maps; the seeds-only interval of version 1 is shown
#   beside, labelled;
# * the headline is judged on a **held-out family** of 40 random 11-obstacle maps (20 with
#   an obstacle on the start-goal line, 20 open), drawn from a seed committed with the rules
#   and not used before the code was tested: the **confirmatory** set; the other families
#   are exploratory;
# * a few **co-primary comparisons**, each with learning on and with learning off in the
#   test rounds, and each of Team Q's claims under **three readings** of the paper's "the
#   GLIE policy" (Sec. III), which names no schedule: (R1) ε = c/n(s) per robot, the
#   textbook example; (R2) ε = c/n(s)^(1/3) per robot, version 1's baseline; (R3) ε-greedy
#   over joint actions, one draw per step for the whole team, ε = c/n(s);
# * Fig. 7's claim is a **level** ("near 5,000 steps before and after; the robots always
#   fail"), judged by a level rule; "partly" is split into *smaller than claimed* and
#   *size unresolved*; the remedies of Sec. V are judged against Team Q trained with the
#   reading's own schedule, not against zero tables;
# * identical worlds are counted once, and the grid of worlds is a **dashboard**, drawn as
#   a specification curve (Simonsohn, Simmons & Nelson 2020), not a frequency.
#
# **What was known when the version-2 rules were written** (the rules say so too): the whole
# version-1 multiverse at paper scale on the four exploratory families, including that Team
# Q fails under c/n(s) and learns under c/n(s)^(1/3), that frozen tables do much worse than
# learning on, and a referee's recomputation of the headline intervals with maps resampled.
# To avoid fitting the rules to those results, the margins are version 1's, unchanged. No
# test round had been run on the held-out family; git history shows the rules, the held-out
# seed and the code committed before the first result on it.

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": the verdict; "quick": a smoke test of the code
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
decisions = None  # None: every decision of multiverse.DECISIONS; or a list of their names
map_path = "../data/maps/fig5.json"  # the Fig. 5 scene (notebook 04)
fig5_seeds = list(range(10))

# %% tags=["hide-input"]
import dataclasses

import pandas as pd
from IPython.display import display

from boxpush import Config, load_map, train
from boxpush import figures as F
from boxpush.figures import multiverse as MF
from boxpush.figures import verdict as VF
from boxpush.judge import secondary as S
from boxpush.judge import tables as T
from boxpush.judge import verdict_v2 as V
from boxpush.judge import worlds as W
from boxpush.judge.verdict import OUTCOMES, Rules
from boxpush.study import confirmatory, multiverse, versions

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
rules = Rules()
F.table(pd.DataFrame({"rule": [f.name for f in dataclasses.fields(rules)],
                      "value": [repr(getattr(rules, f.name)) for f in dataclasses.fields(rules)]}),
        caption="the pre-registered rules (boxpush.judge.verdict.Rules)")

# %% [markdown]
# ## The data
#
# The confirmatory study (`boxpush.study.confirmatory`) trains single-agent Q and Team Q under R1,
# R2 and R3 and each reading's remedy (its GLIE power halved), 10
# seeds x 10,000 rounds each at paper scale, and tests every training (and zero tables for
# the four baselines) on the 40 held-out maps, 5 rounds per seed and map, τ restarting,
# learning on and off. The exploratory multiverse (`multiverse.run_multiverse`) is version
# 1's: every world's test rounds on the four exploratory families. Both are read from
# `data/cache`, computing only what is missing.
#
# The paper's other remedy, R2's "3x training" (3x the rounds), was registered for the
# held-out family with version 2's rules and dropped from it the same evening, before the
# first held-out test round was committed (git history, 2026-12-17), for compute alone; it is
# judged on the exploratory families only (below), and the second referee round restores it
# on the held-out family.

# %% tags=["hide-input"]
max_steps = Config().max_steps
held = confirmatory.run(scale)
chosen = list(multiverse.DECISIONS) if decisions is None else list(decisions)
log = multiverse.run_multiverse(scale, decisions=chosen)
judged = multiverse.verdicts(log, rules)
missing = [d for d in multiverse.DECISIONS if d not in chosen]
print(f"confirmatory: {len(held):,} test rounds on the held-out family, {held['seed'].nunique()} seeds x "
      f"{held['map'].nunique()} maps; trainings: {', '.join(dict.fromkeys(held['decision']))}")
print(f"exploratory: {len(log):,} test rounds; {log['seed'].nunique()} seeds; decisions: {', '.join(chosen)}")
print("not in this run: " + (", ".join(missing) if missing else "none"))

# %% [markdown]
# ## Version 2: the co-primary comparisons on the held-out family
#
# Each comparison with its effect (positive = as the paper claims; steps as a share of the
# 5,000-step cap unless the metric says otherwise), its 95% interval over seeds x maps and
# the seeds-only interval beside it, the claim's margin and the outcome. C2 is judged by
# the level rule: trained Team Q's success and steps (share of the cap) with their
# intervals, and its improvement on final distance where both conditions sit at the cap.
# One table per test mode: learning on (as the paper tests), learning off (tables frozen,
# actions still drawn by the training's exploration) and, registered in the second referee
# round, frozen-greedy (tables frozen and every action greedy, each robot's ties broken at
# random from its own test stream): learning switched off entirely.

# %% tags=["hide-input"]
def verdict_first(shown):
    """A co-primary table with the verdict as its first column, so that a narrow page shows it,
    and without the test-rounds column, which the caption states."""
    shown = shown.drop(columns=["test rounds"])
    return shown[["verdict", *shown.columns.drop("verdict")]]


table = T.coprimary(held, max_steps, metrics=("steps", "success"))
for mode in T.modes_held(table):
    display(F.table(verdict_first(VF.coprimary_table(table[table["metric"] != "success"], test=mode)),
                    caption=f"test rounds: {mode}", colours=VF.OUTCOME_COLOURS, columns=["verdict"]))

# %% tags=["hide-input"]
F.publish(VF.coprimary_figure(table), "verdict_coprimary", figures_dir)

# %% [markdown]
# The same comparisons on success (the share of rounds that bring the box home), C2 aside:

# %% tags=["hide-input"]
F.table(verdict_first(VF.coprimary_table(table[table["metric"] == "success"])), colours=VF.OUTCOME_COLOURS,
        columns=["verdict"])

# %% [markdown]
# ### Multiplicity and the secondary analyses (registered in the second referee round)
#
# Beside each co-primary verdict, the verdict its Bonferroni-adjusted intervals give (two-sided
# level 1 − 0.05/30, the bootstrap's 0.083% and 99.917% percentiles); the per-comparison
# verdict stays the headline, and a verdict that differs is marked "changes under
# multiplicity". Then the pre-stated secondary analyses: every comparison on success, and on
# steps with the cap cut to 3,000 (a round over 3,000 steps fails; effect as a share of the
# 3,000-step cap).

# %% tags=["hide-input"]
def bracket(low, high):
    """Each row's interval as one cell."""
    return [f"[{lo:+.3f}, {hi:+.3f}]" for lo, hi in zip(low, high)]


adjusted = S.with_multiplicity(held, max_steps)
adjusted = adjusted[adjusted["co_primary"]]
F.table(adjusted.assign(interval=bracket(adjusted["ci_low"], adjusted["ci_high"]),
                        adjusted_interval=bracket(adjusted["adjusted_low"], adjusted["adjusted_high"]))[
    ["label", "reading", "test", "metric", "estimate", "interval", "verdict", "adjusted_interval", "adjusted_verdict",
     "multiplicity"]], caption="the co-primary verdicts and the Bonferroni column (1 − 0.05/30)",
    colours=VF.OUTCOME_COLOURS, columns=["verdict", "adjusted_verdict"])

# %% tags=["hide-input"]
second = S.secondary(held, max_steps)
F.table(second.assign(interval=bracket(second["ci_low"], second["ci_high"]))[
    ["analysis", "label", "reading", "test", "metric", "estimate", "interval", "verdict"]],
    caption="secondary analyses: on success, and on steps with a 3,000-step cap", colours=VF.OUTCOME_COLOURS,
    columns=["verdict"])

# %% [markdown]
# ### The answer, conditional on the reading
#
# Generated from the table above (rules v2, held-out family, τ restarting):

# %% tags=["hide-input"]
# NBVAL_IGNORE_OUTPUT
for line in T.answer(table):
    print(line)

# %% [markdown]
# ### Where the readings part: how much of the joint space the trained tables tried
#
# Team Q's table has 216 joint actions per state. A pair that an update has touched is no
# longer +0.0 (`boxpush.study.mechanism`), so the trained tables say how much of that space
# each reading ever tried, per visited state (mean over the 10 trained teams; the tables
# are the shipped ones, `boxpush.pretrained`). Under R1 and R3 a visited state has tried a
# handful of its joint actions, and the greedy choice is then among untried zeros most of
# the time; R2, whose ε decays as n(s)^(−1/3) instead of 1/n(s), tries several dozen. This is what the exploration
# argument of `docs/decisions.md` predicts; the registered tests of the mechanism
# ("Predictions for the mechanism") go further.

# %% tags=["hide-input"]
import boxpush
from boxpush.study.mechanism import joint_coverage


def team_tables(label):
    """The trained tables of a confirmatory training: shipped at paper scale, else from the store."""
    if scale == "paper":
        return boxpush.pretrained("team", label)
    return multiverse.trained_tables(confirmatory.training_job(label, scale))


cov = pd.concat([joint_coverage(team_tables(d), d) for d in ("R1", "R3", "R2", "R1 remedy", "R3 remedy")])
F.table(cov.drop(columns="seed").groupby("training", sort=False).mean().reset_index(),
        caption="Team Q's trained tables: the joint actions tried per visited state (mean over seeds)")

# %% [markdown]
# ## Results version 1 beside results version 2: every co-primary verdict
#
# Results version 2 (one pymunk Space per world, so that a seed's result never depends on
# the batch it ran in) recomputed every number of this notebook with the same rules, maps
# and seeds. Version 1's co-primary table is kept in `data/results_v1`
# (`boxpush.study.versions`). Registered before the version-2 results (docs/decisions.md,
# "Results version 2: what is expected to move"): version 2 acts like a new draw of the
# seeds; about 0.7 of the 20 verdicts (learning on and off) were expected to move, all three
# candidates C4 with learning off; a shift over 3 s (s: √2 × version 1's seeds-only standard
# error) would refute it. Each comparison under both versions, with its shift in units of s:

# %% tags=["hide-input"]
if scale == "paper":
    both = versions.side_by_side(versions.read_snapshot()["coprimary"], table[table["metric"] != "success"])
    F.table(both[["label", "reading", "test", "estimate v1", "verdict v1", "estimate v2", "verdict v2", "s",
                  "shift in s", "fragile"]], 3, caption="the co-primary verdicts under results version 1 and 2")
    print(f"verdicts that moved: {int(both['fragile'].sum())} of {len(both)}; largest shift "
          f"{both['shift in s'].abs().max():.2f} s; shifts over 3 s: {int((both['shift in s'].abs() > 3).sum())}")
else:
    print("At the quick scale there is no version-1 table to compare with.")

# %% [markdown]
# ## Version 2 on the exploratory families: a dashboard of distinct worlds
#
# Every claim judged by the version-2 rules in every world of version 1's grid on the four
# exploratory families (map family x test protocol x learning x training decision), worlds
# with identical test rounds counted once. Worlds share tables, maps and zero-table units,
# so the counts describe the grid; they are not the frequency of anything. Each
# specification curve sorts the distinct worlds by effect; beneath, which family, protocol,
# learning mode and decision each world has.

# %% tags=["hide-input"]
grid = T.judge_grid(log, max_steps, decisions=multiverse.DECISIONS)
board = T.dashboard(log, max_steps, decisions=multiverse.DECISIONS)
F.table(T.outcome_counts(board), colours=None)

# %% tags=["hide-input"]
for claim in V.CLAIMS:
    if (board["claim"] == claim).any():
        display(F.publish(VF.specification_curve(board, claim), f"spec_curve_{claim.replace(' ', '_')}",
                          figures_dir))

# %% [markdown]
# ## Version 1 beside version 2
#
# How each grid world's verdict moves from version 1's rules to version 2's, on steps: the
# floor rule made every level claim "inconclusive" under version 1; version 2 judges it; the
# maps in the interval move "reproduced" to "size unresolved"; the remedies now face Team Q's
# own training.

# %% tags=["hide-input"]
moves = T.versions_side_by_side(judged, grid)
F.table(moves.pivot_table(index=["claim", "verdict v1"], columns="verdict v2", values="worlds", aggfunc="sum",
                          fill_value=0).reset_index())

# %% [markdown]
# # Version 1's verdict (kept reproducible)
#
# The rules of version 1 (`verdict.Rules`, above) judge each world's trained teams against
# zero tables per seed, with 95% bootstrap intervals over the 10 seeds (maps fixed); they can
# say **inconclusive** at a floor or ceiling or when the interval covers both "no effect" and
# the claimed size. Their headline world was random11, `restart`, learning on, baseline
# decisions.

# %% [markdown]
# ## Version 1's headline: its pre-registered world
#
# random11 maps, τ restarting at τ0 each test round, learning on, baseline decisions. The
# effect is oriented so that positive is better (fewer steps, more success, less distance),
# on 0..1 scales (0.1 of steps = 500 steps).

# %% tags=["hide-input"]
head = W.headline(judged, rules)
MF.headline_table(head, rules)

# %% [markdown]
# ## In how many worlds is each claim reproduced?
#
# Per claim, on the paper's own measure (steps): the count of worlds per outcome, and the
# dimensions whose value alone flips "reproduced" between two worlds that agree in every other
# dimension ("hinges on", with the number of such groups of worlds), and, the same way, the
# dimensions whose value alone changes the verdict at all ("verdict moves with": what a
# claim that is never reproduced still depends on, e.g. partly on one family, inconclusive on
# another). The second column was added after the first paper-scale results: it summarises
# the pre-registered verdicts, it does not change them.

# %% tags=["hide-input"]
robust = W.robustness_table(judged, "steps")
display(F.table(robust[["claim", "paper", *OUTCOMES, "worlds"]]))
display(F.table(robust[["claim", "hinges on", "verdict moves with"]].replace("; ", "\n", regex=True)))

# %% [markdown]
# The same count on the two metrics that do not hit the step cap's floor so easily:

# %% tags=["hide-input"]
for metric in ("success", "distance"):
    print(f"metric: {metric}")
    display(F.table(MF.verdict_counts(judged, metric)))

# %% [markdown]
# Every world's verdict on steps: a row per claim and training decision, a column per map
# family, test protocol and learning mode.

# %% tags=["hide-input"]
F.publish(MF.verdict_grid(judged, "steps", rules), "verdict_worlds", figures_dir)

# %% [markdown]
# ## What the worlds look like: before and after training, per map family
#
# Baseline decisions, headline protocol. fig6 sits at the far end of the families: it
# traps trained and untrained teams alike, which is why a verdict on it alone says little.

# %% tags=["hide-input"]
fam = MF.family_summary(log, rules)
F.publish(MF.family_figure(fam, seeds=log["seed"].unique()), "verdict_families", figures_dir)

# %% tags=["hide-input"]
show = fam.assign(phase=fam["after"].map({False: "before", True: "after"}))
F.table(show[["family", "algo", "phase", "seeds", "steps_frac", "steps_frac_low", "steps_frac_high",
              "success_frac", "success_frac_low", "success_frac_high", "distance_frac"]])

# %% [markdown]
# ## "Many obstacles": success against the number of obstacles
#
# The paper's thesis is that single-agent Q learns in a complicated environment with many
# obstacles and Team Q does not. The `obstacles` family asks how each learner's success
# falls with the number of obstacles, before and after training (baseline, headline protocol).

# %% tags=["hide-input"]
F.publish(MF.obstacle_figure(MF.obstacle_summary(log, rules), seeds=log["seed"].unique()), "verdict_obstacles",
          figures_dir)

# %% [markdown]
# ## The test protocol
#
# The protocol is a hidden decision of any such study. The same families under each
# protocol (learning on), after training minus before, on steps:

# %% tags=["hide-input"]
proto = judged[(judged["decision"] == "baseline") & judged["learn"] & (judged["metric"] == "steps")
               & judged["claim"].isin(["single improves", "team flat"])]
F.table(proto.pivot_table(index=["claim", "family"], columns="protocol", values="verdict", aggfunc="first"),
        colours=MF.OUTCOME_COLOURS, columns=sorted(set(proto["protocol"])))

# %% [markdown]
# ## The paper's remedies for Team Q (Sec. V)
#
# "Increase the probability of random actions" (GLIE power halved) and "increase the
# training numbers" (3x the rounds): does either make Team Q improve, by at least 0.1 of the
# scale, in any world? (Decisions not in this run are not shown.)

# %% tags=["hide-input"]
rem = judged[judged["claim"] == "team improves"]
if len(rem):
    display(F.table(MF.verdict_counts(rem, "steps", by=("decision",))))
    display(F.table(rem[(rem["family"] == rules.headline_family) & (rem["protocol"] == rules.headline_protocol)
                        & (rem["learn"] == rules.headline_learn)][["decision", "metric", "estimate", "ci_low",
                                                                   "ci_high", "verdict"]],
                    colours=MF.OUTCOME_COLOURS, columns=["verdict"]))
else:
    print("no remedy decision in this run")

# %% [markdown]
# ## Two claims outside the test multiverse
#
# Fig. 5 (a simple environment; untrained robots, one round each) and the convergence of
# the Q values of state 5 are not claims about test maps. They keep the rules of this
# notebook's first version (`figures.VerdictRules`: reproduced / partly / not reproduced;
# these rules cannot abstain, and were written before their results too).

# %% tags=["hide-input"]
scene = load_map(map_path)
fig5_runs = {algo: train(algo, fig5_seeds, 1, Config(map=scene), trace_state=5) for algo in F.ALGOS}
fig5 = F.fig5_summary(fig5_runs, 5)
fig6 = log[(log["decision"] == "baseline") & (log["family"] == "fig6") & (log["protocol"] == "restart")
           & log["learn"]]
outside = F.verdict_table(fig6, fig5, F.VerdictRules())
outside = outside[outside["claim"].str.contains("simple environment|converge")]
F.table(outside[["claim", "paper", "measured", "rule", "verdict"]])

# %% [markdown]
# ## Is the 11-obstacle map solvable at all?
#
# Neither learner brings the box home on fig6 in most rounds. That could be the learners or
# the map. `boxpush.study.planner` answers it without learning: a breadth-first search in the
# box's configuration space (5-unit grid, 15° turns, 1 unit clear of every obstacle) finds a
# path, and a scripted team of three robots follows it with the same six pushes in the same
# pymunk world.

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
import numpy as np

from boxpush import fig6_map
from boxpush.study import planner

path = planner.plan(fig6_map())
scripted = planner.follow(path, fig6_map())
turns = sorted({int(round(a)) for a in np.degrees(path[:, 2])})
print(f"plan: {len(path)} waypoints, box orientations used (degrees): {turns}")
print(f"scripted team: success {scripted['success']} after {scripted['steps']} steps (limit 5,000)")

# %% [markdown]
# So the map can be solved within the step limit with the six pushes, but only by turning
# the box through gaps 85-155 units wide for a box 80 wide: a reactive policy over the
# 13-bit state has to find that, and fig6 is the hardest map of the families.
#
# ## Summary

# %% tags=["hide-input"]
for _, r in W.robustness_table(judged, "steps").iterrows():
    print(f"{r['claim']}: reproduced in {r['reproduced']} of {r['worlds']} worlds (partly {r['partly']}, "
          f"not reproduced {r['not reproduced']}, "
          f"inconclusive {r['inconclusive']}); headline: "
          + ", ".join(f"{m} {v}" for m, v in head[head["claim"] == r["claim"]][["metric", "verdict"]].values))
if scale != "paper":
    print("This is the quick scale: a test that the code runs, not a verdict on the paper.")
