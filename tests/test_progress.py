"""The progress line of the command line (legocp.cli.Progress)."""

import time

from legocp.cli import Progress


def test_line_appears_at_the_delay_even_without_a_new_message(capsys):
    p = Progress("solve", delay=0.2, enabled=True)
    p("warm start op: preparing (1x1 bricks)")  # before the delay: not drawn yet
    assert capsys.readouterr().err == ""
    time.sleep(0.6)  # no further message: the ticker draws the latest one
    err = capsys.readouterr().err
    assert "solve: warm start op: preparing (1x1 bricks) [" in err
    time.sleep(1.2)  # and keeps the clock going through a silent step
    assert "preparing (1x1 bricks)" in capsys.readouterr().err
    p.done()
    assert capsys.readouterr().err == "\r\x1b[K"
    time.sleep(1.2)  # stopped: nothing more is drawn
    assert capsys.readouterr().err == ""


def test_disabled_draws_nothing_and_starts_no_thread(capsys):
    p = Progress("solve", delay=0.0, enabled=False)
    p("anything")
    time.sleep(0.1)
    p.done()
    assert capsys.readouterr().err == ""
    assert p._ticker is None
