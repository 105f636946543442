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
# # 11 · The world the paper was written for: obstacles that come and go
#
# The paper motivates everything by a world it never simulates (Sec. IV): "each robot only
# possesses local sensing capability and the obstacles may occur and disappear randomly in
# the path, so the robots are unable to plan the trajectory in advance. In such an unknown
# dynamic environment with continuous space, any static planning technology will fail." Its
# abstract concludes that single-agent Q "does a better job than the Team Q-learning
# algorithm in a complicated and unknown environment", and its introduction credits learning
# with coping with "unknown dynamic environments" where "a robot team with stationary skills
# alone will be doomed". Every experiment of the paper, and of notebooks 04–10, uses obstacles
# that never move. This notebook builds the dynamic world and asks the paper's questions
# there: **does training help, which learner copes best, and does the paper's comparison
# hold?**
#
# **The process** (`boxpush.engine.dynamic`, registered in `docs/decisions.md`, "The dynamic
# world"). A round starts from a random 11-obstacle map. After each push every obstacle
# disappears with probability λ (`Config.obstacle_turnover`), and a new one appears at once
# where `world.random_map` would draw one, never over the box, a robot, the goal's disc or
# another obstacle: the map keeps the static world's density, and an obstacle lives 1/λ
# pushes on average. The robots sense what is there now; the state code is unchanged.
#
# **The study** (`boxpush.study.dynamic`, declared scale). Single-agent Q; Team Q under the
# readings R1, R2 and R3 of "the GLIE policy" (notebook 07); and the contest's best two tuned
# learners (notebook 09; under results version 1 tuned Team Q and tuned single-agent Q), each
# trained and tested at λ = 0, 1/2,000, 1/500 and 1/100 on the ``dynamic`` family (10 blocked
# and 10 open held-out-like maps from a committed seed of their own), with zero tables at the
# same λ beside them; the static tables tested at every λ and every λ's tables tested in the
# static world (transfer); the confirmatory protocol, learning on in the test rounds. Paper
# scale: 10 seeds × 10,000 training rounds, 5 test rounds per map and seed; beside it a
# reduced sweep of the co-primary learners at finer rates (3 seeds × 2,000 rounds). Intervals
# are 95% over seeds × maps (`judge.stats.crossed_ci`); C1 and C3 are judged by version 2's
# rules and margins unchanged (`verdict_v2.judge_claim`).

# %% tags=["parameters", "hide-input"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper": the study's declared scale; "quick": a smoke test
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise
decisions_path = "../docs/decisions.md"

# %% tags=["hide-input"]
import re
from pathlib import Path

from IPython.display import Markdown, display

from boxpush import figures as F
from boxpush.figures import dynamic as FD
from boxpush.judge import dynamic as J
from boxpush.study import dynamic as D
from boxpush.study.maps import DYNAMIC, test_maps
from boxpush.study.multiverse import trained_tables

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
print(f"scale: {scale}; figures: {figures_dir}")
text = Path(decisions_path).read_text(encoding="utf-8")
registered = re.search(r"## The dynamic world: its process and predictions.*?(?=\n## |\Z)", text, re.S).group(0)
display(Markdown(registered.replace("## The dynamic", "### The dynamic", 1)))

# %% tags=["hide-input"]
log = D.run(scale)
sweep = D.run(scale, "sweep")
max_steps = D.training_job("single", 0.0, scale).config().max_steps
best = tuple(D.tuned(a) for a in D.best_two(scale))
names = D.learners(scale)
normal = J.normalise(log, max_steps)
levels = J.levels_table(log)
order = {a: i for i, a in enumerate(names)}
levels = levels.sort_values(["learner", "trained", "tested"], key=lambda c: c.map(order) if c.name == "learner" else c)
print(f"{len(log):,} test rounds ({log['seed'].nunique()} seeds x {log['map'].nunique()} maps of {DYNAMIC}); "
      f"the contest's best two: {', '.join(best)}; the sweep: {len(sweep):,} rounds")


def with_interval(t, col="success"):
    return [f"{F.percent(v)} [{F.percent(lo)}, {F.percent(hi)}]"
            for v, lo, hi in zip(t[col], t[f"{col}_low"], t[f"{col}_high"])]


# %% [markdown]
# ## 1. A round in which obstacles come and go
#
# Single-agent Q trained at λ = 1/100, one test round on the first map of the family: the
# frames are evenly spaced over the round, and between them obstacles vanish and others
# appear (the renderer draws what the robots sense at each step).

# %% tags=["hide-input"]
job = D.training_job("single", 1 / 100, scale)
F.publish(FD.filmstrip_figure(trained_tables(job), test_maps()[DYNAMIC][0], job.config(),
                              max_steps=min(600, max_steps)), "dynamic_round", figures_dir)

# %% [markdown]
# ## 2. Does training help in a dynamic world?
#
# Trained against zero tables at each λ (solid against dotted), and single-agent Q's C1
# (*Prediction 1*: "size unresolved" or better at every λ ≤ 1/500, positive at 1/100).

# %% tags=["hide-input"]
F.publish(FD.success_figure(levels), "dynamic_success", figures_dir)
same = levels[levels["trained"] == levels["tested"]]
display(F.table(same.assign(rate=same["trained"].map(D.rate_text), success=with_interval(same))[
    ["learner", "rate", "after", "seeds", "maps", "success", "steps"]], caption="success per learner and rate"))
c1 = J.c1_table(normal)
display(F.table(c1.assign(rate=c1["rate"].map(D.rate_text))[["rate", "estimate", "ci_low", "ci_high", "verdict"]],
                caption="C1 per rate (steps, share of the cap; margin 0.4)"))
gains = J.gains_table(normal, names)
display(F.table(gains.assign(rate=gains["rate"].map(D.rate_text)),
                caption="success gain over zero tables (paired by seed)"))

# %% [markdown]
# ## 3. Which learner copes best?
#
# The reduced sweep's finer rates (co-primary learners), and the contest's best two against
# each other at each λ (*Prediction 5*).

# %% tags=["hide-input"]
F.publish(FD.success_figure(J.levels_table(sweep), title="Reduced sweep"), "dynamic_sweep", figures_dir)
pair = J.order_table(normal, *best)
display(F.table(pair.assign(rate=pair["rate"].map(D.rate_text)), caption=f"{best[0]} minus {best[1]}, success"))

# %% [markdown]
# ## 4. Does a table learned in one world transfer to the other?
#
# Static tables tested at λ against λ's own tables, and λ's tables tested in the static world
# against the static tables (*Prediction 4*: within 0.1 for every learner at λ ≤ 1/500).

# %% tags=["hide-input"]
transfer = J.transfer_table(normal, names)
F.publish(FD.transfer_figure(transfer), "dynamic_transfer", figures_dir)

# %% [markdown]
# ## 5. Does the paper's comparison hold there?
#
# C3 (single-agent Q better than Team Q after training, margin 0.2) per reading and λ, and the
# paper's abstract judged as registered: *refuted* where C3 is "not reproduced", *supported*
# where it is "reproduced" or "size unresolved" (*Prediction 3*).

# %% tags=["hide-input"]
c3 = J.c3_table(normal)
display(F.table(c3.assign(rate=c3["rate"].map(D.rate_text))[
    ["reading", "rate", "estimate", "ci_low", "ci_high", "verdict", "abstract"]], caption="C3 per reading and rate"))

# %% [markdown]
# ## 6. The registered predictions, judged
#
# Each outcome is the registered rule's own word (`boxpush.judge.dynamic`): *supported*,
# *refuted* or *neither*.

# %% tags=["hide-input"]
judged = J.predictions(log, max_steps, best)
display(F.table(judged, caption="the six predictions of docs/decisions.md, 'The dynamic world'"))

# %% [markdown]
# ## Reading
#
# To be written after the paper-scale results: each answer with its numbers, intervals and
# compute. Until then the cell below prints what the numbers at hand say, labelled with
# their scale.

# %% tags=["hide-input"]
said = dict(zip(judged["prediction"], judged["outcome"]))
label = "QUICK-SCALE NUMBERS (a smoke test, not a result)" if scale == "quick" else f"{scale} scale"
print(f"{label}:")
for learner in ("single", "R2", best[0]):
    row = same[(same["learner"] == learner) & same["after"] & (same["trained"] == D.RATES[-1])].iloc[0]
    print(f"  {learner}: trained success at λ = 1/100 {with_interval(row.to_frame().T)[0]}")
print("  predictions: " + "; ".join(f"{k}: {v}" for k, v in said.items()))
