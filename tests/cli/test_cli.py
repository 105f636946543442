"""Tests of the command line (`python -m boxpush`), run as real subprocesses."""

import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

import boxpush.io.files as bf
import boxpush.io.logs as bl
from boxpush import Config, Tables
from boxpush.cli.support import PROGRESS_LINE
from tests.scripts import HANG, assert_one_line_error, message_lines

ROOT = Path(__file__).resolve().parents[2]
ENV = os.environ | {"PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
TINY = ["--algo", "single", "--rounds", "2", "--max-steps", "20"]
KILL_RUN = ["train", "--algo", "single", "--rounds", "60", "--max-steps", "150", "--checkpoint-every", "5",
            "--seed", "3", "--seed", "8"]


def boxpush(*args, cwd) -> subprocess.CompletedProcess:
    """Run ``python -m boxpush ARGS`` in `cwd`, stdin closed, output captured."""
    return subprocess.run([sys.executable, "-m", "boxpush", *args], cwd=cwd, env=ENV, capture_output=True,
                          text=True, stdin=subprocess.DEVNULL, timeout=HANG)


def start(*args, cwd) -> subprocess.Popen:
    """Start ``python -m boxpush ARGS`` with SIGINT at its default (Python turns it into KeyboardInterrupt)."""
    return subprocess.Popen([sys.executable, "-m", "boxpush", *args], cwd=cwd, env=ENV, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def wait_for_checkpoint(folder: Path, proc: subprocess.Popen, rounds: int, timeout: float = HANG) -> int:
    """Poll until the checkpoint in `folder` has at least `rounds` rounds done; returns them."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if (folder / bf.CHECKPOINT_NAME).exists():
            done = bf.load_checkpoint(folder)["rounds_done"]  # atomic replace: never a half-written file
            if done >= rounds:
                return done
        assert proc.poll() is None, "the run ended before it could be stopped"
        time.sleep(0.005)
    raise AssertionError("no checkpoint appeared in time")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Valid tables and maps, and broken versions of them, in one folder."""
    d = tmp_path_factory.mktemp("inputs")
    bf.save_tables(d / "tables.npz", Tables.zeros("single", Config(max_steps=30), k=2))
    data = (d / "tables.npz").read_bytes()
    (d / "cut.npz").write_bytes(data[: len(data) // 2])
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0xFF
    (d / "flipped.npz").write_bytes(bytes(flipped))
    (d / "empty.npz").write_bytes(b"")
    (d / "text.npz").write_text("not tables\n")
    easy = {"name": "easy", "box_xy": [300, 350], "box_angle": 0.0, "goal_xy": [360, 350], "obstacles": []}
    (d / "easy.json").write_text(json.dumps(easy))
    (d / "overlap.json").write_text(json.dumps(easy | {"obstacles": [[600, 300, 40], [630, 300, 40]]}))
    (d / "outside.json").write_text(json.dumps(easy | {"box_xy": [2000, 350]}))
    (d / "empty.json").write_text("")
    (d / "bad_config.json").write_text('{"beta": 3}')
    (d / "unknown_config.json").write_text('{"gamma": 0.5}')
    return d


EV = ["evaluate", "--rounds", "1", "--out", "o"]
RENDER = ["render", "--out", "r.gif"]
BAD_INPUT = {  # case: (arguments, what the one line must mention)
    "unknown flag": (["train", *TINY, "--out", "o", "--bogus"], "--bogus"),
    "unknown command": (["fly"], "fly"),
    "no command": ([], "required"),
    "negative rounds": (["train", "--algo", "single", "--rounds", "-5", "--out", "o"], "--rounds"),
    "zero max steps": (["train", "--algo", "single", "--max-steps", "0", "--out", "o"], "--max-steps"),
    "non-numeric rounds": (["train", "--algo", "single", "--rounds", "many", "--out", "o"], "many"),
    "negative seed": (["train", *TINY, "--seed", "-1", "--out", "o"], "--seed"),
    "repeated seed": (["train", *TINY, "--seed", "1", "--seed", "1", "--out", "o"], "repeat"),
    "unknown algo": (["train", "--algo", "nash", "--out", "o"], "nash"),
    "no algo": (["train", "--rounds", "2", "--out", "o"], "--algo"),
    "resume and force": (["train", *TINY, "--out", "o", "--resume", "--force"], "--force"),
    "missing config": (["train", *TINY, "--out", "o", "--config", "{d}/nope.json"], "{d}/nope.json"),
    "invalid config": (["train", *TINY, "--out", "o", "--config", "{d}/bad_config.json"], "beta"),
    "unknown config field": (["train", *TINY, "--out", "o", "--config", "{d}/unknown_config.json"], "gamma"),
    "missing tables": ([*EV, "--tables", "{d}/nope.npz", "--map", "{d}/easy.json"], "{d}/nope.npz"),
    "empty tables": ([*EV, "--tables", "{d}/empty.npz", "--map", "{d}/easy.json"], "{d}/empty.npz"),
    "cut tables": ([*EV, "--tables", "{d}/cut.npz", "--map", "{d}/easy.json"], "{d}/cut.npz"),
    "corrupt tables": ([*EV, "--tables", "{d}/flipped.npz", "--map", "{d}/easy.json"], "{d}/flipped.npz"),
    "text as tables": ([*EV, "--tables", "{d}/text.npz", "--map", "{d}/easy.json"], "{d}/text.npz"),
    "missing map": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/nope.json"], "{d}/nope.json"),
    "empty map": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/empty.json"], "{d}/empty.json"),
    "overlapping obstacles": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/overlap.json"], "overlap"),
    "box outside arena": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/outside.json"], "{d}/outside.json"),
    "zero eval rounds": (["evaluate", "--tables", "{d}/tables.npz", "--map", "{d}/easy.json", "--rounds", "0",
                          "--out", "o"], "--rounds"),
    "render bad map": ([*RENDER, "--tables", "{d}/tables.npz", "--map", "{d}/overlap.json"], "{d}/overlap.json"),
    "render corrupt tables": ([*RENDER, "--tables", "{d}/flipped.npz", "--map", "{d}/easy.json"], "{d}/flipped.npz"),
    "render team out of range": ([*RENDER, "--tables", "{d}/tables.npz", "--map", "{d}/easy.json", "--team", "5"],
                                 "--team 5"),
}


@pytest.fixture(scope="module")
def bad_input_runs(tmp_path_factory, files):
    """Every BAD_INPUT case run once, each in an empty folder of its own, two at a time."""

    def run(case):
        cwd = tmp_path_factory.mktemp("bad")
        return cwd, boxpush(*[a.format(d=files) for a in BAD_INPUT[case][0]], cwd=cwd)

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(zip(BAD_INPUT, pool.map(run, BAD_INPUT)))


@pytest.mark.parametrize("case", list(BAD_INPUT))
def test_bad_input_exits_2_with_one_line_and_writes_nothing(bad_input_runs, files, case):
    """Each kind of bad input exits 2 with one stderr line naming the problem; nothing is written."""
    cwd, result = bad_input_runs[case]
    line = assert_one_line_error(result)
    assert "error" in line and BAD_INPUT[case][1].format(d=files) in line, line
    assert not list(cwd.iterdir())


def test_help_of_every_command(tmp_path):
    """--help works for the program and each command, with status 0."""
    for args in ([], ["train"], ["evaluate"], ["render"], ["sweep"], ["study"], ["verdict"]):
        r = boxpush(*args, "--help", cwd=tmp_path)
        assert r.returncode == 0 and r.stdout.startswith("usage: python -m boxpush") and r.stderr == ""
        assert {(): "train", ("study",): "--scale"}.get(tuple(args), "--out") in r.stdout


def test_help_loads_neither_the_learners_nor_numba():
    """Building the parser and printing every command's help imports no learner, numba, pandas or pymunk."""
    code = ("import sys\nfrom boxpush.cli.app import build_parser\np = build_parser()\n"
            "for c in ('train', 'evaluate', 'render', 'sweep', 'study', 'verdict'):\n"
            "    p._subparsers._group_actions[0].choices[c].format_help()\n"
            "print(sorted(m for m in ('numba', 'pandas', 'pymunk', 'boxpush.learners.base', "
            "'boxpush.learners.single_q') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, timeout=HANG)
    assert r.returncode == 0 and r.stdout.strip() == "[]", (r.stdout, r.stderr)


def test_help_names_every_built_in_learner_and_the_usage_matches_it(tmp_path):
    """train's help names each built-in learner; its usage shows --algo as needed for a new run, not on --resume."""
    from boxpush.learners.registry import learner_names

    r = boxpush("train", "--help", cwd=tmp_path)
    assert all(f"'{name}'" in r.stdout for name in learner_names())
    usage = r.stdout.split("\n\n")[0]
    assert "train --algo ALGO --out DIR" in usage and "train --out DIR --resume" in usage
    one = boxpush("evaluate", "--help", cwd=tmp_path).stdout
    assert "several" not in one and "several" in boxpush("train", "--help", cwd=tmp_path).stdout


def test_train_set_changes_config_fields_and_refuses_clashes(tmp_path):
    """train --set FIELD=VALUE sets Config fields and the learner's parameters (run.json shows them); a clash
    with a flag, a bad field, a bad value of a learner's parameter or another learner's parameter exits 2."""
    lenient = ["--algo", "lenient", *TINY[2:]]
    r = boxpush("train", *lenient, "--set", "tau_min=0.5", "--set", "glie_exponent=1", "--set", "lenient_theta=2",
                "--out", "run", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    config = json.loads((tmp_path / "run" / "run.json").read_text())["config"]
    assert config["tau_min"] == 0.5 and config["glie_exponent"] == 1.0 and config["lenient_theta"] == 2
    for bad, says in ((["--set", "rounds=3"], "clashes with --rounds"), (["--set", "nope=1"], "no field 'nope'"),
                      (["--set", "tau_min=0.1", "--set", "tau_min=0.2"], "given twice"),
                      (["--set", "lenient_theta=2"], "a parameter of learner 'lenient', not of 'single'"),
                      (["--algo", "team_counted", "--set", "team_noisy_noise=0.47"],
                       "a parameter of learner 'team_noisy', not of 'team_counted'"),
                      (["--set", "lenient_theta=-1"], "lenient_theta = -1 is invalid")):
        line = assert_one_line_error(boxpush("train", *TINY, *bad, "--out", "other", cwd=tmp_path))
        assert says in line and not (tmp_path / "other").exists()


def test_train_takes_the_learner_a_config_file_names_and_checks_its_parameters(tmp_path):
    """train --config FILE without --algo trains the learner FILE names (as --help says), and refuses in one
    line a parameter of another learner in FILE, naming the learner whose parameter it is."""
    (tmp_path / "team.json").write_text('{"algorithm": "team", "max_steps": 20}')
    (tmp_path / "counted.json").write_text('{"algorithm": "team_counted", "team_noisy_noise": 0.47}')
    r = boxpush("train", "--config", "team.json", "--rounds", "2", "--out", "run", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "run" / "run.json").read_text())["algo"] == "team"
    line = assert_one_line_error(boxpush("train", "--config", "counted.json", "--rounds", "2", "--out", "other",
                                         cwd=tmp_path))
    assert "a parameter of learner 'team_noisy', not of 'team_counted'" in line and not (tmp_path / "other").exists()


def test_evaluate_tests_zero_tables_of_a_learner(tmp_path, files):
    """evaluate --zero-tables ALGO tests untrained robots; giving both or neither of --tables/--zero-tables exits 2."""
    r = boxpush("evaluate", "--zero-tables", "team", "--map", str(files / "easy.json"), "--rounds", "2",
                "--max-steps", "30", "--out", "zero", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    run = json.loads((tmp_path / "zero" / "run.json").read_text())
    assert run["algo"] == "team" and run["tables"] == "zero team tables" and run["config"]["max_steps"] == 30
    for both, says in (([], "one of the arguments --tables --zero-tables is required"),
                       (["--tables", str(files / "tables.npz"), "--zero-tables", "single"], "not allowed with")):
        line = assert_one_line_error(boxpush("evaluate", *both, "--map", "fig6", "--rounds", "1", "--out", "o",
                                             cwd=tmp_path))
        assert says in line and not (tmp_path / "o").exists()
    line = assert_one_line_error(boxpush("sweep", "--rounds", "1", cwd=tmp_path))  # sweep needs its seeds
    assert "the following arguments are required: --seed" in line


def test_train_writes_tables_log_and_run_json_quietly(tmp_path):
    """train writes tables.npz, log.csv and run.json (config, seeds, version, command line); piped, progress lines."""
    r = boxpush("train", *TINY, "--seed", "4", "--seed", "6", "--out", "run", cwd=tmp_path)
    lines = r.stderr.splitlines()
    assert r.returncode == 0 and lines and all(PROGRESS_LINE.match(line) for line in lines), r.stderr
    out = tmp_path / "run"
    assert sorted(p.name for p in out.iterdir()) == ["log.csv", "log.csv.json", "run.json", "tables.npz"]
    tables = bf.load_tables(out / "tables.npz")
    assert tables.seeds == (4, 6) and tables.config.max_steps == 20
    log = bl.load_log(out / "log.csv")
    assert len(log) == 4 and bl.read_log_metadata(out / "log.csv")["seeds"] == [4, 6]
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "finished" and run["seeds"] == [4, 6] and run["boxpush_version"]
    assert run["config"]["max_steps"] == 20 and "--seed 6" in run["command_line"]


def test_occupied_output_folder_is_refused_unless_force(tmp_path):
    """A second train into the same folder exits 2 and changes nothing; --force replaces the run."""
    assert boxpush("train", *TINY, "--seed", "1", "--out", "run", cwd=tmp_path).returncode == 0
    out = tmp_path / "run"
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    line = assert_one_line_error(boxpush("train", *TINY, "--seed", "2", "--out", "run", cwd=tmp_path))
    assert "already holds a run" in line and "--force" in line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert boxpush("train", *TINY, "--seed", "2", "--out", "run", "--force", cwd=tmp_path).returncode == 0
    assert bf.load_tables(out / "tables.npz").seeds == (2,)
    (tmp_path / "file").write_text("x")
    assert "not a folder" in assert_one_line_error(boxpush("train", *TINY, "--out", "file", cwd=tmp_path))


def test_evaluate_writes_its_log_and_respects_force(tmp_path, files):
    """evaluate writes evaluation.csv and run.json; again needs --force; a training folder is never its target."""
    args = ["evaluate", "--tables", str(files / "tables.npz"), "--map", str(files / "easy.json"), "--rounds", "2",
            "--max-steps", "40", "--no-learn", "--out", "ev"]
    r = boxpush(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ev = bl.load_log(tmp_path / "ev" / "evaluation.csv")
    assert len(ev) == 4 and list(ev.columns[:3]) == ["team", "seed", "round"] and ev.steps.max() <= 40
    run = json.loads((tmp_path / "ev" / "run.json").read_text())
    assert run["command"] == "evaluate" and run["learn"] is False
    assert_one_line_error(boxpush(*args, cwd=tmp_path))
    assert boxpush(*args, "--force", cwd=tmp_path).returncode == 0
    assert boxpush("train", *TINY, "--out", "tr", cwd=tmp_path).returncode == 0
    kept = (tmp_path / "tr" / "tables.npz").read_bytes()
    line = assert_one_line_error(boxpush(*args[:-1], "tr", "--force", cwd=tmp_path))
    assert "training run" in line and (tmp_path / "tr" / "tables.npz").read_bytes() == kept


@pytest.mark.skipif(importlib.util.find_spec("boxpush.figures.rendering") is None,
                    reason="boxpush.figures.rendering not there yet")
def test_render_writes_a_gif_and_respects_force(tmp_path, files):
    """render writes an animated GIF via rendering.render_round; an existing file is kept without --force."""
    args = ["render", "--tables", str(files / "tables.npz"), "--map", str(files / "easy.json"), "--max-steps", "6",
            "--every", "3", "--out", "r.gif"]
    r = boxpush(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "r.gif").read_bytes()[:4] == b"GIF8"
    before = (tmp_path / "r.gif").read_bytes()
    assert "exists" in assert_one_line_error(boxpush(*args, cwd=tmp_path))
    assert (tmp_path / "r.gif").read_bytes() == before


def test_sigkill_then_resume_ends_bit_identical_to_an_unbroken_run(tmp_path):
    """A run killed with SIGKILL after a checkpoint, resumed, ends with the same tables and log bytes."""
    unbroken = start(*KILL_RUN, "--out", "full", cwd=tmp_path)  # meanwhile, on the other core
    proc = start(*KILL_RUN, "--out", "cut", cwd=tmp_path)
    try:
        done = wait_for_checkpoint(tmp_path / "cut", proc, 10)
        assert proc.poll() is None
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.kill()
        proc.communicate()
    assert proc.returncode == -signal.SIGKILL and done < 60
    assert not (tmp_path / "cut" / "tables.npz").exists()
    resumed = boxpush(*KILL_RUN, "--out", "cut", "--resume", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    _, err = unbroken.communicate(timeout=HANG)
    assert unbroken.returncode == 0, err
    for name in ("tables.npz", "log.csv"):
        assert (tmp_path / "cut" / name).read_bytes() == (tmp_path / "full" / name).read_bytes(), name
    history = json.loads((tmp_path / "cut" / "run.json").read_text())["history"]
    assert len(history) == 2 and history[1]["from_round"] >= 10
    assert not (tmp_path / "cut" / bf.CHECKPOINT_NAME).exists() and not list((tmp_path / "cut").glob(".*"))


def test_resume_refuses_other_arguments(tmp_path):
    """--resume with other flags or config than the checkpoint's, or a damaged checkpoint, exits 2 with one line."""
    tr = __import__("boxpush").Trainer("single", [3, 8], 60, Config(max_steps=150, sync_rounds=5))
    (tmp_path / "cut").mkdir()
    bf.save_checkpoint(tmp_path / "cut", tr)
    before = (tmp_path / "cut" / bf.CHECKPOINT_NAME).read_bytes()
    changed = [a if a != "60" else "50" for a in KILL_RUN]
    line = assert_one_line_error(boxpush(*changed, "--out", "cut", "--resume", cwd=tmp_path))
    assert "--rounds" in line and "60" in line
    (tmp_path / "c.json").write_text('{"c_d": 0.25}')
    line = assert_one_line_error(boxpush(*KILL_RUN, "--config", "c.json", "--out", "cut", "--resume", cwd=tmp_path))
    assert "c_d" in line
    assert (tmp_path / "cut" / bf.CHECKPOINT_NAME).read_bytes() == before
    (tmp_path / "cut" / bf.CHECKPOINT_NAME).write_bytes(before[: len(before) // 2])
    line = assert_one_line_error(boxpush("train", "--out", "cut", "--resume", cwd=tmp_path))
    assert str(Path("cut") / bf.CHECKPOINT_NAME) in line


def test_resume_with_a_field_added_after_the_run_compares_it_at_its_default(tmp_path):
    """--resume --set of a field the run's record leaves out (added after results version 1, at its
    default there) is refused in one line naming it and the run's value when it differs, and resumes at
    that default."""
    tr = __import__("boxpush").Trainer("single", [3], 4, Config(max_steps=20, sync_rounds=2))
    (tmp_path / "cut").mkdir()
    bf.save_checkpoint(tmp_path / "cut", tr)
    assert "reward_offset" not in bf.load_checkpoint(tmp_path / "cut")["trainer"]["config"].to_dict()
    args = ["train", "--algo", "single", "--rounds", "4", "--max-steps", "20", "--checkpoint-every", "2",
            "--seed", "3", "--out", "cut", "--resume"]
    line = assert_one_line_error(boxpush(*args, "--set", "reward_offset=0.5", cwd=tmp_path))
    assert "cannot resume: --set differs in reward_offset (the run has 0.0)" in line
    resumed = boxpush(*args, "--set", "reward_offset=0", cwd=tmp_path)
    assert resumed.returncode == 0 and (tmp_path / "cut" / "tables.npz").exists(), resumed.stderr


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_stop_signal_keeps_a_checkpoint_and_exits_cleanly(tmp_path, sig, status):
    """SIGINT (Ctrl-C) or SIGTERM exits 130 / 143 with one line and leaves a loadable checkpoint."""
    args = ["train", "--algo", "team", "--rounds", "500", "--max-steps", "100", "--checkpoint-every", "2",
            "--seed", "5", "--out", "run"]
    proc = start(*args, cwd=tmp_path)
    try:
        wait_for_checkpoint(tmp_path / "run", proc, 2)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=HANG)
    finally:
        proc.kill()
    assert proc.returncode == status, err
    assert len(message_lines(err)) == 1 and "Traceback" not in err and "--resume" in err, err
    state = bf.load_checkpoint(tmp_path / "run")
    assert 2 <= state["rounds_done"] < 500 and f"round {state['rounds_done']} " in err
    assert not (tmp_path / "run" / "tables.npz").exists()
    assert json.loads((tmp_path / "run" / "run.json").read_text())["status"] == "running"


def test_sweep_runs_a_grid_prints_a_summary_and_reuses_the_cache(tmp_path):
    """`sweep` runs each (algo, value, seed batch) job once, prints one row per grid point, and
    replaces what --out holds only with --force."""
    args = ["sweep", "--algo", "single", "--seed", "0", "1", "--rounds", "2", "--max-steps", "60",
            "--set", "tau_min=0.01,0.2", "--seeds-per-job", "2", "--workers", "1", "--cache", str(tmp_path / "c"),
            "--out", str(tmp_path / "o")]
    first = boxpush(*args, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "0.01" in first.stdout and "0.20" in first.stdout
    assert re.findall(r"^\[[12]/2\] +\d+s (\w+) ", first.stderr, re.M) == ["ran", "ran"]  # piped: a line per job
    refused = boxpush(*args, cwd=tmp_path)  # --out holds train.csv now: not overwritten without --force
    assert refused.returncode == 2 and "--force" in refused.stderr
    again = boxpush(*args, "--force", cwd=tmp_path)
    assert again.returncode == 0 and "2 jobs: 2 cached, 0 to run" in again.stderr
    assert (tmp_path / "o" / "train.csv").exists()


@pytest.mark.parametrize("bad", [["--set", "nope=1"], ["--set", "tau_min=-1"], ["--set", "tau_min"],
                                 ["--algo", "team_counted", "--set", "team_noisy_noise=0.47"]])
def test_sweep_refuses_a_bad_grid_in_one_line(tmp_path, bad):
    """An unknown field, an invalid value, a malformed --set or a parameter its learner does not read (before
    any job runs) exits 2 with one stderr line."""
    r = boxpush("sweep", "--seed", "0", "--rounds", "1", "--cache", "c", *bad, cwd=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "c").exists()


def test_every_option_of_every_command_has_help():
    """`--help` of each command explains every option it lists (none without a help text)."""
    from boxpush.cli.app import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, type(parser._subparsers._group_actions[0]))]
    for name, command in sub.choices.items():
        for action in command._actions:
            assert action.help, f"{name} {action.option_strings}: no help text"


def test_usage_lines_bracket_exactly_the_optional_flags():
    """Each command's usage shows a flag without brackets exactly when the parser requires it (or one of its group)."""
    from boxpush.cli.app import build_parser

    parser = build_parser()
    for name, command in parser._subparsers._group_actions[0].choices.items():
        usage = " ".join(command.format_usage().split())
        for action in command._actions:
            if not action.option_strings or action.help == "show this help message and exit":
                continue
            flag = action.option_strings[0]
            bracketed = re.search(r"\[" + re.escape(flag) + r"[\s\]]", usage) is not None
            in_group = any(action in g._group_actions and g.required for g in command._mutually_exclusive_groups)
            assert bracketed != (action.required or in_group) or name == "train", (name, flag, usage)
            assert "(required)" not in action.help or action.required, (name, flag)


@pytest.mark.parametrize("command", ["train", "evaluate", "render", "sweep"])
def test_one_seed_grammar_in_every_command(command):
    """`--seed 0 1 --seed 2` parses the same way in every command (list form and repeated form)."""
    from boxpush.cli.app import build_parser

    required = {"train": ["--out", "o"], "evaluate": ["--tables", "t", "--map", "m", "--rounds", "1", "--out", "o"],
                "render": ["--tables", "t", "--map", "m", "--out", "r.gif"], "sweep": ["--rounds", "1"]}[command]
    args = build_parser().parse_args([command, *required, "--seed", "0", "1", "--seed", "2"])
    assert args.seed == [0, 1, 2]


def test_evaluate_and_render_take_exactly_one_seed(tmp_path, files):
    """evaluate with two seeds exits 2 with one line saying it takes one seed."""
    line = assert_one_line_error(boxpush("evaluate", "--tables", str(files / "tables.npz"), "--map", "fig6",
                                         "--rounds", "1", "--out", "o", "--seed", "1", "2", cwd=tmp_path))
    assert "takes one seed" in line and not list(tmp_path.iterdir())


def test_progress_bars_count_in_the_units_of_the_messages(tmp_path, files, capsys, monkeypatch):
    """On a terminal train counts rounds (not rounds x seeds), evaluate test rounds, render steps."""
    from boxpush.cli.app import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["train", *TINY, "--seed", "0", "1", "2", "--out", "run"]) == 0
    err = capsys.readouterr().err
    assert "train single (3 teams)" in err and "2/2 [" in err and "round" in err and "6/6" not in err
    args = ["--tables", str(files / "tables.npz"), "--map", str(files / "easy.json"), "--max-steps", "30"]
    assert main(["evaluate", *args, "--rounds", "3", "--out", "ev"]) == 0
    err = capsys.readouterr().err
    assert "evaluate (2 team(s) x 3 rounds)" in err and "6/6 [" in err
    assert main(["render", *args, "--out", "r.gif"]) == 0
    out = capsys.readouterr()
    steps = int(out.out.split("-step round")[0].rsplit(" ", 1)[1])
    assert f"{steps}/30 [" in out.err and "step" in out.err


def test_maps_are_given_by_name_on_the_command_line(tmp_path, files):
    """--map fig6 loads the shipped map (no path needed)."""
    r = boxpush("evaluate", "--tables", str(files / "tables.npz"), "--map", "fig6", "--rounds", "1",
                "--max-steps", "5", "--out", "ev", cwd=tmp_path)
    assert r.returncode == 0 and "map 'fig6'" in r.stdout, r.stderr


@pytest.mark.slow
def test_verdict_prints_the_headline_and_counts_and_writes_its_tables(tmp_path):
    """verdict --rules v1 (computing what build/quick/cache lacks) prints headline, counts, hinges; writes both
    CSVs once."""
    args = ["verdict", "--rules", "v1", "--scale", "quick", "--decision", "baseline", "--decision", "3x training"]
    r = boxpush(*args, "--compute", "--out", "v", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "headline world" in r.stdout and "in how many worlds each claim is reproduced, on steps" in r.stdout
    for claim in ("single improves", "team flat", "single better", "team improves"):
        assert f"{claim}: hinges on" in r.stdout
    import pandas as pd

    judged = pd.read_csv(tmp_path / "v" / "verdicts.csv")
    assert set(judged["decision"]) == {"baseline", "3x training"} and set(judged["metric"]) == {
        "steps", "success", "distance"}
    table = pd.read_csv(tmp_path / "v" / "robustness.csv")
    assert (table[["reproduced", "partly", "not reproduced", "inconclusive"]].sum(axis=1) == table["worlds"]).all()
    before = (tmp_path / "v" / "verdicts.csv").read_bytes()
    line = assert_one_line_error(boxpush(*args, "--out", "v", cwd=tmp_path))  # now read from the cache
    assert "already holds verdicts.csv, robustness.csv; use --force" in line
    assert (tmp_path / "v" / "verdicts.csv").read_bytes() == before


@pytest.mark.slow
def test_verdict_v2_prints_the_coprimary_table_and_the_dashboard(tmp_path):
    """verdict (rules v2 by default; computing what build/quick/cache lacks) prints the co-primary
    comparisons with learning on and off and the dashboard of distinct worlds; writes both CSVs."""
    args = ["verdict", "--scale", "quick", "--decision", "baseline", "--decision", "3x training"]
    r = boxpush(*args, "--compute", "--out", "v", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "version-2 rules; confirmatory" in r.stdout and "held-out family" in r.stdout
    assert "test rounds: learning on" in r.stdout and "test rounds: learning off" in r.stdout
    assert "exploratory dashboard" in r.stdout and "distinct worlds" in r.stdout
    import pandas as pd

    table = pd.read_csv(tmp_path / "v" / "coprimary.csv")
    assert set(table["label"]) == {"C1", "C2", "C3", "C4"}
    assert set(table["reading"].fillna("")) == {"", "R1", "R2", "R3"}
    board = pd.read_csv(tmp_path / "v" / "dashboard.csv")
    assert set(board["decision"]) == {"baseline", "3x training"} and (board["worlds"] >= 1).all()


def test_verdict_refuses_an_unknown_or_uncomputed_decision_in_one_line(tmp_path, monkeypatch, capsys):
    """An unknown --decision, or one not in the cache without --compute, is one error line and exit 2."""
    line = assert_one_line_error(boxpush("verdict", "--scale", "quick", "--decision", "tau = 7", cwd=tmp_path))
    assert "'tau = 7' is not a decision of the multiverse" in line
    from boxpush.cli import app as cli
    from boxpush.study import multiverse as M

    monkeypatch.setattr(M, "cached_decisions", lambda scale, decisions=None, **kw: ["baseline"])
    assert cli.main(["verdict", "--scale", "quick", "--decision", "baseline", "--decision", "l = 30"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "'l = 30' not computed at quick scale" in err[0] and "--compute" in err[0]
    monkeypatch.setattr(M, "cached_decisions", lambda scale, decisions=None, **kw: [])
    assert cli.main(["verdict", "--scale", "quick"]) == 2
    assert "no decision of the multiverse is computed" in capsys.readouterr().err
