"""The companion's plotting base: saving and publishing figures, colours and labels, and the
small helpers every figure module uses (`figure_grid`, `percent`, `interval_note`,
`seeds_note`, `mark_cap`, `zoom_limits`, `with_note`, `texts_outside`), and `table`, how
the notebooks show a DataFrame.

Every figure function of the companion (`figures_learning`, `figures_world`,
`figures_results`, `multiverse_figures`, re-exported by `boxpush.figures`) is pure: it takes
result DataFrames or arrays and returns a `matplotlib.figure.Figure` built with the object
API (never pyplot, so no global state). `save_figure` writes a figure to
``FOLDER/NAME.png`` and ``.pdf`` atomically, the PDF without a creation date so that the
same figure gives the same bytes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..judge.stats import CONFIDENCE, N_RESAMPLES
from ..learners.registry import get_learner, is_learner, learner_names

ALGOS = ("single", "team")
"""The paper's two learners, the ones its figures compare."""


class _PerLearner(dict):
    """A mapping algo -> value that also answers for any registered learner (via `fallback`)."""

    def __init__(self, known: dict, fallback):
        super().__init__(known)
        self.fallback = fallback

    def __missing__(self, algo: str):
        return self.fallback(algo)

    def __contains__(self, algo) -> bool:  # pandas' rename(columns=ALGO_LABELS) asks this first
        return super().__contains__(algo) or (isinstance(algo, str) and is_learner(algo))


_PALETTE = ("#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
ALGO_LABELS = _PerLearner({}, lambda a: getattr(get_learner(a), "label", "") or a)
"""Each learner's own `label` (the learner's class attribute: the one place a label is kept)."""
_LATER = {"distributed": _PALETTE[0], "hysteretic": _PALETTE[1], "lenient": _PALETTE[2], "sqkf": _PALETTE[3]}
"""The later learners' colours, fixed (a new learner's name must not shift them)."""
ALGO_COLOURS = _PerLearner({"single": "#1f77b4", "team": "#d62728", **_LATER},
                           lambda a: _PALETTE[4 + [n for n in learner_names() if n not in ALGOS and n not in _LATER]
                                              .index(a) % (len(_PALETTE) - 4)])
PHASE_COLOURS = {False: "#7f7f7f", True: "#2ca02c"}  # before / after training
SEED_ALPHA = 0.3  # how faintly each seed is drawn
CAP_STYLE = {"color": "black", "ls": ":", "lw": 1.4}  # the step limit, wherever a figure draws it
SAVE_BBOX = {"bbox_inches": "tight", "pad_inches": 0.05}
"""How every figure is written: cropped to what it draws, so a label never falls off the edge."""


# --------------------------------------------------------------------------- saving


def save_figure(fig, name: str, folder="figures", *, dpi: int = 150) -> tuple[Path, Path]:
    """Write `fig` to ``folder/name.png`` and ``folder/name.pdf``, each atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    name : str
        File name without extension.
    folder : str or Path
        Target folder, created if missing (relative paths are relative to the working
        directory: the notebooks run in ``notebooks/``).
    dpi : int
        Resolution of the PNG.

    Returns
    -------
    (Path, Path)
        The PNG and PDF paths, as given (relative stays relative).

    Notes
    -----
    The PDF carries no creation date (``metadata={"CreationDate": None}``), so the same
    figure with the same matplotlib writes the same bytes.
    """
    from ..io.archives import write_atomically

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    png, pdf = folder / f"{name}.png", folder / f"{name}.pdf"
    write_atomically(png, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi, **SAVE_BBOX))
    write_atomically(pdf, lambda tmp: fig.savefig(tmp, format="pdf", metadata={"CreationDate": None}, **SAVE_BBOX))
    return png, pdf


def alt_text(fig, name: str) -> str:
    """A text alternative for `fig`, from what it says: its suptitle, then each panel's title
    and axis labels ("figure fig6: ...; panel 1: ... (x: ..., y: ...)")."""
    parts = [f"figure {name}"]
    if fig.get_suptitle():
        parts[0] += ": " + " ".join(fig.get_suptitle().split())
    for i, a in enumerate(fig.axes, 1):
        if not a.get_visible() or a.get_label() == "<colorbar>":
            continue
        bits = [" ".join(t.split()) for t in (a.get_title(),) if t]
        axes = [f"{k}: {' '.join(v.split())}" for k, v in (("x", a.get_xlabel()), ("y", a.get_ylabel())) if v]
        if bits or axes:
            parts.append(f"panel {i}: " + " ".join(bits) + (f" ({', '.join(axes)})" if axes else ""))
    return "; ".join(parts)


def publish(fig, name: str, folder="figures", *, dpi: int = 100, alt: str | None = None):
    """Save `fig` with `save_figure` and return it as an embedded PNG image for a notebook.

    A notebook cell ending in ``publish(fig, "fig6", figures_dir)`` shows the figure once
    (as ``image/png``, which ``nbconvert --to html`` and the book embed), whatever the
    matplotlib backend, and with no ``<Figure size ...>`` repr that would differ between runs.
    The image carries `alt` as its text alternative (default: `alt_text`, made from the
    figure's titles and axis labels), which the book writes as the ``alt`` of ``<img>``.
    """
    import io

    from IPython.display import Image

    save_figure(fig, name, folder)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, **SAVE_BBOX)
    return Image(data=buf.getvalue(), format="png", alt=alt or alt_text(fig, name))


def table(df, precision: int = 3, *, digits: dict | None = None, colours: dict | None = None, columns=(),
          caption: str = ""):
    """`df` as the book shows a table: an HTML table without the pandas index (a meaningful
    index becomes columns first), floats rounded to `precision` places, thousands separated,
    missing values as a dash, text escaped (a newline in a cell breaks its line), and each
    value with its interval in one cell, "0.745 [0.729, 0.760]" (columns ``X``, ``X_low``,
    ``X_high``, or ``estimate``, ``ci_low``, ``ci_high``); `colours` maps a cell's text, or
    its first line, to its background in the given `columns`; `digits` gives some columns
    their own number of decimal places.

    Returned as an `IPython.display.HTML` (its plain-text form is fixed, and the table's id is
    a hash of its content), so that re-executing a notebook writes the same output bytes. The
    table carries the class ``boxpush-table``, which the book's CSS (docs/_static) styles.
    """
    import hashlib

    import pandas as pd
    from IPython.display import HTML

    df = pd.DataFrame(df)
    if not (isinstance(df.index, pd.RangeIndex) and df.index.name is None and df.index.start == 0
            and df.index.step == 1):
        df = df.reset_index()
    if isinstance(df.columns, pd.MultiIndex):
        df.columns = [" ".join(str(c) for c in col if str(c)) for col in df.columns]
    df, merged = _with_intervals(df, precision, digits or {})
    uuid = hashlib.sha256(df.to_csv(index=False).encode() + caption.encode()).hexdigest()[:10]
    style = (df.style.set_uuid(uuid).hide(axis="index")
             .format(precision=precision, thousands=",", na_rep="–", escape="html")
             .set_table_attributes('class="boxpush-table"'))
    for c, d in (digits or {}).items():
        if c in df.columns:
            style = style.format(precision=d, thousands=",", na_rep="–", subset=[c])
    numbers = [c for c in df.columns if pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c])]
    if numbers + merged:
        style = style.set_properties(subset=numbers + merged, **{"text-align": "right"})
    prose = [c for c in df.columns if c not in numbers + merged and df[c].astype(str).str.len().max() > 40]
    if prose:  # long text: wide enough to read, the table scrolls if it must
        style = style.set_properties(subset=prose, **{"min-width": "14rem"})
    if caption:
        style = style.set_caption(caption)
    shaded = [c for c in columns if c in df.columns]
    if colours and shaded:
        def shade(v):
            key = str(v).split("\n")[0]
            return f"background-color: {colours[key]}" if key in colours else ""

        style = style.map(shade, subset=shaded)
    return HTML(style.to_html())


def _with_intervals(df, precision: int, digits: dict):
    """`df` with every value column that has its interval beside it (X, X_low, X_high; or
    estimate, ci_low, ci_high) folded into one text column "X [95% interval]", to `digits[X]`
    or `precision` places; and those names."""
    import pandas as pd

    df, merged = df.copy(), []
    for c in list(df.columns):
        places = digits.get(c, precision)

        def num(v, places=places):
            return "–" if pd.isna(v) else f"{float(v):,.{places}f}"

        lo, hi = ("ci_low", "ci_high") if c == "estimate" else (f"{c}_low", f"{c}_high")
        if not (lo in df.columns and hi in df.columns and pd.api.types.is_numeric_dtype(df[c])):
            continue
        name = f"{c} [{CONFIDENCE:.0%} interval]"
        text = [f"{num(v)}\N{NO-BREAK SPACE}[{num(a)},\N{NO-BREAK SPACE}{num(b)}]"
                for v, a, b in zip(df[c], df[lo], df[hi])]
        df.insert(df.columns.get_loc(c), name, text)
        df = df.drop(columns=[c, lo, hi])
        merged.append(name)
    return df, merged


def resolve_parameters(scale: str, figures_dir: str | None) -> tuple[str, str]:
    """The scale and figure folder a notebook runs with, from its ``parameters`` cell.

    ``BOXPUSH_SCALE`` in the environment wins over the cell (and over papermill's injected
    value): nbval cannot inject parameters, so ``BOXPUSH_SCALE=quick pytest --nbval-lax``
    is how the tests run a notebook whose stored copy was executed at paper scale. Figures
    go to ``../figures`` at paper scale and to ``../build/<scale>/figures`` otherwise, so a
    quick run never overwrites the committed paper-scale figures.
    """
    import os

    from ..study.experiments import SCALES

    scale = os.environ.get("BOXPUSH_SCALE", scale)
    if scale not in SCALES:
        raise ValueError(f"scale = {scale!r} is invalid: use 'paper' or 'quick'")
    return scale, figures_dir or ("../figures" if scale == "paper" else f"../build/{scale}/figures")


def figure_grid(nrows=1, ncols=1, *, figsize=(6.4, 4.0), **kw):
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def percent(x: float) -> str:
    """`x` (a fraction) as a percentage that shows 0% or 100% only when `x` is exactly 0 or 1.

    >>> percent(0.998), percent(1.0), percent(0.5), percent(0.0004)
    ('99.8%', '100%', '50%', '0.04%')
    """
    x = float(x)
    if not math.isfinite(x) or x in (0.0, 1.0):
        return f"{x:.0%}"
    for digits in range(4):
        shown = round(100 * x, digits)
        if 0 < shown < 100:
            return f"{x:.{digits}%}"
    return "<0.001%" if x < 0.5 else ">99.999%"


def interval_note(n_seeds: int, what: str = "mean over seeds") -> str:
    """The sentence a figure carries about its intervals, e.g. '95% bootstrap interval of the
    mean over 10 seeds (10,000 resamples)'."""
    return (f"intervals: {CONFIDENCE:.0%} percentile bootstrap of the {what.replace('seeds', f'{n_seeds} seeds')} "
            f"({N_RESAMPLES:,} resamples)")


def seeds_note(seeds) -> str:
    """The seeds a figure shows, by name: 'seeds 0-9' for a run, 'seeds 0, 3, 7' otherwise.

    >>> seeds_note(range(10)), seeds_note([7, 0, 3]), seeds_note([4])
    ('seeds 0-9', 'seeds 0, 3, 7', 'seed 4')
    """
    s = sorted({int(x) for x in seeds})
    if not s:
        return "no seeds"
    if len(s) == 1:
        return f"seed {s[0]}"
    if len(s) > 2 and s == list(range(s[0], s[-1] + 1)):
        return f"seeds {s[0]}-{s[-1]}"
    return "seeds " + ", ".join(map(str, s))


def mark_cap(ax, max_steps: int, axis: str = "x", share: float | None = None):
    """Draw the step limit on `ax` (a dotted line across it at `max_steps`, on the x or y axis),
    labelled for the legend; `share`, when given, is the share of rounds that end there."""
    label = f"step limit {max_steps:,} (round failed)"
    if share is not None:
        label += f": {percent(share)} of rounds"
    draw = ax.axvline if axis == "x" else ax.axhline
    return draw(max_steps, **CAP_STYLE, label=label, gid="step-cap", zorder=6)


def texts_outside(fig, tolerance: float = 1.0) -> list[str]:
    """The texts `fig` draws past its own edge (by more than `tolerance` pixels), after the
    figure's layout: the titles, axis labels, legends, annotations and the tick labels inside
    each axis' view, i.e. what a saved figure without `SAVE_BBOX` would cut."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    texts = list(fig.texts)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label, *ax.texts]
        if ax.get_legend() is not None:
            texts += [*ax.get_legend().get_texts(), ax.get_legend().get_title()]
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            texts += [t for loc, t in zip(axis.get_majorticklocs(), axis.get_majorticklabels()) if lo <= loc <= hi]
    box, cut = fig.bbox, []
    for t in texts:
        if not (t.get_visible() and t.get_text().strip()):
            continue
        e = t.get_window_extent(renderer)
        if min(e.x0 - box.x0, e.y0 - box.y0, box.x1 - e.x1, box.y1 - e.y1) < -tolerance:
            cut.append(t.get_text())
    return cut


def zoom_limits(values, low: float, high: float, *, share: float = 0.25) -> tuple[float, float, str]:
    """Axis limits that zoom onto `values` inside the full range [low, high], and a note.

    The full range is kept when the values spread over more than `share` of it, or when they
    are all equal (nothing to zoom on: the note says so). Otherwise the limits are the values'
    range padded by 10% (at least 0.5% of the full range) and clipped to [low, high]; the note
    then says that the axis is zoomed, so a reader does not mistake a small range for a large one.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    full = high - low
    pad_full = 0.02 * full
    if len(v) == 0:
        return low - pad_full, high + pad_full, ""
    vmin, vmax = float(v.min()), float(v.max())
    if vmax == vmin:
        return low - pad_full, high + pad_full, f"all values = {vmin:,.4g}: nothing to zoom on"
    if vmax - vmin > share * full:
        return low - pad_full, high + pad_full, ""
    pad = max(0.1 * (vmax - vmin), 0.005 * full)
    lo, hi = max(low - pad_full, vmin - pad), min(high + pad_full, vmax + pad)
    return lo, hi, f"zoomed: {lo:,.0f}-{hi:,.0f} of {low:,.0f}-{high:,.0f}" if full >= 100 else \
        f"zoomed: {lo:.3g}-{hi:.3g} of {low:.3g}-{high:.3g}"


def with_note(label: str, note: str) -> str:
    return f"{label}\n({note})" if note else label


