"""One rule for "show a bar?" (envs.progress): a terminal on both stdout and stderr, and not --quiet."""
import io
import sys

from envs.progress import on_terminal, progress_bar


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_bar_only_on_a_terminal_and_never_quiet(monkeypatch):
    assert not on_terminal() and progress_bar(10, "eval").disable      # pytest captures both streams
    monkeypatch.setattr(sys, "stdout", Tty())
    monkeypatch.setattr(sys, "stderr", Tty())
    bar = progress_bar(10, "eval", unit="episode")
    assert not bar.disable
    bar.update(4)
    bar.close()
    line = sys.stderr.getvalue()
    assert "eval" in line and "4/10" in line and "episode" in line and "<" in line   # done/total and time left
    assert progress_bar(10, "eval", quiet=True).disable
    monkeypatch.setattr(sys, "stdout", io.StringIO())                   # piped into a file: no bar
    assert progress_bar(10, "eval").disable


def test_train_and_eval_use_the_same_rule():
    import train.callbacks
    from eval.run import executors
    assert train.callbacks.on_terminal is on_terminal
    assert executors.progress_bar is progress_bar
