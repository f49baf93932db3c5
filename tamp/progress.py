"""Progress of a long search on stderr: nothing for the first seconds, then a bar on a terminal or a
plain line every few seconds in a log (iterations, best leaf value, motion calls)."""
from __future__ import annotations

import sys
import time
from typing import Any, TextIO

QUIET_FOR_S = 2.0  # a search that ends sooner prints nothing
LOG_EVERY_S = 5.0  # a line this often where stderr is not a terminal


class SearchProgress:
    """A callable the searches call once per iteration: `progress(iteration, budget, best_value, stats)`."""

    def __init__(self, stream: TextIO | None = None, quiet_for_s: float = QUIET_FOR_S,
                 log_every_s: float = LOG_EVERY_S, clock=time.monotonic) -> None:
        self.stream = stream or sys.stderr
        self.quiet_for_s, self.log_every_s, self.clock = quiet_for_s, log_every_s, clock
        self.start = clock()
        self.last_line = None
        self.bar = None
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, iteration: int, budget: int, best_value: float, stats: Any) -> None:
        now = self.clock()
        if now - self.start < self.quiet_for_s:
            return
        detail = dict(best=f"{best_value:.2f}", motion=stats.motion_calls,
                      rejected=f"{stats.infeasible_proposals}/{stats.proposals_checked}")
        if self.tty:
            if self.bar is None:
                from tqdm import tqdm

                # its clock and rate count from the search's start, not from the bar's (it shows up seconds in:
                # a bar of its own reads "00:00" and the iterations so far over no time, "463174.67it/s")
                self.bar = tqdm(total=budget, desc="search", unit="it", file=self.stream, leave=False, smoothing=0)
                self.bar.start_t = self.bar.last_print_t = self.bar._time() - (now - self.start)
            self.bar.update(iteration - self.bar.n)
            self.bar.set_postfix(detail, refresh=True)
            return
        if self.last_line is None or now - self.last_line >= self.log_every_s:
            self.last_line = now
            print(f"search: {iteration}/{budget} iterations, {now - self.start:.0f} s, best value {detail['best']}, "
                  f"{detail['motion']} motion calls, {detail['rejected']} proposals rejected",
                  file=self.stream, flush=True)

    def close(self) -> None:
        """End the bar (a terminal's line is cleared)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
