"""Progress where output is redirected (progress.py): flushed lines instead of a bar, at the
end and every so often, and a word when a Dask cluster has no worker."""

import io
import threading

import pytest

from xauv_mj import cli
from xauv_mj.experiments import executor, progress


class _Clock:
    """time.monotonic stepped by hand."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_lines_every_period_and_at_the_end(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(progress.time, "monotonic", clock)
    stream = io.StringIO()
    lines = progress.Lines(60, "episodes", "ep", stream=stream, every=10.0)
    for _ in range(4):  # 4 episodes in 8 s: no line yet
        clock.now += 2.0
        lines.update()
    assert stream.getvalue() == ""
    clock.now += 2.0
    lines.update()  # 10 s since the start: a line, 5 done at 0.5 ep/s
    assert stream.getvalue() == "episodes: 5/60 ep (0.50 ep/s)\n"
    clock.now += 1.0
    lines.update()
    lines.close()  # the last count, whenever it comes
    assert stream.getvalue().splitlines()[-1] == "episodes: 6/60 ep (0.55 ep/s)"


def test_a_redirected_stderr_gets_lines_a_terminal_a_bar(monkeypatch):
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert isinstance(progress.bar(3, "episodes", "ep"), progress.Lines)

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr("sys.stderr", Terminal())
    bar = progress.bar(3, "episodes", "ep")
    assert type(bar).__name__ == "tqdm"
    bar.close()


def test_a_redirected_monte_carlo_says_how_far_it_got(tmp_path, capsys):
    argv = ["montecarlo", "nominal", "--n", "2", "--plant", "paper", "--duration", "1", "--jobs", "1"]
    assert cli.main([*argv, "--out", str(tmp_path)]) == 0
    assert "episodes: 2/2 ep" in capsys.readouterr().err


def test_no_dask_worker_is_said_until_one_comes(capsys):
    class Client:
        def __init__(self):
            self.waits = 0

        def wait_for_workers(self, n_workers, timeout):
            self.waits += 1
            if self.waits < 3:
                raise TimeoutError(f"no worker in {timeout} s")  # distributed raises a TimeoutError

    client = Client()
    executor._await_workers(client, "tcp://cluster:8786", every=0.01)
    err = capsys.readouterr().err
    assert client.waits == 3
    assert err == "xauv: waiting for a Dask worker at tcp://cluster:8786\n" * 2


def test_a_real_local_cluster_is_waited_for_until_its_worker_starts(capsys):
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=0, threads_per_worker=1, dashboard_address=None, silence_logs=40
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        threading.Timer(1.0, cluster.scale, args=(1,)).start()  # a worker comes a second later
        executor._await_workers(client, None, every=0.25)
        assert len(client.scheduler_info()["workers"]) == 1
    err = capsys.readouterr().err
    assert err.count("xauv: waiting for a Dask worker at the local cluster\n") >= 2  # 1 s in 0.25 s waits


def test_a_message_erases_what_a_bar_left_on_a_terminal_only():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal, file = Terminal("episodes:  40%|####  "), io.StringIO()
    terminal.seek(0, io.SEEK_END)
    progress.say("xauv: interrupted (SIGINT)", terminal)
    progress.say("xauv: interrupted (SIGINT)", file)
    assert terminal.getvalue().endswith("  \r\x1b[Kxauv: interrupted (SIGINT)\n")
    assert file.getvalue() == "xauv: interrupted (SIGINT)\n"  # a log file gets no control codes
