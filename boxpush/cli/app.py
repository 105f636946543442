"""Command line: ``python -m boxpush train | evaluate | render | demo | sweep | study | verdict`` (``--help`` on each).

``train`` writes into its output folder:

* ``tables.npz``: the learned tables (`boxpush.io.files.save_tables`);
* ``log.csv``: one row per round and seed, a plain CSV (``pandas.read_csv`` reads it), and
  ``log.csv.json``, its metadata (`boxpush.io.logs.save_log`; `boxpush.load_log` reads both);
* ``run.json``: config, seeds, package and library versions, the command line(s), status;
* ``checkpoint.npz`` while the run is unfinished (removed when it ends).

Checkpoints. A run is a sequence of chunks of `Config.sync_rounds` rounds; a Trainer can
only stop and go on at chunk boundaries. ``--checkpoint-every K`` therefore sets
``sync_rounds = K`` and a checkpoint is written after every chunk (and one at round 0).
Without the flag K is the config's ``sync_rounds`` (100 by default). K is part of the
config: chunk boundaries rebuild the physics Space, so runs with different K may differ in
the last bits, and a resume must use the K the run started with (it is checked).
Ctrl-C (SIGINT) or SIGTERM stops at once, keeps the last checkpoint (the last completed
chunk) and exits with status 130 (SIGINT) or 143 (SIGTERM); a run killed with SIGKILL
loses at most the chunk in progress. ``train ... --resume`` goes on from the checkpoint and
ends with the same tables and log, bit for bit, as a run never stopped. Flags left out on
``--resume`` are taken from the checkpoint; flags given must agree with it.

Errors in what was asked (a bad flag, a missing, empty or damaged file, an invalid map, an
output folder that already holds a run) print one line on stderr and exit with status 2;
nothing that existed is overwritten unless ``--force``.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

from ..arguments import OneLineParser, count_upto, parse_workers
from ..config import MAX_SEEDS, ConfigError
from ..io.archives import FileFormatError, package_version
from ..io.runfolder import FolderError
from ..learners.registry import is_learner, learner_names
from ..safeio import clip
from .support import (
    CliError,
    InterruptNow,
    parse_rounds,
    parse_seed,
    parse_steps,
    parse_test_count,
    parse_test_rounds,
)
from .times import duration, measured, predicted

TRAIN_HELP = """\
Train one team of robots per seed, all seeds in one batch. Writes DIR/tables.npz,
DIR/log.csv (one row per round and seed; its metadata in DIR/log.csv.json) and
DIR/run.json; DIR/checkpoint.npz exists
while the run is unfinished.

A run goes in chunks of K rounds (--checkpoint-every K sets Config.sync_rounds = K); a
checkpoint is written after every chunk. Ctrl-C or SIGTERM keeps the last checkpoint and
exits (status 130 or 143); 'train --out DIR --resume' goes on from it and ends with the
same tables and log, bit for bit, as a run never stopped. On --resume, flags left out are
taken from the checkpoint and flags given must agree with it."""


MAP_HELP = "a map shipped with boxpush, by name (fig5, fig6), or the path of a JSON map file"
SEEDS_METAVAR = "S"
EVALUATE_ROUNDS = 100
"""evaluate's default --rounds: `boxpush.evaluate`'s (tests/cli/test_cli.py checks they agree)."""
ALGO_HELP = ("the learner: the paper's 'single' (Sec. II) or 'team' (Sec. III), the built-in 'distributed', "
             "'hysteretic', 'lenient' or 'sqkf', the mechanism study's 'single_probed', 'single_shared', "
             "'single_shifted', 'team_counted' or 'team_noisy' (notebook 10), or a registered plugin's")


def _add_seed(parser: argparse.ArgumentParser, help: str, several: bool = True, required: bool = False) -> None:
    """The one seed grammar of every command: ``--seed S [S ...]``, and ``--seed`` may repeat
    (``--seed 0 1 2`` == ``--seed 0 --seed 1 --seed 2``); commands that use one seed check it."""
    parser.add_argument("--seed", type=parse_seed, nargs="+", action="extend", metavar=SEEDS_METAVAR, required=required,
                        help=help + ("; several: --seed 0 1 2 (or --seed 0 --seed 1 ...)" if several else ""))


def _algo(name: str) -> str:
    """argparse type of --algo: a registered learner's name, looked up when a value is given, so
    that building the parser (and --help) does not import the learners and numba (argparse
    `choices` would: it lists them in every help text it expands)."""
    try:
        known = is_learner(name)
    except ValueError as e:  # the engine refused to load (a bad BOXPUSH_FUSED): say why, not "invalid value"
        raise argparse.ArgumentTypeError(str(e)) from None
    if not known:
        raise argparse.ArgumentTypeError(f"invalid choice: {name!r} (choose from {', '.join(learner_names())})")
    return name


def _command(module: str, name: str):
    """Command `name` of `boxpush.<module>`, imported only when it runs (``--help`` stays fast)."""

    def run(args, argv, where):
        from importlib import import_module

        return getattr(import_module(f"boxpush.{module}"), name)(args, argv, where)

    run.__name__ = run.__qualname__ = name
    return run


def build_parser(prog: str = "python -m boxpush") -> argparse.ArgumentParser:
    """The argument parser of every command."""
    p = OneLineParser(prog=prog, description="Multi-robot box-pushing (Wang & de Silva, IROS 2006): "
                "train single-agent Q or Team Q robots, evaluate them on a fixed map, render a round; 'demo' shows "
                "the shipped trained teams on a held-out map in seconds.")
    p.add_argument("--version", action="version", version=f"boxpush {package_version()}")
    sub = p.add_subparsers(dest="command", metavar="{train,evaluate,render,demo,sweep,study,verdict}", required=True)

    t = sub.add_parser("train", help="train one team per seed; resumable", description=TRAIN_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       usage=f"{prog} train --algo ALGO --out DIR [options]\n"
                             f"       {prog} train --out DIR --resume [options]")
    t.add_argument("--algo", type=_algo, metavar="ALGO", help=ALGO_HELP + "; required for a new "
                   "run (not with --resume, or when --config names one), overrides the config file's algorithm")
    t.add_argument("--rounds", type=parse_rounds, metavar="N", help="training rounds (default: the config's, 10000)")
    t.add_argument("--max-steps", type=parse_steps, metavar="M", help="steps per round at most (default: 5000)")
    _add_seed(t, "seeds, one independent team each (default: one seed, 0)")
    t.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    t.add_argument("--checkpoint-every", type=parse_rounds, metavar="K",
                   help="rounds per chunk and checkpoint: sets Config.sync_rounds = K (default: the config's, 100)")
    t.add_argument("--config", metavar="FILE.json", help="a JSON object of Config fields; flags override it")
    t.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="a Config field and its value (JSON, e.g. tau_min=0.1 or glie_exponent=1); repeatable; "
                   "overrides --config")
    g = t.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="go on from the checkpoint in DIR (or start if DIR is new)")
    g.add_argument("--force", action="store_true", help="replace the run already in DIR")
    t.set_defaults(func=_command("cli.train", "cmd_train"))

    e = sub.add_parser("evaluate", help="test tables on a fixed map (Figs. 6-7)",
                       description="Run test rounds on a fixed map from the given tables; every round starts "
                       "from them. By default the robots go on learning during each test round, as in the "
                       "paper's Figs. 6-7; --no-learn freezes the tables. Writes DIR/evaluation.csv (one row "
                       "per team and round; its metadata in DIR/evaluation.csv.json) and DIR/run.json.")
    tables = e.add_mutually_exclusive_group(required=True)
    tables.add_argument("--tables", metavar="FILE", help="tables.npz from 'train'")
    tables.add_argument("--zero-tables", metavar="ALGO", type=_algo,
                        help="test untrained robots: zero tables of this learner (the config of --config or the "
                        "defaults) instead of --tables")
    e.add_argument("--map", required=True, metavar="NAME|FILE", help=MAP_HELP)
    e.add_argument("--rounds", type=parse_test_rounds, default=EVALUATE_ROUNDS, metavar="N",
                   help=f"test rounds per team (default {EVALUATE_ROUNDS}, as boxpush.evaluate)")
    e.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    e.add_argument("--max-steps", type=parse_steps, metavar="M", help="steps per round at most (default: the tables')")
    e.add_argument("--config", metavar="FILE.json", help="with --zero-tables: a JSON object of Config fields")
    _add_seed(e, "seed of the test rounds' random streams, one (default 0)", several=False)
    e.add_argument("--no-learn", action="store_true",
                   help="freeze the tables during the test rounds (default: the robots go on learning, as the paper's)")
    e.add_argument("--force", action="store_true", help="replace results already in DIR")
    e.set_defaults(func=_command("cli.runs", "cmd_evaluate"))

    r = sub.add_parser("render", help="draw one round as an animated GIF",
                       description="Play one round on a fixed map with the given tables and save it as a GIF.")
    r.add_argument("--tables", required=True, metavar="FILE", help="tables.npz from 'train'")
    r.add_argument("--map", required=True, metavar="NAME|FILE", help=MAP_HELP)
    r.add_argument("--out", required=True, metavar="FILE.gif", help="the animation to write")
    r.add_argument("--team", type=parse_seed, default=0, metavar="K", help="which team of the tables (default 0)")
    _add_seed(r, "seed of the round's random streams, one (default 0)", several=False)
    r.add_argument("--every", type=parse_steps, default=10, metavar="E", help="draw every E-th step (default 10)")
    r.add_argument("--max-steps", type=parse_steps, metavar="M", help="steps at most (default: the tables')")
    r.add_argument("--no-learn", action="store_true", help="freeze the tables during the round")
    r.add_argument("--force", action="store_true", help="replace FILE.gif if it exists")
    r.set_defaults(func=_command("cli.runs", "cmd_render"))

    d = sub.add_parser("demo", help="trained teams on a held-out map, from the shipped tables (seconds)",
                       description="Test the shipped paper-scale tables (boxpush.pretrained: 10 teams trained "
                       "10,000 rounds each) on one map of the held-out family, which no team saw in training: "
                       "prints the success rate and writes one round as an animated GIF.")
    d.add_argument("--algo", choices=["single", "team"], default="single",
                   help="single-agent Q (default) or Team Q (ε = c/n(s)^(1/3), the reading under which it learns)")
    d.add_argument("--map", type=parse_seed, default=0, metavar="K", help="which held-out map (default 0)")
    d.add_argument("--rounds", type=parse_test_rounds, default=2, metavar="N", help="test rounds per team (default 2)")
    d.add_argument("--out", metavar="FILE.gif", help="the animation (default build/demo/ALGO-heldout-K.gif)")
    d.add_argument("--no-learn", action="store_true", help="freeze the tables during the test rounds")
    d.add_argument("--force", action="store_true", help="replace FILE.gif if it exists")
    d.set_defaults(func=_command("cli.demo", "cmd_demo"))

    w = sub.add_parser("sweep", help="a grid of algorithms x seeds x config values, on all cores or Dask",
                       description="Run every (algorithm, config values, seed batch) job of a grid on a local "
                       "process pool (default: all cores) or a Dask cluster (--scheduler). Results go into the "
                       "results cache (default data/cache), so a rerun skips finished jobs; a failing job is "
                       "retried once and then reported. Prints one summary row per job.")
    w.add_argument("--algo", nargs="+", type=_algo, metavar="ALGO", default=["single", "team"],
                   help="algorithms, each " + ALGO_HELP.removeprefix("the learner: ") + " (default the paper's two, "
                   "single and team)")
    _add_seed(w, "seeds, one independent team each", required=True)
    w.add_argument("--rounds", type=parse_rounds, required=True, metavar="N", help="training rounds per job")
    w.add_argument("--max-steps", type=parse_steps, metavar="M", help="steps per round at most (default 5000)")
    w.add_argument("--set", action="append", default=[], metavar="FIELD=V1,V2",
                   help="a Config field and the values to sweep (JSON values, e.g. tau_min=0.01,0.1); repeatable")
    w.add_argument("--seeds-per-job", type=count_upto(MAX_SEEDS), default=5, metavar="K",
                   help="seeds batched in one job (default 5)")
    w.add_argument("--test-rounds", type=parse_test_count, default=0, metavar="T",
                   help="test rounds per seed on the fig6 map after training (default 0)")
    w.add_argument("--test-before", action="store_true", help="also test untrained robots")
    w.add_argument("--workers", type=parse_workers, metavar="W", help="local processes (default: all cores)")
    w.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead")
    w.add_argument("--cache", metavar="DIR", help="results cache folder (default data/cache)")
    w.add_argument("--out", metavar="DIR", help="also write the combined train.csv and test.csv here")
    w.add_argument("--force", action="store_true", help="replace train.csv and test.csv already in --out DIR")
    w.set_defaults(func=_command("cli.runs", "cmd_sweep"))

    st = sub.add_parser("study", help="compute every experiment of the companion notebooks",
                        description="Compute the companion's experiments (Figs. 6-7, the sensitivity study, "
                        "the n-robot study) into data/cache at a scale; `make reproduce` runs this first.")
    st.add_argument("--scale", choices=["paper", "quick"], default="paper",
                    help="paper: the paper's scale, 10 seeds x 10,000 rounds (nothing to compute on a clone, "
                    f"which ships every result; with the cache emptied {duration(measured('rebuild')['seconds'])} "
                    f"on 2 cores, measured {measured('rebuild')['date']}; the scale-out model predicts "
                    f"{predicted(4)} on 4 Dask workers); quick: a smoke test of every experiment (minutes) "
                    "(default paper)")
    st.add_argument("--workers", type=parse_workers, metavar="W", help="local processes (default: all cores)")
    st.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead")
    st.add_argument("--no-multiverse", action="store_true",
                    help="skip the pre-registered multiverse of map families x test protocols x decisions that "
                    "notebooks 05-08 read (boxpush.study.multiverse; the longest part at paper scale)")
    st.add_argument("--phases", nargs="+", metavar="STUDY", default=None,
                    help="compute only these studies of boxpush.study.companion.STUDIES, in its order "
                    "(a name that is not one is refused, naming them)")
    st.set_defaults(func=_command("cli.runs", "cmd_study"))

    v = sub.add_parser("verdict", help="the pre-registered verdict over the multiverse, from the results cache",
                       description="Judge the paper's claims in every world of the multiverse (map family x "
                       "test protocol x learning on/off x training decision; boxpush.study.multiverse) by the "
                       "pre-registered rules (boxpush.judge), from the test rounds in the results cache. With the "
                       "default "
                       "--rules v2 it prints the co-primary comparisons on the held-out maps (a table per test "
                       "mode: learning on in the test rounds, off, and under results version 2 frozen-greedy; "
                       "claim, reading, effect, 95% interval, verdict) and the exploratory dashboard's counts "
                       "of distinct worlds per outcome; with "
                       "--rules v1, version 1's headline world, in how many worlds each claim is reproduced, "
                       "the counts per decision and what each verdict hinges on. Without --compute it uses the "
                       f"decisions complete in the cache (about {duration(measured('verdict')['seconds'])} on 2 "
                       "cores, a line per stage on stderr).")
    v.add_argument("--scale", choices=["paper", "quick"], default="paper", help="default paper")
    v.add_argument("--rules", choices=["v1", "v2"], default="v2",
                   help="v2 (default): the version-2 rules (docs/decisions.md): the co-primary comparisons on the "
                   "held-out family (boxpush.study.confirmatory) and the exploratory dashboard of distinct worlds, "
                   "intervals over seeds x maps; v1: the first pre-registered rules, kept reproducible")
    v.add_argument("--decision", action="append", metavar="NAME",
                   help="a training decision of the multiverse, e.g. 'l = 30' (repeatable; default: all); the "
                   "baseline, which every decision is compared with, is always included")
    v.add_argument("--metric", choices=["steps", "success", "distance"], default="steps",
                   help="the metric of the robustness table (default steps, the paper's own)")
    v.add_argument("--compute", action="store_true",
                   help="compute the missing trainings and test units first (hours per decision at paper scale)")
    v.add_argument("--workers", type=parse_workers, metavar="W", help="with --compute: local processes (default: all)")
    v.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="with --compute: a Dask scheduler instead")
    v.add_argument("--out", metavar="DIR", help="also write the tables here: v2 coprimary.csv and dashboard.csv; "
                   "v1 verdicts.csv (every world) and robustness.csv")
    v.add_argument("--force", action="store_true", help="replace the CSV files already in --out DIR")
    v.set_defaults(func=_command("cli.verdict", "cmd_verdict"))
    return p


# --------------------------------------------------------------------------- main


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 bad input, 130/143 stopped).

    Every expected failure is one line on stderr, never a traceback.
    """
    where = "python -m boxpush"
    interrupt = InterruptNow(where)
    old_handler = signal.signal(signal.SIGINT, interrupt)  # (the early handler of __init__ ends here)
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        if prog is None:
            name = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else ""
            prog = "python -m boxpush" if name in ("__main__.py", "-c", "-m", "") else name
        where = interrupt.where = prog
        args = build_parser(prog).parse_args(argv)
        where = interrupt.where = f"{prog} {args.command}"
        return args.func(args, argv, where)
    except KeyboardInterrupt:
        print(f"{where}: interrupted; nothing was written", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (`| head -1`): quietly, as Unix tools do
        return 0
    except CliError as e:
        print(f"{where}: error: {clip(e, 2000)}", file=sys.stderr)
        return e.status
    except (ConfigError, FileFormatError, FolderError, OSError, ValueError) as e:
        print(f"{where}: error: {clip(e, 2000)}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"{where}: error: out of memory", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGINT, old_handler)
