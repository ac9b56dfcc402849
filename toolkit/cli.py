"""What every runner shares: its errors, common flags, the verdict line, the file list, units."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TextIO

from toolkit.errors import ToolkitError

EXIT_ACHIEVED, EXIT_NOT_ACHIEVED, EXIT_BAD_INPUT = 0, 1, 2
"""A runner's exit codes: request achieved, a valid request not achieved, bad input."""


class RequestError(ToolkitError):
    """A command line that cannot be run; ``where`` names the argument or file.

    Runners print it as one ``error: ...`` line and exit 2.
    """

    def __init__(self, what: str, where: str) -> None:
        super().__init__(f"{what} ({where})")
        self.what, self.where = what, where


class ArgParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise :class:`RequestError` (one line, no usage dump)."""

    def error(self, message: str):  # noqa: D102 - argparse's hook
        raise RequestError(message, "command line; see --help")


def add_common_flags(
    ap: argparse.ArgumentParser, out_help: str, html: bool = True, out_default=None
) -> None:
    """Add the flags every runner takes: --out DIR, --debug and (if ``html``) --no-html.

    Args:
        ap: The runner's parser.
        out_help: What the output folder defaults to (words for --help).
        html: Whether the runner writes a playback HTML (then --no-html skips it).
        out_default: The folder when --out is not given (None: the runner decides).
    """
    ap.add_argument("--out", type=Path, default=out_default, metavar="DIR",
                    help=f"output folder (default {out_help})")  # fmt: skip
    if html:
        ap.add_argument("--no-html", action="store_true", help="do not write playback.html")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")


def check_out(out: Path, flag: str = "--out") -> None:
    """Create the output folder and check it can be written, before any solve.

    Args:
        out: the folder.
        flag: the argument that named it (for the message).

    Raises:
        RequestError: Naming the flag and the folder.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise RequestError(f"cannot write to {out}: {exc.strerror or exc}", flag) from exc


def one_line(exc: BaseException) -> str:
    """An exception as one line: its message and, for files, which file."""
    if isinstance(exc, OSError) and exc.filename is not None:
        return f"{exc.strerror or exc} ({exc.filename})"
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, ToolkitError):
        return text
    return f"{text} ({type(exc).__name__})"


def run_main(
    run: Callable[[Sequence[str]], int], argv: Sequence[str] | None = None, what: str = ""
) -> int:
    """Run a runner's body with the shared error convention; its exit code.

    Bad input (:class:`ToolkitError`, :class:`OSError`) ends in one line ``error: ...`` on
    stderr and exit 2; any other exception (a bug) in one line ``error: internal: ...`` and
    exit 1. With ``--debug`` on the command line the traceback is shown instead.

    Args:
        run: The runner's body: parses ``argv`` and returns the exit code.
        argv: The command line (None: ``sys.argv[1:]``).
        what: Words put before the message of bad input (e.g. "cannot replay: ").
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        return run(argv)
    except (ToolkitError, OSError) as exc:
        if "--debug" in argv:
            raise
        print(f"error: {what}{one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # a bug, not the user's input: still one line
        if "--debug" in argv:
            raise
        print(f"error: internal: {one_line(exc)}; --debug shows the traceback", file=sys.stderr)
        return EXIT_NOT_ACHIEVED


def result_line(code: int, reason: str) -> str:
    """The verdict line: ``result: achieved (why)`` or ``result: not achieved (why)``."""
    return f"result: {'achieved' if code == EXIT_ACHIEVED else 'not achieved'} ({reason})"


def print_result(code: int, reason: str) -> int:
    """Print :func:`result_line` and return ``code`` (the runner's exit code)."""
    print(result_line(code, reason), flush=True)
    return code


def files_line(out: Path, files: Iterable[str], started: float | None = None) -> str:
    """``wrote DIR/{a, b, c}`` (every file written) and, if ``started``, the wall time.

    Args:
        out: The output folder.
        files: Names of the files written, relative to ``out``.
        started: ``time.perf_counter()`` at the runner's start (None: no time).
    """
    names = list(dict.fromkeys(files))
    inner = names[0] if len(names) == 1 else "{" + ", ".join(names) + "}"
    tail = "" if started is None else f" in {seconds(time.perf_counter() - started)}"
    return f"wrote {out}/{inner}{tail}"


def seconds(t: float | None) -> str:
    """A duration with its unit: ms below 1 s ("84 ms"), else s ("1.25 s", "25.3 s")."""
    if t is None:
        return "n/a"
    if abs(t) < 1.0:
        return f"{t * 1e3:.0f} ms"
    return f"{t:.2f} s" if abs(t) < 10 else f"{t:.1f} s"


def metres(d: float | None) -> str:
    """A length with its unit: mm below 10 cm ("3.2 mm"), else cm ("12.40 cm"), m from 1 m."""
    if d is None:
        return "n/a"
    if abs(d) < 0.1:
        return f"{d * 1e3:.1f} mm"
    return f"{d * 100:.2f} cm" if abs(d) < 1 else f"{d:.3f} m"


def count(n: float | None, word: str) -> str:
    """A count as an integer with its noun ("61 iterations"; None: "n/a")."""
    if n is None:
        return f"n/a {word}"
    return f"{int(round(float(n)))} {word}"


class Elapsed:
    """A console line counting the wall time of a long step that reports no progress itself.

    Use as a context manager around the step; :meth:`write` prints a line above it. The line
    is drawn on a terminal only, and erased at the end: a log or a pipe gets nothing from it
    (an error after the step stays the only line on stderr).

    Args:
        desc: What is running (words before the time).
        stream: Where the line is drawn (default stderr).
        period: Time between redraws [s].
    """

    def __init__(self, desc: str, stream=None, period: float = 1.0) -> None:
        self.desc, self.stream, self.period = desc, stream, period
        self.bar = None
        self._stop = None
        self._thread = None

    def __enter__(self) -> Elapsed:
        import threading

        from tqdm import tqdm

        stream = self.stream or sys.stderr
        if not getattr(stream, "isatty", lambda: False)():
            return self
        fmt = "{desc}: {elapsed} elapsed"
        self.bar = tqdm(total=None, desc=self.desc, file=stream, bar_format=fmt,
                        mininterval=self.period, leave=False)  # fmt: skip
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._tick, daemon=True)
        self._thread.start()
        return self

    def _tick(self) -> None:
        while not self._stop.wait(self.period):
            self.bar.refresh()

    def write(self, line: str) -> None:
        """Print a line to stdout above the elapsed-time line."""
        if self.bar is None:
            print(line, flush=True)
            return
        from tqdm import tqdm

        tqdm.write(line, file=sys.stdout)

    def __exit__(self, *exc) -> None:
        if self.bar is None:
            return
        self._stop.set()
        self._thread.join()
        self.bar.close()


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
