"""`seriate` itself (cli.main): a closed stdout is handled as the Unix tools do."""

import os
import subprocess
import sys

import pytest


def test_closed_stdout_ends_silently_with_sigpipe_status():
    """`seriate config | head -3`: the reader has gone before the output is written. Like `seq`
    or `cat`, which SIGPIPE ends (the shell shows 141), no traceback and no message."""
    r, w = os.pipe()
    os.close(r)  # the reading end is closed before anything is written: the pipe is broken
    try:
        p = subprocess.run([sys.executable, "-m", "seriate", "config"], stdout=w, stderr=subprocess.PIPE,
                           text=True, timeout=120)
    finally:
        os.close(w)
    assert p.returncode == 141 and p.stderr == ""


def test_closed_stdout_after_the_first_lines(tmp_path):
    """The reader takes three lines and goes (`| head -3`): what it took is the output's start,
    and the command ends without a traceback, 0 or 141 depending on whether it had finished."""
    p = subprocess.Popen([sys.executable, "-m", "seriate", "config"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    head = [p.stdout.readline() for _ in range(3)]
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(timeout=120) in (0, 141) and err == ""
    assert head[0].startswith("world.n_cups = ")


def test_a_broken_pipe_that_is_not_stdout_is_not_hidden(monkeypatch):
    from seriate import cli
    from seriate.commands import config

    def broken(args):
        raise BrokenPipeError("a pipe to a worker")

    monkeypatch.setattr(config, "run", broken)
    with pytest.raises(BrokenPipeError, match="worker"):
        cli.main(["config"])
