"""Hostile clusters, signals, concurrent commands and files (issue 26, points 3-6 and 9): every
case ends in one line and a documented exit status, leaves no process behind and loses nothing.

Schedulers are loopback listeners (127.0.0.1, port 0) run and stopped by the test. Waits on
subprocesses have only hang guards (`HANG_GUARD`), never deadlines a slow machine would hit.
"""

import contextlib
import errno
import hashlib
import json
import os
import re
import signal
import socketserver
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

import boxpush.io.archives as archives
import boxpush.io.files as bf
import boxpush.io.logs as bl
from boxpush import Config, Tables
from boxpush.cli.app import main
from tests.scripts import ENV, assert_one_line_error

HANG_GUARD = 900
"""Seconds after which a subprocess is taken to hang (a guard, not a deadline: the cases end in seconds)."""
SMALL = Config(max_steps=30)
LONG_SWEEP = ["sweep", "--algo", "single", "--seed", "0", "--rounds", "3000", "--set", "max_steps=20,5000",
              "--workers", "2"]
"""Two jobs: max_steps 20 ends in about a second, max_steps 5000 takes ~100x longer (stopped before it ends)."""
WITH_CACHE = ("import sys; from pathlib import Path; import boxpush.io.cache as c; "
              "c.DEFAULT_CACHE = Path(sys.argv[1]); "
              "from boxpush.cli.app import main; sys.exit(main(sys.argv[2:]))")
"""``python -c WITH_CACHE DIR ARGS``: the command line with its results cache in DIR/data/cache (the repository's
caches are never touched)."""


def run(*args, cwd, env=None, code: str | None = None) -> subprocess.CompletedProcess:
    """``python -m boxpush ARGS`` (or ``python -c CODE ARGS``) in `cwd`, output captured, hang-guarded."""
    head = ["-c", code] if code else ["-m", "boxpush"]
    return subprocess.run([sys.executable, *head, *args], cwd=cwd, env=env or ENV, capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=HANG_GUARD)


def start(*args, cwd, env=None, code: str | None = None) -> subprocess.Popen:
    head = ["-c", code] if code else ["-m", "boxpush"]
    return subprocess.Popen([sys.executable, *head, *args], cwd=cwd, env=env or ENV, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def until(condition, proc: subprocess.Popen) -> None:
    """Poll `condition` while `proc` runs (hang-guarded); fail if `proc` ends first."""
    guard = time.monotonic() + HANG_GUARD
    while not condition():
        assert proc.poll() is None, f"the command ended (exit {proc.returncode}) before it could be stopped"
        assert time.monotonic() < guard, "hang guard"
        time.sleep(0.05)


def alive(procs) -> list[int]:
    """The pids of `procs` still running (a zombie, dead but not yet reaped, is not)."""
    out = []
    for p in procs:
        with contextlib.suppress(psutil.Error):
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p.pid)
    return out


@contextlib.contextmanager
def stopped_at_the_end(proc: subprocess.Popen):
    """Yield; then kill `proc` and every process it started, whatever the test saw."""
    kids: list = []
    try:
        yield kids
    finally:
        with contextlib.suppress(psutil.Error):
            kids += psutil.Process(proc.pid).children(recursive=True)
        for k in kids:  # first: a worker left running would hold the pipes open
            with contextlib.suppress(psutil.Error):
                k.kill()
        proc.kill()
        proc.communicate()


def stop_lines(err: str) -> list[str]:
    """The lines of stderr that are not progress (piped, `sweep` prints its plan and a line per job, each
    wrapped at 100 columns with indented continuation lines: `schedule.fit_width`)."""
    return [line for line in err.splitlines() if not re.match(r"(\[\d+/\d+\] |\d+ jobs: |done in | )", line)]


class StderrLines:
    """`proc`'s stderr, read line by line as it comes (a thread), so that a test can wait for a
    line the command prints before it acts."""

    def __init__(self, proc: subprocess.Popen):
        self.lines: list[str] = []
        self.thread = threading.Thread(target=self._read, args=(proc.stderr,), daemon=True)
        self.thread.start()

    def _read(self, stream) -> None:
        with contextlib.suppress(ValueError, OSError):  # closed under it by the end's clean-up
            for line in stream:
                self.lines.append(line)

    def has(self, start: str) -> bool:
        return any(line.startswith(start) for line in list(self.lines))

    def text(self) -> str:
        """All of stderr, once the process has closed it (hang-guarded)."""
        self.thread.join(HANG_GUARD)
        assert not self.thread.is_alive(), "hang guard"
        return "".join(self.lines)


def stop(proc: subprocess.Popen, signum: int, workers, stderr: StderrLines | None = None) -> str:
    """Send `signum` to `proc`, wait for it to end (hang-guarded); check that none of its `workers`
    runs on; return its stderr (read by `stderr` when one reads it)."""
    proc.send_signal(signum)
    proc.wait(timeout=HANG_GUARD)  # (its stderr is a few lines: no pipe fills up meanwhile)
    assert alive(workers) == [], "workers left running"
    return stderr.text() if stderr else proc.communicate()[1]


# --------------------------------------------------------------------------- schedulers that are not


class _Listener(socketserver.ThreadingTCPServer):
    daemon_threads = True
    allow_reuse_address = True


@contextlib.contextmanager
def listener(reply: bytes | None):
    """A loopback TCP listener (127.0.0.1, a free port) that accepts every connection and then stays
    silent (`reply` None) or sends `reply` and stays open; yields its tcp:// address, stops at the end."""
    done = threading.Event()

    class Handler(socketserver.BaseRequestHandler):
        def handle(self):
            with contextlib.suppress(OSError):
                if reply is not None:
                    self.request.sendall(reply)
                done.wait()

    server = _Listener(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        done.set()
        server.shutdown()
        server.server_close()
        thread.join()


SCHEDULER_COMMANDS = {
    "sweep": ["sweep", "--algo", "single", "--seed", "0", "--rounds", "1", "--max-steps", "5", "--cache", "c"],
    "study": ["study", "--scale", "quick"],
    "verdict": ["verdict", "--scale", "quick"],  # without --compute too
}
REPLIES = {
    "silent": (None, "no Dask scheduler answered the handshake"),
    # distributed reads a frame count first: 2**40 frames was "out of memory", exit 1
    "huge frame count": (struct.pack("<Q", 2**40) + bytes(64), "not a Dask scheduler"),
    "noise": (b"\xff" * 4096, "not a Dask scheduler"),
}


@pytest.mark.parametrize("command", SCHEDULER_COMMANDS)
@pytest.mark.parametrize("kind", REPLIES)
def test_a_scheduler_that_accepts_and_is_silent_or_answers_garbage_is_one_line(tmp_path, command, kind):
    """A listener that accepts and is silent, or answers garbage: each --scheduler command ends in one line, exit 2."""
    reply, expected = REPLIES[kind]
    # the handshake's time limit (dask's own setting): short for silence, which never answers however
    # fast the machine; the default 30 s for garbage, which answers at once
    limit = "2s" if reply is None else "30s"
    env = ENV | {"DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": limit}
    with listener(reply) as address:
        r = run(*SCHEDULER_COMMANDS[command], "--scheduler", address, cwd=tmp_path, env=env)
    line = assert_one_line_error(r)
    assert f"--scheduler {address}: " in line and expected in line, line
    assert not (tmp_path / "c").exists()


def test_a_wait_on_a_cluster_that_went_away_ends_in_a_cluster_error():
    """Waits on running jobs go in slices: a cluster that stops answering is reported, never waited for."""
    import concurrent.futures as cf

    from boxpush.study.executors import ClusterError, Pool

    never = cf.Future()  # a job whose result never comes
    pool = Pool(executor=None, slots=1, close=lambda interrupted: None, lost=lambda: "tcp://x: went away")
    with pytest.raises(ClusterError, match="went away"):
        pool.wait({never: None})


# --------------------------------------------------------------------------- signals and --out locks


@contextlib.contextmanager
def long_sweep(tmp_path: Path, *extra: str):
    """The two-job `LONG_SWEEP` started, once the command has counted its short job finished (its
    line ``[1/2] ...``, printed after the job is cached and counted; on a busy machine the files
    appear well before): yields (proc, its workers, its `StderrLines`)."""
    cache = tmp_path / "cache"
    proc = start(*LONG_SWEEP, "--cache", str(cache), *extra, cwd=tmp_path)
    stderr = StderrLines(proc)
    with stopped_at_the_end(proc) as workers:
        until(lambda: stderr.has("[1/2] "), proc)
        assert len(list(cache.glob("*.npz"))) >= 2  # the short job: its training log and entry
        workers += psutil.Process(proc.pid).children(recursive=True)
        assert len(alive(workers)) == 2
        yield proc, workers, stderr


def test_sigterm_during_sweep_ends_every_worker_and_says_what_was_kept(tmp_path):
    """SIGTERM during `sweep`: exit 143, one line saying which jobs are kept in the cache, no worker left running."""
    with long_sweep(tmp_path) as (proc, workers, stderr):
        err = stop(proc, signal.SIGTERM, workers, stderr)
        assert proc.returncode == 143, err
        assert stop_lines(err) == [err.splitlines()[-1]] and "Traceback" not in err, err  # after a line per job
        assert f"stopped by SIGTERM: 1 finished job(s) kept in {tmp_path / 'cache'}, 1 not run" in err, err
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 2  # the finished job stays cached


def test_sigkill_of_the_sweeps_main_process_ends_its_workers(tmp_path):
    """SIGKILL of `sweep`'s main process (an OOM kill, a CI timeout: no handler runs) ends its workers too, the
    busy one and the idle one (polled with a hang guard only)."""
    with long_sweep(tmp_path) as (proc, workers, _):
        proc.kill()
        proc.wait(timeout=HANG_GUARD)
        guard = time.monotonic() + HANG_GUARD
        while alive(workers):
            assert time.monotonic() < guard, f"workers {alive(workers)} outlived their parent"
            time.sleep(0.1)


def test_a_second_command_on_a_running_sweeps_out_is_refused_and_sigint_ends_the_first(tmp_path):
    """While `sweep --out o` runs, a second one (even with --force) is refused; Ctrl-C: 130, the kept jobs said."""
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "notes.txt").write_text("mine")
    with long_sweep(tmp_path, "--out", "o") as (proc, workers, stderr):
        for extra in ([], ["--force"]):
            r = run(*LONG_SWEEP, "--cache", "cache2", "--out", "o", *extra, cwd=tmp_path)
            assert "another boxpush process is using this folder" in assert_one_line_error(r)
        assert not (tmp_path / "cache2").exists()  # refused before any work
        assert proc.poll() is None
        err = stop(proc, signal.SIGINT, workers, stderr)
        assert proc.returncode == 130, err
        assert stop_lines(err) == [err.splitlines()[-1]] and "Traceback" not in err, err
        assert "1 finished job(s) kept in" in err and "nothing was written" not in err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["notes.txt"]


def test_sigterm_during_verdict_compute_ends_every_worker_and_says_what_was_kept(tmp_path):
    """SIGTERM during `verdict --compute`: exit 143, one line saying what the cache keeps, no worker left running."""
    env = ENV | {"BOXPUSH_TABLES": str(tmp_path / "tables")}
    args = [str(tmp_path / "data" / "cache"), "verdict", "--scale", "quick", "--compute", "--decision", "baseline",
            "--workers", "2"]
    proc = start(*args, cwd=tmp_path, env=env, code=WITH_CACHE)
    with stopped_at_the_end(proc) as workers:
        until(lambda: len(psutil.Process(proc.pid).children()) >= 2, proc)  # its two workers
        workers += psutil.Process(proc.pid).children(recursive=True)
        err = stop(proc, signal.SIGTERM, workers)
        assert proc.returncode == 143, err
        last = err.strip().splitlines()[-1]  # after the plan line of the progress report
        assert "stopped by SIGTERM: " in last and "finished piece(s) of" in last, err
        assert f"kept in {tmp_path / 'build' / 'quick' / 'cache'}" in last and "not run" in last, err
        assert "Traceback" not in err


HOLD = ("import sys; from pathlib import Path; import boxpush.io.runfolder as r; "
        "lock = r.locked_file if sys.argv[1] == 'file' else r.locked\n"
        "with lock(Path(sys.argv[2])):\n    print('held', flush=True); sys.stdin.read()")
"""``python -c HOLD folder|file PATH``: holds the lock a command on PATH takes until its stdin closes."""


@pytest.fixture
def files(tmp_path):
    bf.save_tables(tmp_path / "tables.npz", Tables.zeros("single", SMALL, k=1))
    return tmp_path


@pytest.mark.parametrize("command", ["sweep", "verdict", "evaluate", "render"])
def test_every_command_with_out_is_refused_while_another_holds_it(files, command, capsys):
    """`sweep`, `verdict`, `evaluate`, `render`: an --out another command holds is refused at once, before any work."""
    d = files
    out = "r.gif" if command == "render" else "o"
    args = {"sweep": ["sweep", "--algo", "single", "--seed", "0", "--rounds", "1", "--max-steps", "5",
                      "--cache", str(d / "cache")],
            "verdict": ["verdict", "--scale", "quick"],
            "evaluate": ["evaluate", "--tables", str(d / "tables.npz"), "--map", "fig6", "--rounds", "1"],
            "render": ["render", "--tables", str(d / "tables.npz"), "--map", "fig6", "--max-steps", "5"]}[command]
    holder = subprocess.Popen([sys.executable, "-c", HOLD, "file" if command == "render" else "folder", str(d / out)],
                              cwd=d, env=ENV, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        r = main([*args, "--out", str(d / out)])
    finally:
        holder.communicate("")
    err = capsys.readouterr().err
    assert r == 2 and len(err.splitlines()) == 1 and f"{d / out}: another boxpush process is using this" in err, err
    assert not (d / "cache").exists() and not (d / "r.gif").exists()
    assert not (d / "o").exists() or not [p for p in (d / "o").iterdir() if p.name != ".boxpush.lock"]


def test_the_lock_holders_message_is_one_line(files, capsys):
    """The refusal names the --out and the process holding it, on one line."""
    holder = subprocess.Popen([sys.executable, "-c", HOLD, "folder", str(files / "o")], cwd=files, env=ENV,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        assert main(["verdict", "--scale", "quick", "--out", str(files / "o")]) == 2
    finally:
        holder.communicate("")
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and f"{files / 'o'}: another boxpush process is using this folder" in err


# --------------------------------------------------------------------------- render


def test_render_refuses_an_out_it_does_not_write(files, capsys):
    """`render --out x.mp4` is refused in one line (it writes GIF only), and nothing is written."""
    for name in ("x.mp4", "x.png", "x"):
        assert main(["render", "--tables", str(files / "tables.npz"), "--map", "fig6", "--max-steps", "5",
                     "--out", str(files / name)]) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and "GIF only" in err and not (files / name).exists(), err


def test_render_refuses_more_frames_than_it_may_hold(files, capsys):
    """`render --every 1 --max-steps 1000000` is refused up front in one line naming the bound (no memory blow-up)."""
    assert main(["render", "--tables", str(files / "tables.npz"), "--map", "fig6", "--every", "1",
                 "--max-steps", "1000000", "--out", str(files / "r.gif")]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "MAX_FRAMES" in err and "every >= 1,003" in err, err
    assert not (files / "r.gif").exists()


def test_render_round_bounds_its_frames(tmp_path):
    """render_round refuses a round that could draw more than MAX_FRAMES frames before it plays a step."""
    from boxpush.figures.rendering import MAX_FRAMES, render_round

    with pytest.raises(ValueError, match="MAX_FRAMES"):
        render_round(Tables.zeros("single", SMALL), None, path=tmp_path / "r.gif", every=1, max_steps=MAX_FRAMES,
                     dpi=10)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- log files


def legacy_log(path: Path, log: pd.DataFrame, **meta_fields) -> bytes:
    """Write `log` as a format-1 log (its metadata a '# {json}' first line); returns the file's bytes."""
    body = bl.log_body(log)
    meta = {"format": "boxpush-log", "format_version": 1, "boxpush_version": "0.1.0", "config": SMALL.to_dict(),
            "seeds": [0], "info": {"note": "x"}, "columns": [[c, log[c].dtype.str] for c in log.columns],
            "rows": len(log), "sha256": hashlib.sha256(body.encode()).hexdigest()} | meta_fields
    path.write_text("# " + json.dumps(meta) + "\n" + body)
    return path.read_bytes()


@pytest.fixture(scope="module")
def log():
    return pd.DataFrame({"seed": [0, 0, 0], "round": [0, 1, 2], "steps": [30, 12, 30],
                         "success": [False, True, False], "return": [-1.5, 2.25, 0.1],
                         "final_distance": [80.0, 1.0, 1e-300]})


def fail_for(monkeypatch, name: str, what: str) -> None:
    """Make `what` fail for the file called `name`, as a full disk or a failing file system would:
    "temporary", creating its temporary file; "rename", renaming it onto its name."""
    if what == "temporary":
        real = archives.tempfile.mkstemp

        def mkstemp(*a, **kw):
            if kw.get("prefix") == f".{name}.":
                raise OSError(errno.ENOSPC, "No space left on device (simulated)")
            return real(*a, **kw)

        monkeypatch.setattr(archives.tempfile, "mkstemp", mkstemp)
    else:
        real_replace = os.replace

        def replace(src, dst, *a, **kw):
            if Path(dst).name == name:
                raise OSError(errno.EIO, "Input/output error (simulated)")
            return real_replace(src, dst, *a, **kw)

        monkeypatch.setattr(archives.os, "replace", replace)


FAILURES = [("log.csv.json", "temporary"), ("log.csv.json", "rename"), ("log.csv", "temporary"), ("log.csv", "rename")]


@pytest.mark.parametrize(("name", "what"), FAILURES)
def test_convert_log_keeps_the_old_file_when_a_write_fails(tmp_path, log, monkeypatch, name, what):
    """convert_log whose sidecar (or CSV) write or rename fails: the old log is intact, reads as before, alone."""
    path = tmp_path / "log.csv"
    old = legacy_log(path, log)
    fail_for(monkeypatch, name, what)
    with pytest.raises(OSError, match="simulated"):
        bl.convert_log(path)
    monkeypatch.undo()
    assert path.read_bytes() == old and sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]
    assert bl.load_log(path).equals(log) and bl.read_log_metadata(path)["seeds"] == [0]
    bl.convert_log(path)  # and it converts once the disk is well
    assert bl.load_log(path).equals(log) and bl.read_log_metadata(path)["info"] == {"note": "x"}
    assert bl.read_log_metadata(path)["format_version"] == bl.LOG_VERSION


@pytest.mark.parametrize(("name", "what"), FAILURES)
def test_save_log_over_a_log_keeps_the_old_pair_when_a_write_fails(tmp_path, log, monkeypatch, name, what):
    """save_log over a log whose sidecar or CSV write or rename fails: the old CSV and sidecar are both intact."""
    path = tmp_path / "log.csv"
    bl.save_log(path, log, config=SMALL, seeds=[0])
    old = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    fail_for(monkeypatch, name, what)
    with pytest.raises(OSError, match="simulated"):
        bl.save_log(path, log.iloc[:1], config=SMALL, seeds=[1])
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == old
    assert bl.load_log(path).equals(log)


def test_a_float16_in_the_sidecar_is_refused_not_rounded(tmp_path, log):
    """A sidecar that names a float16 (or a text) column is refused by name; save_log refuses to write one."""
    path = tmp_path / "log.csv"
    bl.save_log(path, log)
    side = tmp_path / "log.csv.json"
    meta = json.loads(side.read_text())
    for dtype in ("<f2", "<U8", "O"):
        meta["columns"][4][1] = dtype
        side.write_text(json.dumps(meta))
        with pytest.raises(bf.FileFormatError, match="column 'return'"):
            bl.load_log(path)
    with pytest.raises(ValueError, match="float32 or float64"):
        bl.save_log(tmp_path / "half.csv", log.astype({"return": "float16"}))
    assert not (tmp_path / "half.csv").exists()


def test_seeds_that_are_not_integers_are_refused_not_coerced(tmp_path, log):
    """save_log(seeds=[1.5, "7"]) is refused (not saved as [1, 7]); so is a legacy log holding them, on conversion."""
    with pytest.raises(ValueError, match="seed"):
        bl.save_log(tmp_path / "log.csv", log, seeds=[1.5, "7"])
    assert list(tmp_path.iterdir()) == []
    old = legacy_log(tmp_path / "old.csv", log, seeds=[1.5, "7"])
    with pytest.raises(bf.FileFormatError, match="seed"):
        bl.convert_log(tmp_path / "old.csv")
    assert (tmp_path / "old.csv").read_bytes() == old and not (tmp_path / "old.csv.json").exists()


@pytest.mark.parametrize("info", [[1, 2], "x", 3])
def test_an_info_that_is_not_an_object_is_one_clear_error(tmp_path, log, info):
    """A legacy log whose info is not a JSON object: convert_log refuses it by name (no traceback); save_log too."""
    old = legacy_log(tmp_path / "old.csv", log, info=info)
    with pytest.raises(bf.FileFormatError, match="info .* is not a JSON object"):
        bl.convert_log(tmp_path / "old.csv")
    assert (tmp_path / "old.csv").read_bytes() == old
    with pytest.raises(ValueError, match="info"):
        bl.save_log(tmp_path / "new.csv", log, info=info)
    with pytest.raises(ValueError, match="JSON"):
        bl.save_log(tmp_path / "new.csv", log, info={"when": object()})
    assert not (tmp_path / "new.csv").exists()
