"""Progress of a pushing run on the console: the closed-loop bar (homotopy lines: toolkit.cli)."""

from __future__ import annotations

from typing import TextIO

from tqdm import tqdm

from toolkit.cli import homotopy_line, homotopy_printer

__all__ = ["ClosedLoopBar", "homotopy_line", "homotopy_printer"]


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
