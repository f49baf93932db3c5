"""Tests of tamp.progress: what a long search shows on stderr."""
import io
from types import SimpleNamespace

from tamp.progress import SearchProgress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_bar_counts_its_rate_and_clock_from_the_search_s_start():
    """The bar shows up after the quiet seconds: 60 iterations in the first 3 s read about 20 it/s and 00:03, not
    60 iterations over no time (463174.67it/s) and a clock from 0."""
    import time

    stream, t = Terminal(), [0.0]
    progress = SearchProgress(stream, quiet_for_s=2.0, clock=lambda: t[0])
    stats = SimpleNamespace(motion_calls=7, infeasible_proposals=1, proposals_checked=9)
    progress(10, 250, 0.1, stats)
    assert stream.getvalue() == ""  # quiet for the first seconds
    real_start = time.time()
    t[0] = 3.0
    progress(60, 250, 0.2, stats)
    text = stream.getvalue().replace("\r", "\n").strip().splitlines()[-1]
    rate = float(text.split("it/s")[0].split()[-1].lstrip("["))
    assert 60 / (3.0 + time.time() - real_start + 0.5) <= rate <= 20.5, text
    assert "00:03" in text and "60/250" in text and "motion=7" in text
    progress.close()
