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
# # 08 · Decisions: where the paper is silent or inconsistent, and whether it matters
#
# The paper lost its figures and never gives the box dynamics. Every gap had to be filled
# by a decision. This notebook lists them all, with the choice and the reason, and then
# measures, for the decisions that could plausibly change the outcome, whether changing
# them changes the verdict: does single-agent Q still beat Team Q after training, does
# single-agent Q still improve with training, does Team Q still not?

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": 10 seeds x 10,000 rounds; "quick": a smoke test
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
decisions = None  # the multiverse's decisions (None: all of multiverse.DECISIONS)
decisions_path = "../docs/decisions.md"

# %% tags=["hide-input"]
import dataclasses
from pathlib import Path

import pandas as pd
from IPython.display import Markdown, display

from boxpush import Config
from boxpush import figures as F
from boxpush.study import experiments

scale, figures_dir = F.resolve_parameters(scale, figures_dir)

# %% [markdown]
# ## The gaps of the paper
#
# | # | The paper | Choice | Why (details: `docs/decisions.md`) |
# |---|---|---|---|
# | 1 | τ = 0.99 in Sec. II, τ = 0.9 in Sec. V | 0.9 | Sec. V is the parameter list of the experiments |
# | 2 | τ ← 0.999·τ with no floor: exp(Q/τ) overflows, τ underflows after ~744k steps | stable softmax; floor τ ≥ 0.01; τ restarts every round | without the restart single-agent Q freezes in its first round (notebook 01; tested below) |
# | 3 | Fig. 5 panels cited by column in the text, (a)/(b)/(c) by row in the caption | the caption's labels | notebook 04 |
# | 4 | Team Q written greedy, then "GLIE" with no schedule | each robot explores with ε = c/n(s)ᵖ, c = 1, p = 1/n | independent exploration needs Σεⁿ = ∞ to try every joint action (notebook 02; tested below) |
# | 5 | the reward "distributed equally" | every robot gets the whole R | Sec. IV: "the same reward" |
# | 6 | a goal *orientation* | not used | nothing else in the paper uses it |
# | 7 | frame and bit order of the sectors | box frame, sector k from the long axis → bit 5 + k | invariant to moving the scene (notebook 03) |
# | 8 | ψ: obstacle "closest to the net force" | closest in angle; ψ ∈ [0, π] | an angular reading of "closest to a direction" |
# | 9 | unit of α in R_rotation | radians | cos of the turn in one step |
# | 10 | may two robots choose the same action? | yes | robots are points; translating along the long axis needs two at one face |
# | 11 | obstacles "occur and disappear randomly" | 0-11 random obstacles per training round; one fixed 11-obstacle test map | the count range ends at the test map's 11 |
# | 12 | before/after test protocol | 50 test rounds per seed, each from the same tables, robots go on learning | test rounds are then independent samples (tested below: frozen tables) |
# | 13 | notation slips ("T : S×A = Π(S)", learning rate written 0 ≤ ε < 1) | read as T : S×A → Π(S); ε = 0.8 | — |
# | — | the six actions of Fig. 4 | pushes at the short-face centres and at ±l on the long faces | two robots translate and turn both ways (notebook 03) |
# | — | c_f, c_t, l | Coulomb friction c_f·m·g, spin friction c_t·m·g·r, l the off-centre offset | pymunk friction joints; one robot cannot move the box, two can (tested below: c_f, l) |
# | — | robot force, box mass, g, Δt | push 10, m = 7.5, g = 10, one quasi-static push per step | the one-vs-two-robot facts of notebook 03 |
# | — | detection radius, goal tolerance | 150, 40 | the 2010 lab robots sensed 1.5 m; half the box width |
#
# The project's record of these decisions, as it stands in the repository:

# %% tags=["hide-input"]
display(Markdown(Path(decisions_path).read_text(encoding="utf-8")))

# %% [markdown]
# The values the experiments ran with (`Config()`; each field's docstring in
# `boxpush/config.py` says where it comes from):

# %% tags=["hide-input"]
fields = ["tau", "tau_decay", "tau_min", "tau_reset_each_round", "epsilon", "beta", "glie_c", "glie_exponent",
          "c_f", "c_t", "l", "push_force", "box_mass", "gravity", "dt", "detection_radius", "goal_tolerance",
          "max_steps", "rounds", "n_obstacles_train", "obstacle_radius_train", "min_start_goal_distance"]
config = Config()
known = {f.name for f in dataclasses.fields(Config)}
F.table(pd.DataFrame({"field": [f for f in fields if f in known],
                      "value": [str(getattr(config, f)) for f in fields if f in known]}))

# %% [markdown]
# ## The sensitivity study
#
# `experiments.SENSITIVITY` lists the decisions whose effect is measured, each changed alone
# from the baseline, at the paper's scale: 10 seeds, 10,000 training rounds, then 50 test
# rounds per seed on the 11-obstacle map after training (at quick scale 3 seeds, 20
# rounds, 3 test rounds). The baseline is the Figs. 6-7 study of notebooks 05-07 itself.
# A decision that concerns one algorithm is run for that algorithm only; the other comes
# from the baseline. "Frozen test rounds" trains exactly as the baseline does (the same
# seeds, so the same tables) and only tests without learning.

# %% tags=["hide-input"]
plan = pd.DataFrame([{"decision": label, "algorithms": ", ".join(algos),
                      "change": ", ".join(f"{k} = {v!r}" for k, v in overrides.items()) or "none",
                      "test rounds": "learning" if learn else "frozen tables"}
                     for label, (algos, overrides, learn) in experiments.SENSITIVITY.items()])
F.table(plan)

# %% tags=["hide-input"]
sens = experiments.run("sensitivity", scale)
s = experiments.SCALES[scale]
print(f"{len(s['seeds'])} seeds x {s['rounds']:,} training rounds, {s['test_rounds']} test rounds per seed")

# %% [markdown]
# For every decision, the three verdicts by the rules of this study's first version
# (`figures.VerdictRules`, which cannot abstain): single-agent Q better
# than Team Q after training (mean steps of the test rounds, Team Q − single), single-agent
# Q improves with training and Team Q does not (the relative drop in mean steps from the
# first to the last 10% of training rounds). `changes` names the verdicts that differ from
# the baseline's at the same scale.

# %% tags=["hide-input"]
table = F.sensitivity_table(sens, F.VerdictRules())
F.table(table)

# %% tags=["hide-input"]
F.publish(F.sensitivity_figure(sens), "sensitivity", figures_dir)

# %% [markdown]
# ## Does any decision change the verdict? (first version's rules)

# %% tags=["hide-input"]
changed = table[(table["label"] != "baseline") & (table["changes"] != "no")]
if changed.empty:
    print("No decision changes any of the three verdicts at this scale.")
else:
    for _, row in changed.iterrows():
        print(f"{row['label']}: changes {row['changes']}")
if scale == "quick":
    print("(quick scale: 3 seeds x 20 rounds, a smoke test of the code, not evidence)")

# %% [markdown]
# ## The decisions in the multiverse
#
# The sensitivity study above judges improvement on the training rounds (first vs last 10%,
# on random scenes) and the after-training tests on fig6 alone. The pre-registered
# multiverse of notebook 07 asks the same question with the rules that can abstain: the
# decisions that could flip a claim (τ never restarting, GLIE p = 1, the random tie-break,
# l = 30; and the remedies) are trained again and tested, with zero tables as the
# baseline, on every map family under every protocol. Per claim and decision, in how many
# worlds each outcome comes out on steps:

# %% tags=["hide-input"]
from boxpush.figures import multiverse as MF
from boxpush.study import multiverse

chosen = list(multiverse.DECISIONS) if decisions is None else list(decisions)
judged = multiverse.verdicts(multiverse.run_multiverse(scale, decisions=chosen))
display(F.table(MF.verdict_counts(judged, "steps", by=("claim", "decision"))))
print("decisions not in this run: " + (", ".join(d for d in multiverse.DECISIONS if d not in chosen) or "none"))
