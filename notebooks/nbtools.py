"""Build helpers for the companion notebooks (called by the Makefile; not a notebook).

``python notebooks/nbtools.py execute NOTEBOOK EXECUTED CWD SCALE FIGURES_DIR [NAME=JSON ...]``
    Execute NOTEBOOK with papermill in the folder CWD, with the parameters ``scale`` and
    ``figures_dir`` (and any ``NAME=JSON`` given, e.g. ``decisions='["baseline"]'``), into EXECUTED. The kernel talks to papermill over IPC (local sockets)
    rather than TCP, so ipykernel has no reason to warn that its TCP traffic is unencrypted.

``python notebooks/nbtools.py finalize EXECUTED OUT``
    Turn a notebook executed by papermill into the file that is kept: drop papermill's
    ``injected-parameters`` cell (the parameters are kept in the notebook's metadata, and
    ``BOXPUSH_SCALE`` reproduces them under nbval), and drop run timestamps and durations,
    so that the kept notebook's code cells are exactly those of its ``.py`` twin (jupytext
    pairing then opens it without "more recent" errors); cell ids are numbered, so that a
    rerun changes only what the run changed. Written atomically.

``python notebooks/nbtools.py compare COMMITTED FRESH FIGURES FRESH_FIGURES``
    Exit 1, naming each difference, unless every notebook in the folder FRESH (executed by
    the Makefile's rules from the committed cache) has the same cells and outputs as its
    namesake in COMMITTED, and every figure file in FRESH_FIGURES is byte-identical to the
    one in FIGURES; cell metadata and the notebook's metadata are not compared, and the
    fresh run's figures folder is read as the committed one wherever an output names it.

``python notebooks/nbtools.py index HTML_DIR``
    Write ``HTML_DIR/index.html`` listing the notebooks converted there, by title.
"""

from __future__ import annotations

import html
import os
import sys
import tempfile
import time
from pathlib import Path

import nbformat
from nbconvert.preprocessors import CoalesceStreamsPreprocessor

from boxpush.cli.times import duration, measured
from boxpush.study.schedule import fit_width

TIMING = ("start_time", "end_time", "duration", "input_path", "output_path")
START_TIMEOUT = 1800
"""Seconds a kernel may take to start: a guard against a hang, not a time limit (papermill's
default, 60 s, was reached once by a kernel that never answered; a loaded machine needs more)."""


def execute(notebook: str, executed: str, cwd: str, scale: str, figures_dir: str, *extra: str) -> None:
    """Run `notebook` with papermill into `executed` (kernel over IPC, no progress bar);
    `extra` parameters are ``NAME=JSON`` strings."""
    import json

    import papermill
    from traitlets.config import Config

    params = {"scale": scale, "figures_dir": figures_dir}
    for item in extra:
        name, _, value = item.partition("=")
        params[name] = json.loads(value)
    # jupyter_client interrupts (SIGINT) every kernel it shuts down; one that is handling the
    # shutdown message then logs "KeyboardInterrupt caught in kernel" at ERROR level, a race
    # that says nothing about the notebook. The kernel's own log is therefore kept to CRITICAL:
    # an error in a cell still fails the run (papermill raises it, with the cell's traceback).
    # Each kernel's IPC sockets go in a folder of its own: two kernels started at once in one
    # folder (`make -j2`) could pick the same socket files, and one then never answered.
    record = Path(executed).parent / RECORD
    name = Path(executed).name.removesuffix(".run.ipynb")
    announce(name, cwd, scale, record)
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="boxpush-kernel-") as sockets:
        config = Config({"KernelManager": {"transport": "ipc", "ip": os.path.join(sockets, "kernel")}})
        papermill.execute_notebook(notebook, executed, parameters=params, cwd=cwd, progress_bar=False,
                                   log_output=False, config=config, start_timeout=START_TIMEOUT,
                                   extra_arguments=["--IPKernelApp.log_level=CRITICAL"])
    spent = time.monotonic() - start
    remember(record, f"{scale}/{name}", spent)
    print(f"notebook {name}: done in {duration(round(spent))}", file=sys.stderr, flush=True)


RECORD = "notebook-times.json"
"""Beside the executed notebooks (build/SCALE/tmp): each notebook's last execution time, the ETA of the next."""


def announce(name: str, cwd: str, scale: str, record: Path) -> None:
    """One line on stderr as a notebook starts: which of how many, and how long it should take
    (its last run here; on a first run, an equal share of `make reproduce`'s measured time)."""
    sources = sorted(p.stem for p in Path(cwd).glob("[0-9][0-9]_*.py"))
    place = f" ({sources.index(name) + 1} of {len(sources)})" if name in sources else ""
    last = _records(record).get(f"{scale}/{name}")
    if last is not None:
        eta = f"about {duration(round(last))}, as its last run here"
    elif scale == "paper" and sources:
        t = measured("make reproduce")
        eta = (f"about {duration(round(t['seconds'] / len(sources)))}, a share of make reproduce's "
               f"{duration(t['seconds'])} at load {t['load']}")
    else:
        eta = "its first run here"
    print(fit_width(f"notebook {name}{place}: executing at {scale} scale ({eta})"), file=sys.stderr, flush=True)


def _records(record: Path) -> dict:
    import json

    try:
        return json.loads(record.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def remember(record: Path, key: str, seconds: float) -> None:
    """Keep `seconds` as a notebook's last execution time in `record` under `key` (``SCALE/NAME``)."""
    import json

    times = _records(record) | {key: round(seconds, 1)}
    tmp = record.with_name(f".{record.name}.{os.getpid()}.tmp")  # `make -j` runs notebooks at once
    tmp.write_text(json.dumps(times, indent=1, sort_keys=True), encoding="utf-8")
    os.replace(tmp, record)


def finalize(executed: str, out: str) -> None:
    """Strip the injected-parameters cell and run timings from `executed`, write it to `out`."""
    nb = nbformat.read(executed, as_version=4)
    nb.cells = [c for c in nb.cells if "injected-parameters" not in c.get("metadata", {}).get("tags", [])]
    count = 0
    for i, cell in enumerate(nb.cells):
        cell.metadata.pop("papermill", None)
        cell.metadata.pop("execution", None)
        cell.id = f"cell-{i:02d}"  # jupytext draws random ids; fixed ones keep reruns diff-free
        if cell.cell_type == "code" and cell.get("execution_count") is not None:
            # dropping the injected cell left a gap (In [1] then In [3]): number the kept cells 1, 2, ...
            count += 1
            cell.execution_count = count
            for output in cell.get("outputs", []):
                if "execution_count" in output:
                    output["execution_count"] = count
    pm = nb.metadata.get("papermill", {})
    for key in TIMING:
        pm.pop(key, None)
    pm.pop("environment_variables", None)
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    try:
        nbformat.write(nb, tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def title(notebook: Path) -> str:
    """The first markdown heading of a notebook, else its file name."""
    nb = nbformat.read(notebook, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return notebook.stem


def index(html_dir: str, notebooks_dir: str) -> None:
    """Write html_dir/index.html: one link per converted notebook, titled from its source."""
    out = Path(html_dir)
    items = []
    for page in sorted(out.glob("[0-9][0-9]_*.html")):
        source = Path(notebooks_dir) / f"{page.stem}.ipynb"
        name = title(source) if source.exists() else page.stem
        items.append(f'  <li><a href="{html.escape(page.name)}">{html.escape(name)}</a></li>')
    body = "\n".join(items)
    (out / "index.html").write_text(f"""<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>boxpush: the companion notebooks</title>
<style>body {{ font-family: sans-serif; max-width: 46em; margin: 3em auto; line-height: 1.5; }}</style>
</head>
<body>
<h1>boxpush: a companion to Wang &amp; de Silva, IROS 2006</h1>
<p>Multi-robot box-pushing: single-agent Q vs. Team Q. The executed notebooks, in reading order:</p>
<ol>
{body}
</ol>
</body>
</html>
""", encoding="utf-8")


def _outputs(cell, rename: tuple[str, str]) -> list:
    """A cell's outputs as compared: type, stream name, text and data (every mime type)."""
    old, new = rename
    out = []
    for o in cell.get("outputs", []):
        text = o.get("text", "")
        text = "".join(text) if isinstance(text, list) else text
        data = {k: ("".join(v) if isinstance(v, list) else v) for k, v in o.get("data", {}).items()}
        data = {k: v.replace(old, new) if isinstance(v, str) and k.startswith("text") else v
                for k, v in data.items()}
        out.append((o.get("output_type"), o.get("name"), text.replace(old, new), data,
                    o.get("ename"), o.get("evalue")))
    return out


def compare(committed: str, fresh: str, figures: str, fresh_figures: str) -> list[str]:
    """The differences between the fresh notebooks and figures and the committed ones."""
    rename = (os.path.relpath(fresh_figures, "notebooks"), os.path.relpath(figures, "notebooks"))
    problems = []
    runs = sorted(Path(fresh).glob("[0-9][0-9]_*.ipynb"))
    if not runs:
        return [f"{fresh}: no executed notebook to compare"]
    for run in runs:
        kept = Path(committed) / run.name
        if not kept.exists():
            problems.append(f"{kept}: not committed")
            continue
        # how the kernel cut a cell's printing into stream chunks is timing, not content: merged
        a, b = (CoalesceStreamsPreprocessor().preprocess(nbformat.read(p, as_version=4), {})[0] for p in (kept, run))
        if [c.source for c in a.cells] != [c.source for c in b.cells]:
            problems.append(f"{kept}: its cells differ from its .py source")
            continue
        for i, (x, y) in enumerate(zip(a.cells, b.cells)):
            if _outputs(x, rename) != _outputs(y, rename):
                problems.append(f"{kept}: cell {i} ({x.source.splitlines()[0][:60] if x.source else ''!r}) "
                                "has other outputs than make reproduce gives")
    for new in sorted(Path(fresh_figures).glob("*")):
        old = Path(figures) / new.name
        if not old.exists():
            problems.append(f"{old}: written by the notebooks but not committed")
        elif old.read_bytes() != new.read_bytes():
            problems.append(f"{old}: differs from what make reproduce draws")
    fresh_names = {p.name for p in Path(fresh_figures).glob("*")}
    problems += [f"{old}: committed, but no notebook draws it" for old in sorted(Path(figures).glob("*"))
                 if old.name not in fresh_names]
    return problems


def main(argv: list[str]) -> int:
    if len(argv) >= 6 and argv[0] == "execute" and all("=" in a for a in argv[6:]):
        execute(*argv[1:])
    elif len(argv) == 3 and argv[0] == "finalize":
        finalize(argv[1], argv[2])
    elif len(argv) == 5 and argv[0] == "compare":
        problems = compare(*argv[1:])
        for line in problems:
            print(f"stale: {line}", file=sys.stderr)
        if problems:
            print(f"{len(problems)} committed output(s) differ from what `make reproduce` writes from the committed "
                  "cache: run `make reproduce` and commit notebooks/ and figures/", file=sys.stderr)
            return 1
        print(f"the committed notebooks and figures are those `make reproduce` writes ({argv[1]}, {argv[3]})")
    elif len(argv) == 3 and argv[0] == "index":
        index(argv[1], argv[2])
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
