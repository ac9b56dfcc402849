"""Where a result came from: command line, machine, versions; pages of benchmark figures."""

from __future__ import annotations

import os
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from importlib import metadata
from pathlib import Path

from toolkit.fileio import atomic_write_text


def _dist_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def ipopt_version() -> str | None:
    """The version of the Ipopt library casadi loads, from its file name (e.g. "3.14.19")."""
    import casadi

    names = sorted(p.name for p in Path(casadi.__file__).parent.glob("libipopt.so.*.*.*"))
    names += sorted(p.name for p in Path(casadi.__file__).parent.glob("libipopt.*.*.*.dylib"))
    for name in names:
        parts = [p for p in name.split(".") if p.isdigit()]
        if len(parts) >= 3:
            return ".".join(parts[-3:])
    return None


def versions() -> dict:
    """Versions of python, toolkit, numpy, casadi, Ipopt, Pinocchio, Coal and MuJoCo."""
    import casadi
    import mujoco
    import numpy
    import pinocchio

    return {
        "python": sys.version.split()[0],
        "toolkit": _dist_version("contact-toolkit") or _toolkit_version(),
        "numpy": numpy.__version__,
        "casadi": casadi.__version__,
        "ipopt": ipopt_version(),
        "pinocchio": pinocchio.__version__,
        "coal": _dist_version("coal"),
        "mujoco": mujoco.__version__,
    }


def _toolkit_version() -> str | None:
    import toolkit

    return getattr(toolkit, "__version__", None)


def command_line(argv: list[str] | None, program: str) -> str:
    """The command that produced a result, shell-quoted (``argv`` None: sys.argv's)."""
    args = sys.argv[1:] if argv is None else list(argv)
    return shlex.join([program, *args])


def cpu_model() -> str | None:
    """The CPU's model name from /proc/cpuinfo (None where there is no such file)."""
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return platform.processor() or None
    for line in text.splitlines():
        if line.lower().startswith(("model name", "hardware", "cpu model")):
            return line.split(":", 1)[1].strip() or None
    return platform.processor() or None


def machine() -> dict:
    """The machine now: CPU model, cores, load average [1, 5, 15 min], date (UTC), commit.

    Take it when a measurement starts and pass it to :func:`write_page` as ``started``: the
    load the page reports is then the load the run began under.
    """
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "load_average": load,
        "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        "unix": time.time(),
        "commit": git_commit(),
    }


def git_commit(root: str | os.PathLike | None = None) -> str | None:
    """The checkout's commit (short hash, "+ uncommitted changes" when dirty), else None."""
    cwd = Path(root) if root is not None else Path(__file__).resolve().parents[1]
    try:
        run = dict(cwd=cwd, capture_output=True, text=True, timeout=10, check=True)
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], **run).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], **run)
    except (OSError, subprocess.SubprocessError):
        return None
    return f"{head} + uncommitted changes" if dirty.stdout.strip() else head


def markdown_table(head: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A Markdown table: one header row, then a row per sequence of cells (``str()`` each)."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join("" if c is None else str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def page_header(command: str, started: dict | None = None) -> str:
    """The header of a generated page: the command, date, machine and package versions.

    Args:
        command: The exact command that measured the page's figures.
        started: :func:`machine` when the run began (None: now, and no duration).
    """
    now = machine()
    at = started or now
    cpu = f"{at['cpu'] or 'unknown CPU'}, {at['cores']} cores"
    when = "at start" if started is not None else "when written"
    load = ", ".join(f"{x:g}" for x in at["load_average"]) if at["load_average"] else "unknown"
    lines = [
        "Written by the command below: re-run it to refresh this page (do not edit it by hand).",
        "",
        f"- command: `{command}`",
        f"- date: {at['date']}"
        + (f" (run took {now['unix'] - at['unix']:.0f} s)" if started is not None else ""),
        f"- machine: {cpu}; load average {when} {load} (1, 5, 15 min)",
        "- versions: " + ", ".join(f"{k} {v}" for k, v in versions().items()),
    ]
    commit = at.get("commit")
    if commit:
        lines.append(f"- commit: {commit}")
    return "\n".join(lines)


def write_page(
    path: str | os.PathLike,
    title: str,
    argv: list[str] | None,
    sections: Iterable[tuple[str, str]],
    *,
    program: str,
    started: dict | None = None,
) -> Path:
    """Write a benchmark page (Markdown) atomically: title, provenance header, sections.

    A page holds the figures one benchmark script measured, so that re-running the script
    is how they are kept true; the header says how and where they were measured.

    Args:
        path: The page, e.g. ``docs/benchmarks/mpcc.md``; parent folders are created.
        title: The page's title (its only level-1 heading).
        argv: The script's arguments (None: ``sys.argv[1:]``).
        sections: ``(heading, markdown body)`` pairs, each written as a level-2 section.
        program: How the script is run, e.g. ``"python scripts/benchmark_mpcc.py"``.
        started: :func:`machine` when the run began (None: now).

    Returns:
        The page's path.

    Raises:
        ToolkitError: ``path`` is a directory.
    """
    args = sys.argv[1:] if argv is None else list(argv)
    command = f"{program} {shlex.join(args)}".strip()
    parts = [f"# {title}", page_header(command, started)]
    for heading, body in sections:
        parts.append(f"## {heading}\n\n{body.strip()}")
    return atomic_write_text(path, "\n\n".join(parts) + "\n")
