"""``python -m boxpush train``: train, checkpoint, resume (see `boxpush.cli.app`)."""

from __future__ import annotations

import os
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from ..config import LATER_FIELDS, Config
from ..engine.kernels import SimulationError
from ..io.archives import write_json
from ..io.files import (
    CHECKPOINT_NAME,
    FORMAT_VERSION,
    load_checkpoint,
    load_config,
    package_version,
    save_checkpoint,
    save_tables,
    trainer_arguments,
    trainer_from_checkpoint,
)
from ..io.logs import save_log
from ..io.runfolder import Staging, locked, output_dir
from ..learners.registry import check_config, later_defaults, learner_names
from ..safeio import InputError, check_memory, load_json_file, short
from ..training import Trainer
from .support import (
    LOG_FILE,
    RESULT_FILES,
    RUN_FILE,
    TABLES_FILE,
    CliError,
    StopSignals,
    clear_stale_temporaries,
    config_values,
    one_line,
    out_folder,
    progress_bar,
    report_stop,
    say,
    versions,
)

# --------------------------------------------------------------------------- train


_SET_CLASHES = {"algorithm": "--algo", "rounds": "--rounds", "max_steps": "--max-steps",
                "sync_rounds": "--checkpoint-every"}
"""Config fields that train's --set may not change, and the flag that sets them instead."""


def _settings(items: Sequence[str], base: Config) -> dict:
    """train's --set FIELD=VALUE items as Config changes."""
    settings: dict = {}
    for item in items:
        field, (value,) = config_values(item, base, _SET_CLASHES, several=False)
        if field in settings:
            raise CliError(f"--set {field}: given twice")
        settings[field] = value
    return settings


def _requested(args) -> tuple[str | None, Config]:
    """The algo and config the flags ask for (algo None if neither --algo nor the config file
    names one): the config file, then --set, then the flags."""
    base = load_config(args.config) if args.config else Config()
    base = base.replace(**_settings(args.set, base))
    algo = args.algo
    if algo is None and args.config and "algorithm" in load_json_file(args.config, "JSON config", 1 << 20):
        algo = base.algorithm  # the config file names the learner (read above, so valid)
    changes = {"max_steps": args.max_steps, "rounds": args.rounds, "sync_rounds": args.checkpoint_every,
               "algorithm": algo}
    config = base.replace(**{k: v for k, v in changes.items() if v is not None})
    if algo is not None:
        check_config(config)  # what making the learner would refuse, before anything is written
    return algo, config


def _mismatches(args, t: dict) -> list[str]:
    """How the flags differ from the arguments of the checkpointed run."""
    diffs = []
    given = [("--algo", args.algo, t["algo"]), ("--rounds", args.rounds, t["rounds"]),
             ("--max-steps", args.max_steps, t["config"].max_steps),
             ("--checkpoint-every", args.checkpoint_every, t["config"].sync_rounds),
             ("--seed", tuple(args.seed) if args.seed else None, tuple(t["seeds"]))]
    for flag, asked, had in given:
        if asked is not None and asked != had:
            shown = " ".join(f"{flag} {s}" for s in had) if flag == "--seed" else f"{flag} {had}"
            diffs.append(f"{flag} differs (the run has {shown})")
    if args.config or args.set:
        named, want = _requested(args)  # (an algorithm the config file names is compared; --algo is above)
        want = want.replace(algorithm=named if args.algo is None and named else t["algo"],
                            rounds=args.rounds or t["config"].rounds, max_steps=args.max_steps or t["config"].max_steps,
                            sync_rounds=args.checkpoint_every or t["config"].sync_rounds)
        a, b = _settings_of(want), _settings_of(t["config"])
        fields = [k for k in a.keys() | b.keys() if a.get(k) != b.get(k)]
        fields.sort(key=list(a | b).index)
        if fields:
            given = " and ".join(filter(None, [f"--config {args.config}" if args.config else "",
                                                "--set" if args.set else ""]))
            diffs.append(f"{given} differs in " + ", ".join(f"{k} (the run has {short(b.get(k))})" for k in fields))
    return diffs


def _settings_of(config: Config) -> dict:
    """Every field and learner parameter of `config`, each at its value: `Config.to_dict`
    leaves out a field added after results version 1 (`LATER_FIELDS`) at its default, and a
    later learner parameter not given, so a run made before one existed compares as having it
    at its default, which is what it ran with (``--resume --set reward_offset=0`` agrees with
    it, ``reward_offset=0.5`` differs)."""
    full = {**{f: getattr(config, f) for f in LATER_FIELDS}, **later_defaults(), **config.to_dict()}
    return {k: list(v) if isinstance(v, tuple) else v for k, v in full.items()}


def _run_record(trainer: Trainer, status: str, history: list) -> dict:
    return {"format": "boxpush-run", "format_version": FORMAT_VERSION, "command": "train", "status": status,
            "boxpush_version": package_version(), "command_line": history[-1]["command_line"],
            "algo": trainer.config.algorithm, "seeds": list(trainer.seeds), "rounds": trainer.rounds,
            "rounds_done": trainer.rounds_done, "share_tables": trainer_arguments(trainer)["share_tables"],
            "config": trainer.config.to_dict(),
            "outputs": {"tables": TABLES_FILE, "log": LOG_FILE, "checkpoint": CHECKPOINT_NAME},
            "versions": versions(), "history": history}


def _check_table_memory(algo: str, config: Config, k: int) -> None:
    """Refuse a run whose Q tables alone would not fit in this machine's memory (one line, not the OOM killer)."""
    from ..engine.state import N_STATES
    from ..engine.world import N_ACTIONS

    # single: one table per robot (n, S, 6); team: one shared table over joint actions (1, S, 6^n)
    n = config.n_robots
    per_team = (n * N_STATES * N_ACTIONS if algo == "single" else N_STATES * N_ACTIONS**n) * 8
    try:
        check_memory(k * per_team, f"the Q tables of {k} team(s) of {n} {algo!r} robots")
    except InputError as e:
        raise CliError(f"{e}; use fewer seeds or robots") from None


def _history(folder: Path) -> list:
    """The command-line history of the run record in `folder` ([] if there is none); a damaged
    record is refused, so that --resume never silently drops it."""
    path = folder / RUN_FILE
    if not os.path.lexists(path):
        return []
    try:
        run = load_json_file(path, "run record", 1 << 24)
    except InputError as e:
        raise CliError(f"{e}; cannot resume (move it away to resume without its history)") from None
    history = run.get("history") if isinstance(run, dict) else None
    if not (isinstance(run, dict) and run.get("format") == "boxpush-run" and isinstance(history, list)
            and all(isinstance(h, dict) for h in history)):
        raise CliError(f"{path}: not a valid boxpush run record (no format 'boxpush-run' with a history); "
                       "cannot resume (move it away to resume without its history)")
    return history


def cmd_train(args, argv: Sequence[str], prog: str) -> int:
    """``train``: see the module docstring."""
    out = output_dir(args.out)
    command_line = shlex.join(["python", "-m", "boxpush", *argv])
    algo, config = _requested(args)  # a bad config or flag is refused before the folder is touched
    with locked(out):
        return _train_locked(args, out, algo, config, command_line, prog)


def _train_locked(args, out: Path, algo, config: Config, command_line: str, prog: str) -> int:
    staging = Staging(out)
    found = out_folder(out, args.force, resume=args.resume)
    work = out  # where this run writes: DIR itself, or DIR/.boxpush-new for --force
    if args.resume and (staging.dir / CHECKPOINT_NAME).exists():
        work = staging.dir  # a --force run that was stopped: go on with it
        found = [n for n in RESULT_FILES if (work / n).exists()]
    resuming = args.resume and CHECKPOINT_NAME in found
    if args.resume and not resuming and found:
        if TABLES_FILE in found and LOG_FILE in found:
            print(f"{prog}: {out} holds a finished run; nothing to resume", file=sys.stderr)
            return 0
        raise CliError(f"{out}: holds {', '.join(found)} but no {CHECKPOINT_NAME} to resume from; "
                       "use --force to start over")
    if resuming:
        state = load_checkpoint(work)
        diffs = _mismatches(args, state["trainer"])
        if diffs:
            raise CliError(f"{work / CHECKPOINT_NAME}: cannot resume: {'; '.join(diffs)}; repeat the run's "
                           "arguments, or drop --resume and use --force to start over")
        history = _history(work) + [{"command_line": command_line, "from_round": state["rounds_done"]}]
        trainer = trainer_from_checkpoint(work, state)
    else:
        if algo is None:
            raise CliError(f"--algo is required for a new run (one of {', '.join(learner_names())})")
        _check_table_memory(algo, config, len(args.seed or [0]))
        trainer = Trainer(algo, args.seed or [0], config.rounds, config)
        history = [{"command_line": command_line, "from_round": 0}]
        if found:  # --force (refused above otherwise): build beside the old results
            work = staging.fresh()

    k = len(trainer.seeds)
    # counts rounds (per team, the mean over the k teams trained at once), as "round 200 of 2000" does
    bar = progress_bar(trainer.rounds, "round", f"train {trainer.config.algorithm} ({k} team{'s' * (k > 1)})",
               initial=trainer.rounds_done)
    ended = {"rounds": trainer.rounds_done * k}

    def on_round(n_ended: int) -> None:
        ended["rounds"] += n_ended
        bar.update(ended["rounds"] // k - bar.n)

    saved = {"rounds": trainer.rounds_done, "finished": False}
    start, start_round = time.monotonic(), trainer.rounds_done

    def on_chunk(tr: Trainer) -> None:
        with stops.hold():
            save_checkpoint(work, tr)
            saved["rounds"] = tr.rounds_done
        if not bar.disable:
            log = tr.log
            recent = log[log["round"] >= tr.rounds_done - tr.config.sync_rounds]
            steps = log.loc[log["round"] >= start_round, "steps"].sum()
            bar.set_postfix({"success (last chunk)": f"{recent.success.mean():.2f}",
                             "steps/s": f"{steps / max(time.monotonic() - start, 1e-9):.0f}"})

    try:
        with StopSignals() as stops:
            with stops.hold():  # a stop lands after these, so the checkpoint exists
                if not resuming:
                    save_checkpoint(work, trainer)
                clear_stale_temporaries(work)
                write_json(work / RUN_FILE, _run_record(trainer, "running", history))
            try:
                res = trainer.run(on_round=on_round, on_chunk=on_chunk)
            except SimulationError as e:
                with stops.hold():
                    write_json(work / RUN_FILE, _run_record(trainer, f"failed: {one_line(e)}", history))
                raise CliError(f"{one_line(e)}; checkpoint at round {saved['rounds']} kept in {work}") from None
            with stops.hold():
                save_tables(work / TABLES_FILE, res.tables)
                save_log(work / LOG_FILE, res.log, config=trainer.config, seeds=trainer.seeds)
                write_json(work / RUN_FILE, _run_record(trainer, "finished", history))
                if work != out:  # the new run is complete: now it replaces the old one
                    staging.swap_in([TABLES_FILE, LOG_FILE, LOG_FILE + ".json", RUN_FILE], stale=RESULT_FILES)
                else:
                    (out / CHECKPOINT_NAME).unlink()
                saved["finished"] = True
    except KeyboardInterrupt as e:
        if not saved["finished"]:  # (a stop that came while the results were saved is too late)
            bar.close()
            return report_stop(prog, e, f"checkpoint at round {saved['rounds']} of {trainer.rounds} in {work}; "
                            "continue with --resume")
    finally:
        bar.close()
    say(f"trained {trainer.config.algorithm} for {trainer.rounds} rounds x {k} seed(s): "
        f"{_learning(res.log, trainer.rounds)}; wrote {out / TABLES_FILE}, {out / LOG_FILE}, "
        f"{out / (LOG_FILE + '.json')}, {out / RUN_FILE}")
    return 0


def _learning(log, rounds: int) -> str:
    """The run's success rate, and whether it learned: success and mean steps over the first and
    the last tenth of its rounds (all seeds)."""
    tenth = max(1, rounds // 10)
    first, last = log[log["round"] < tenth], log[log["round"] >= rounds - tenth]
    return (f"success rate {log.success.mean():.3f} (first {tenth} round(s) {first.success.mean():.2f}, "
            f"last {tenth} {last.success.mean():.2f}; mean steps {first.steps.mean():.0f} -> {last.steps.mean():.0f})")
