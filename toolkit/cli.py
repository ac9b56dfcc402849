"""What every runner shares: a request error naming the argument, a one-line parser, --out."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from toolkit.errors import ToolkitError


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
