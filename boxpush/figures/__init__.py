"""The companion's figures, in one namespace for the notebooks (``from boxpush import figures as F``).

The functions live by concern in `plotting` (saving, colours, helpers), `learning`
(Secs. II-III), `world` (Sec. IV), `fig5` (Fig. 5), `results` (Figs. 6-7, sensitivity, n robots),
`multiverse` and `verdict` (the verdict's two versions), `mechanism` (notebook 10), `contest`
(notebook 09) and `rendering` (frames and GIFs); this module re-exports the first five's, and the statistics
(`boxpush.judge.stats`) and version 1's first tables (`boxpush.judge.verdict`) for the notebooks.
The figures sit on the floor above the studies and the judging (CONTRIBUTING.md, "The
floors"): they import the studies' results and rules, and no study imports them.

Every function that makes a figure is pure: it takes result DataFrames (`experiments.run`,
`train(...).trace`) or arrays and returns a `matplotlib.figure.Figure` built with the object
API (never pyplot, so no global state; a notebook shows the returned figure once).
`save_figure` writes a figure to ``FOLDER/NAME.png`` and ``.pdf`` atomically, the PDF
without a creation date so that the same figure gives the same bytes.

Statistics follow one rule throughout: the unit of replication is the seed (one trained
team), so every interval is a 95% percentile bootstrap over seeds (`scipy.stats.bootstrap`,
10,000 resamples, a fixed generator: the same data give the same interval). Figures draw
each seed faintly and the mean over seeds with its interval.

The worked examples of notebooks 01-03 (a 2-state MDP, the τ schedule, the climbing game,
pushing the box with one, two and three robots) are small library calls, computed by
`boxpush.study.examples` and importable from here too, so that the notebooks only call and plot.

The statistics are `boxpush.judge.stats` and the verdict rules `boxpush.judge.verdict`; their names
(`bootstrap_ci`, `VerdictRules`, `verdict_table`, ...) are re-exported here for the notebooks.
"""

# ruff: noqa: F401
from __future__ import annotations

# The statistics and the verdict rules live in their own modules; their names stay
# importable from here for the notebooks.
from ..judge.stats import (
    CONFIDENCE,
    N_RESAMPLES,
    binned_rounds,
    bootstrap_ci,
    bootstrap_diff_ci,
    density,
    mean_band,
    per_seed,
    relative_drop,
    seed_means,
    summarise,
    training_drop,
)
from ..judge.verdict import (
    OUTCOMES,
    VerdictRules,
    claim_after_training,
    claim_single_improves,
    claim_team_flat,
    combine,
    judge_above,
    judge_below,
    judge_effect,
    sensitivity_table,
    verdict_table,
)
from ..study.examples import CLIMBING, climbing_game, learn_tiny_mdp, push_displacements, tau_history, value_iteration
from .learning import boltzmann_policy, climbing_outcomes, glie_schedules, mdp_convergence, table_growth, tau_schedule
from .plotting import (
    ALGO_COLOURS,
    ALGO_LABELS,
    ALGOS,
    PHASE_COLOURS,
    SEED_ALPHA,
    alt_text,
    figure_grid,
    interval_note,
    mark_cap,
    percent,
    publish,
    resolve_parameters,
    save_figure,
    seeds_note,
    table,
    texts_outside,
    with_note,
    zoom_limits,
)
from .results import (
    FIG6_SCENE,
    compare_conditions,
    fig5,
    fig5_summary,
    learning_curve,
    most_visited_state,
    robots_scaling,
    robots_summary,
    sensitivity_figure,
    settle_ratio,
    steps_before_after,
    trace_q,
    training_scenes,
)
from .world import action_layout, draw_map, push_table, reward_terms, scene_map, state_code
