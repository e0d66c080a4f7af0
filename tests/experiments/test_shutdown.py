"""Stopping a run loses nothing: a signal at any moment (after the last step, twice, under
`timeout`, SIGKILL of the parent) keeps every finished result once, the message starts its own
line, and no worker outlives the run."""

import fcntl
import json
import os
import pty
import random
import select
import signal
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest

from xauv_mj import cli
from xauv_mj.experiments import montecarlo as mc
from xauv_mj.experiments import simulate
from xauv_mj.experiments.logs import EpisodeLog


def _xauv(*argv, **kwargs):
    """``python -m xauv_mj.cli ARGV`` as a child process."""
    return subprocess.Popen([sys.executable, "-m", "xauv_mj.cli", *argv], **kwargs)


def _wait_for(condition, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"no {what} within {timeout:g} s"
        time.sleep(0.05)


def _run(tmp_path, *extra) -> int:
    return cli.main(["run", "nominal", "--plant", "paper", "--out", str(tmp_path), "--no-progress", *extra])


# ------------------------------------------------------------------------------------------------
# One episode in this process.


def test_a_signal_after_the_last_step_keeps_the_whole_log(tmp_path, monkeypatch, capsys):
    original = simulate._finish

    def signalled(*args):  # SIGTERM while the statistics are computed, before the log is saved
        os.kill(os.getpid(), signal.SIGTERM)
        return original(*args)

    monkeypatch.setattr(simulate, "_finish", signalled)
    assert _run(tmp_path, "--duration", "2") == 143
    assert "interrupted (SIGTERM)" in capsys.readouterr().err
    log = EpisodeLog.load(tmp_path / "nominal_seed0_T2s_auto_paper.npz")
    assert log.meta["complete"] is True and log.n_steps == 101  # 2 s at 0.02 s and the start
    assert "AVE" in log.meta["statistics"]


def test_a_second_signal_while_the_partial_log_is_written_keeps_it(tmp_path, monkeypatch, capsys):
    def first(env, k, row):
        if k == 20:
            os.kill(os.getpid(), signal.SIGTERM)

    original_run, original_save = simulate.run_episode, EpisodeLog.save

    def second(log, path):  # the second SIGTERM as the partial log starts to be written
        os.kill(os.getpid(), signal.SIGTERM)
        return original_save(log, path)

    monkeypatch.setattr(
        simulate, "run_episode", lambda env, p, **kw: original_run(env, p, **{**kw, "on_step": first})
    )
    monkeypatch.setattr(EpisodeLog, "save", second)
    assert _run(tmp_path, "--duration", "5") == 143
    partial = tmp_path / "nominal_seed0_T5s_auto_paper.partial.npz"
    assert f"kept in {partial}" in capsys.readouterr().err
    monkeypatch.setattr(EpisodeLog, "save", original_save)
    log = EpisodeLog.load(partial)
    assert log.n_steps == 21 and log.meta["complete"] is False


def test_the_stop_message_starts_a_line_of_its_own_after_the_bar(tmp_path):
    # stderr a terminal: tqdm's bar redraws one line with carriage returns until the signal.
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # 100 columns
    proc = _xauv(
        "run", "nominal", "--plant", "paper", "--duration", "10000", "--out", str(tmp_path),
        stdout=subprocess.DEVNULL, stderr=follower, cwd=tmp_path,
    )  # fmt: skip
    os.close(follower)
    text = b""
    while b"step" not in text:  # the bar's unit: it is drawn
        ready, _, _ = select.select([leader], [], [], 60)
        assert ready, "no progress bar within 60 s"
        text += os.read(leader, 4096)
    proc.send_signal(signal.SIGINT)
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        text += chunk
    assert proc.wait(timeout=60) == 130
    os.close(leader)
    out = text.decode()
    before = out[: out.index("xauv: ")]
    # What the line holds before the message is blank: the bar was cleared (or the line erased,
    # ECMA-48's EL, if the signal cut the bar short as it was drawn), not written over.
    line = before.replace("\r\n", "\n").rsplit("\n", 1)[-1].rsplit("\r", 1)[-1]
    assert line.replace("\x1b[K", "").strip() == ""


# ------------------------------------------------------------------------------------------------
# The Monte Carlo on a pool of workers.


def _session_processes(sid: int) -> list[int]:
    """Processes of session ``sid`` (Linux /proc), zombies left out."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()  # after "pid (comm) "
        if fields[0] != "Z" and int(fields[3]) == sid:
            found.append(int(entry.name))
    return found


def _montecarlo(out, n, *extra, **kwargs):
    return _xauv(
        "montecarlo", "uncertain", "--n", str(n), "--jobs", "2", "--plant", "paper",
        "--out", str(out), *extra, cwd=out.parent, **kwargs,
    )  # fmt: skip


def _rows(out) -> list[Path]:
    folder = out / mc.EPISODE_DIR
    return sorted(folder.glob("*.json")) if folder.is_dir() else []


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from Linux /proc")
def test_sigkill_of_the_main_process_leaves_no_worker(tmp_path):
    out = tmp_path / "mc"
    proc = _montecarlo(out, 40, "--duration", "30", start_new_session=True, stderr=subprocess.DEVNULL)
    _wait_for(lambda: len(_session_processes(proc.pid)) >= 3, 60, "pool of two workers")
    _wait_for(lambda: _rows(out), 120, "finished episode")  # the workers are busy
    proc.kill()
    proc.wait()
    # The workers poll their parent every 0.5 s (xauv_mj/experiments/signals.py): 5 s is the target.
    deadline = time.monotonic() + 5.0
    while _session_processes(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _session_processes(proc.pid) == []


def test_sigterm_stops_the_monte_carlo_at_once_keeping_every_finished_row(tmp_path):
    out = tmp_path / "mc"
    proc = _montecarlo(out, 60, "--duration", "20", stderr=subprocess.PIPE, text=True)
    _wait_for(lambda: len(_rows(out)) >= 2, 120, "two finished episodes")
    proc.send_signal(signal.SIGTERM)
    sent, before = time.monotonic(), len(_rows(out))
    _, err = proc.communicate(timeout=60)
    waited = time.monotonic() - sent
    assert proc.returncode == 143 and "interrupted (SIGTERM)" in err and "Traceback" not in err
    # The queued episodes are dropped, not run: at most the two in progress finish meanwhile. The
    # rest of the 60 take a minute here; 15 s tells "stopped" from "ran the queue" on a loaded host.
    assert before <= len(_rows(out)) <= before + 2 and waited < 15.0
    for path in _rows(out):  # every kept row whole
        assert json.loads(path.read_text())["value"]["status"] == "ok"


def test_timeout_stops_the_monte_carlo_without_a_traceback(tmp_path):
    # `timeout` signals the whole process group: the workers get SIGTERM as the parent does.
    command = [sys.executable, "-m", "xauv_mj.cli", "montecarlo", "uncertain", "--n", "60", "--jobs", "2"]
    for delay in ("5", "8"):  # 60 episodes of 100 s take a minute here: each run is stopped midway
        out = tmp_path / f"mc{delay}"
        done = subprocess.run(
            ["timeout", delay, *command, "--plant", "paper", "--duration", "100", "--out", str(out)],
            capture_output=True, text=True, cwd=tmp_path, timeout=120,
        )  # fmt: skip
        assert done.returncode == 124 and "Traceback" not in done.stderr, done.stderr  # timed out
        if done.stdout:  # the banner: the run had started when the signal came, and it says so
            assert "interrupted (SIGTERM)" in done.stderr, done.stderr


def test_a_monte_carlo_stopped_at_random_times_resumes_each_episode_once(tmp_path):
    """Soak: 60 episodes, SIGTERM at random moments until the run completes; every episode's row
    is on disk once, rows finished before a stop are never rewritten, and the final table has
    each seed once."""
    out, n = tmp_path / "mc", 60
    rng = random.Random(20261224)
    stamps: dict[str, int] = {}
    stops = 0
    for _ in range(30):  # 60 episodes of 100 s take 15 s here: eight or so stops before it completes
        proc = _montecarlo(
            out, n, "--duration", "100", stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        proc.stdout.readline()  # the banner: the run has started (its handlers are in place)
        time.sleep(rng.uniform(0.5, 4.0))
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            stops += 1
        _, err = proc.communicate(timeout=60)
        assert proc.returncode in (0, 143) and "Traceback" not in err, err
        for path in _rows(out):
            mtime = path.stat().st_mtime_ns
            assert stamps.setdefault(path.name, mtime) == mtime, f"{path.name} was written twice"
        if proc.returncode == 0:
            break
    assert proc.returncode == 0 and stops >= 2, f"{stops} stops, the last run's exit {proc.returncode}"
    assert len(_rows(out)) == n and not list((out / mc.EPISODE_DIR).glob("*.tmp*"))
    seeds = [line.split(",")[4] for line in (out / "results.csv").read_text().splitlines()[1:]]
    assert sorted(map(int, seeds)) == list(range(n))
