"""casadi Functions compiled to machine code with gcc, in the background.

casadi evaluates an SX Function on its virtual machine; compiled C of the same graph (casadi's
code generation, ``gcc -O1``) evaluates the interior path's KKT matrix ~2-3 times faster, but
gcc takes seconds on graphs of tens of thousands of operations (docs/realtime_replan.md).
:class:`Compiled` therefore compiles in a thread (gcc runs as a subprocess, so the caller
keeps its core) and hands out the compiled Function once it is ready; until then the caller
goes on with the one it has. One gcc runs at a time, at the lowest CPU priority (``nice``
19), so a compile started during a timed loop takes what the loop leaves. Identical graphs are
compiled once per process (keyed by their generated source). The shared library is written to
a private temporary directory and removed once loaded: nothing is read from a file this process
did not just write.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Callable

import casadi as ca

from toolkit.errors import ProblemError

FLAGS = ("-O1", "-fPIC", "-shared")
"""gcc's flags: -O1 gains most of -O3's speed here at a third of its compile time."""
TIMEOUT_S = 600.0
"""A gcc run that takes longer is stopped (the Function stays on the virtual machine) [s]."""

_DONE: dict[str, ca.Function] = {}
"""Compiled Functions of this process, by the sha256 of their generated source."""
_LOCK = threading.Lock()
_ONE_AT_A_TIME = threading.Lock()


class CompileError(ProblemError):
    """A Function could not be compiled (no gcc on the PATH, or gcc failed)."""


def compiler() -> str:
    """The path of gcc.

    Raises:
        CompileError: gcc is not on the PATH.
    """
    gcc = shutil.which("gcc")
    if gcc is None:
        raise CompileError("compiling casadi Functions needs gcc on the PATH; none was found")
    return gcc


class Compiled:
    """A Function's compiled twin, built in a thread, then passed to ``then``.

    Args:
        fn: the SX Function to compile (its name names the C function).
        then: called in the thread with the compiled Function; what it returns is
            :attr:`result`.

    Raises:
        CompileError: gcc is not on the PATH.
    """

    def __init__(self, fn: ca.Function, then: Callable[[ca.Function], object]):
        gcc = compiler()
        cg = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
        cg.add(fn)
        source = cg.dump()
        self.key = hashlib.sha256(source.encode()).hexdigest()
        self.result: object = None
        self.error: str | None = None
        self._thread = threading.Thread(
            target=self._work, args=(gcc, fn.name(), source, then), daemon=True
        )
        self._thread.start()

    def ready(self) -> bool:
        """Whether the thread has finished (compiled, or failed: see :attr:`error`)."""
        return not self._thread.is_alive()

    def wait(self, timeout_s: float | None = None) -> object:
        """Wait for the thread; returns :attr:`result` (None while not ready or on failure)."""
        self._thread.join(timeout_s)
        return self.result

    def _work(self, gcc: str, name: str, source: str, then) -> None:
        try:
            self.result = then(_compile(gcc, name, source, self.key))
        except Exception as exc:  # reported by the caller (a thread must not die with a traceback)
            self.error = str(exc) or type(exc).__name__


def _lowest_priority() -> list[str]:
    """The command prefix that runs gcc at the lowest CPU priority (none without ``nice``)."""
    nice = shutil.which("nice")
    return [nice, "-n", "19"] if nice else []


def _compile(gcc: str, name: str, source: str, key: str) -> ca.Function:
    with _LOCK:
        if key in _DONE:
            return _DONE[key]
    tmp = tempfile.mkdtemp(prefix="toolkit_jit_")
    try:
        src, lib = os.path.join(tmp, f"{name}.c"), os.path.join(tmp, f"{name}.so")
        with open(src, "w") as fh:
            fh.write(source)
        with _ONE_AT_A_TIME:
            try:
                run = subprocess.run([*_lowest_priority(), gcc, *FLAGS, src, "-o", lib],
                                     capture_output=True, text=True, timeout=TIMEOUT_S)  # fmt: skip
            except subprocess.TimeoutExpired as exc:
                raise CompileError(f"gcc took over {TIMEOUT_S:g} s on {name}") from exc
        if run.returncode != 0:
            raise CompileError(f"gcc failed on {name}: {run.stderr.strip()[:300]}")
        fn = ca.external(name, lib)  # loaded now; the file can go
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    with _LOCK:
        return _DONE.setdefault(key, fn)


__all__ = ["FLAGS", "TIMEOUT_S", "CompileError", "Compiled", "compiler"]
