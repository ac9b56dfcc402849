"""Progress of a pushing run on the console: homotopy steps by attempt, the closed-loop bar."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TextIO

from tqdm import tqdm


def homotopy_line(entry: dict, attempt: str | None = None) -> str:
    """One homotopy step in words: attempt, step (of those planned), δ, status, residual.

    Steps beyond the planned schedule (backtracks, δ below the floor) print as
    "step 10 (9 planned)" rather than "10/9".
    """
    step, planned = entry["step"], entry.get("steps_planned")
    if planned is None:
        count = f"step {step:2d}"
    elif step <= planned:
        count = f"step {step:2d}/{planned}"
    else:
        count = f"step {step:2d} ({planned} planned)"
    res = entry.get("residual", float("nan"))
    head = f"  {attempt} solve, " if attempt else "  "
    return (
        f"{head}homotopy {count}: delta={entry['delta']:.0e} {entry['status']:<10s} "
        f"{entry['iterations']:4d} it  residual={res:.1e}  {entry['time_s']:.2f} s"
    )


def homotopy_printer(stream: TextIO | None = None) -> Callable[[dict], None]:
    """A progress callback printing :func:`homotopy_line` (the attempt from ``entry``)."""

    def show(entry: dict) -> None:
        print(homotopy_line(entry, entry.get("attempt")), file=stream or sys.stdout, flush=True)

    return show


class ClosedLoopBar:
    """A tqdm bar of the closed loop's simulated time, with re-plans and fallbacks.

    Use as the ``progress`` callback of :func:`tasks.pushing.closed_loop.run_closed_loop`;
    :meth:`close` it after the run.

    Args:
        stream: Where the bar is drawn (default stderr).
        mininterval: Smallest wall time between redraws [s].
    """

    def __init__(self, stream: TextIO | None = None, mininterval: float = 0.5) -> None:
        self.stream, self.mininterval = stream, mininterval
        self.bar: tqdm | None = None
        self.last: dict = {}

    def __call__(self, t: float, length: float, summary: dict) -> None:
        """Advance the bar to simulated time t [s] of ``length`` [s]."""
        if self.bar is None:
            self.bar = tqdm(
                total=round(length, 2),
                unit="sim s",
                desc="closed loop",
                file=self.stream,
                mininterval=self.mininterval,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                "{n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}{postfix}]",
            )
        self.bar.n = min(round(t, 2), self.bar.total)
        if summary.get("replans") != self.last.get("replans"):
            self.bar.set_postfix_str(
                f"{summary['replans']} re-plans, {summary['fallbacks']} fallbacks", refresh=False
            )
        self.last = summary
        self.bar.update(0)

    def close(self) -> None:
        """Finish the bar (at 100 %) and release the line."""
        if self.bar is not None:
            self.bar.n = self.bar.total
            self.bar.close()
