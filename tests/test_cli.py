"""tests/cli.py's run_here: the exit status, output and timeout of a command run in the test's process, as
``subprocess.run`` would give them for ``python -m MODULE``."""
import signal
import subprocess
import time

import pytest

from tests.cli import run_here

CMD = '''
import sys, time
def main(argv):
    what = argv[0]
    if what == "ok":
        print("out"); print("err", file=sys.stderr); return 3
    if what == "exit":
        raise SystemExit("a message")
    if what == "argparse":
        raise SystemExit(2)
    if what == "raise":
        raise ValueError("boom")
    if what == "hang":            # a command that swallows every Exception still stops at the timeout
        while True:
            try:
                time.sleep(0.05)
            except Exception:
                return 0
'''


@pytest.fixture
def cmd(tmp_path, monkeypatch):
    (tmp_path / "cli_probe_cmd.py").write_text(CMD)
    monkeypatch.syspath_prepend(str(tmp_path))
    return "cli_probe_cmd"


def test_exit_status_and_output_as_the_interpreter_gives_them(cmd):
    p = run_here(cmd, "ok")
    assert (p.returncode, p.stdout, p.stderr) == (3, "out\n", "err\n")
    p = run_here(cmd, "exit")
    assert p.returncode == 1 and p.stderr == "a message\n"
    assert run_here(cmd, "argparse").returncode == 2
    p = run_here(cmd, "raise")
    assert p.returncode == 1 and "ValueError: boom" in p.stderr and "Traceback" in p.stderr


def test_a_run_past_its_timeout_is_stopped_and_raises(cmd):
    before = signal.getsignal(signal.SIGALRM)
    t0 = time.monotonic()
    with pytest.raises(subprocess.TimeoutExpired) as e:
        run_here(cmd, "hang", timeout=0.3)
    assert 0.3 <= time.monotonic() - t0 < 10.0    # stopped at its timeout, not at the loop's own end (none)
    assert e.value.timeout == 0.3 and e.value.cmd[-2:] == [cmd, "hang"]
    assert signal.getsignal(signal.SIGALRM) is before and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert run_here(cmd, "ok").returncode == 3     # no timer left behind for the next run
