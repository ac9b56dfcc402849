"""Backends that apply a function to items and yield each result as it finishes (any order)."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from multiprocessing.connection import wait
from typing import Any

from toolkit.batch.calls import WORKER_ENV, Done, call
from toolkit.errors import SolverOptionError

__all__ = ["BACKENDS", "WORKER_ENV", "Done", "call", "check_backend", "execute"]

BACKENDS = ("process", "serial", "ray")


def check_backend(backend: str) -> None:
    """Refuse an unknown backend name.

    Raises:
        SolverOptionError: naming the backend and the choices.
    """
    if backend not in BACKENDS:
        raise SolverOptionError(f"unknown backend {backend!r}; choose from {BACKENDS}")


def check_importable(fn: Callable, backend: str) -> None:
    """Refuse, before any item runs, a function that worker processes cannot import.

    Process and Ray workers import the function by module and name; one defined in an
    interactive session or a ``python -c`` string has no module file to import from.

    Raises:
        SolverOptionError: naming the function and what to do.
    """
    if backend == "serial":
        return
    module = getattr(fn, "__module__", None)
    name = getattr(fn, "__qualname__", repr(fn))
    if module == "__main__" and not getattr(sys.modules.get("__main__"), "__file__", None):
        raise SolverOptionError(
            f"{name} is defined in an interactive session or a -c string, which {backend} "
            "workers cannot import: define it in a module or script file, or use "
            "backend='serial'"
        )
    if "<locals>" in name or name == "<lambda>":
        raise SolverOptionError(
            f"{name} is a lambda or a nested function, which {backend} workers cannot import: "
            "define it at module level, or use backend='serial'"
        )


def execute(
    fn: Callable,
    items: Sequence,
    backend: str = "process",
    workers: int | None = None,
    ray_address: str | None = None,
) -> Iterator[Done]:
    """Apply ``fn`` to every item and yield a :class:`Done` per item as soon as it finishes.

    A function that raises, or a worker process that dies (``os._exit``, a segfault, out of
    memory), gives a ``Done`` with ``ok=False`` and the reason; the other items go on.

    Args:
        fn: A module-level (picklable) function of one item.
        items: The items (picklable).
        backend: "serial" (this process: a hard exit ends the driver too), "process" (one
            spawned process per worker, replaced when it dies) or "ray".
        workers: Parallel workers (default: the machine's cores; Ray: the cluster's CPUs).
        ray_address: Address of a running Ray cluster (None: start a local instance, or use
            the one already initialised).

    Raises:
        SolverOptionError: An unknown backend, "ray" without Ray installed, or a function
            that process or Ray workers cannot import (a lambda, nested or ``-c`` function).
    """
    check_backend(backend)
    check_importable(fn, backend)
    items = list(items)
    if not items:
        return iter(())
    if backend == "serial":
        return _serial(fn, items)
    if backend == "process":
        return _processes(fn, items, max(1, min(workers or os.cpu_count() or 1, len(items))))
    from toolkit.batch.ray_backend import run_ray

    return run_ray(fn, items, workers, ray_address)


def _serial(fn: Callable, items: list) -> Iterator[Done]:
    for key, item in enumerate(items):
        ok, value, error, dt = call(fn, item)
        yield Done(key, ok, value, error, dt)


def _worker_main(conn) -> None:
    """Loop of a worker process: receive ``(key, fn, item)``, send back ``(key, result)``."""
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):  # the driver is gone
            return
        if msg is None:
            return
        key, fn, item = msg
        result = call(fn, item)
        try:
            conn.send((key, result))
        except (BrokenPipeError, OSError):
            return
        except Exception as exc:  # noqa: BLE001 - an unpicklable result
            conn.send((key, (False, None, f"result not sendable: {exc}", result[3])))


def death_reason(exitcode: int | None) -> str:
    """Why a worker process ended, from its exit code (negative: the signal)."""
    if exitcode is not None and exitcode < 0:
        try:
            return f"worker died: killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"worker died: killed by signal {-exitcode}"
    return f"worker died: exit code {exitcode}"


class _Worker:
    """A spawned worker process, its pipe and the item it is running."""

    def __init__(self, ctx) -> None:
        self.conn, child = ctx.Pipe()
        saved = {k: os.environ.get(k) for k in WORKER_ENV}
        os.environ.update(WORKER_ENV)
        try:
            self.proc = ctx.Process(target=_worker_main, args=(child,), daemon=True)
            self.proc.start()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        child.close()
        self.key: int | None = None

    def submit(self, key: int, fn: Callable, item) -> None:
        self.key = key
        self.conn.send((key, fn, item))

    def collect(self) -> Done:
        """The finished item's result, or a failure if the process died."""
        key, self.key = self.key, None
        try:
            got_key, (ok, value, error, dt) = self.conn.recv()
            assert got_key == key
            return Done(key, ok, value, error, dt)
        except (EOFError, OSError):
            self.proc.join(5.0)
            return Done(key, False, None, death_reason(self.proc.exitcode), None)

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.proc.join(2.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(2.0)
        self.conn.close()


def _processes(fn: Callable, items: list, n: int) -> Iterator[Done]:
    ctx = mp.get_context("spawn")
    todo = deque(enumerate(items))
    pool: list[_Worker] = []
    try:
        pool = [_Worker(ctx) for _ in range(n)]
        for w in pool:
            if todo:
                w.submit(*_next(todo, fn))
        while any(w.key is not None for w in pool):
            busy = [w for w in pool if w.key is not None]
            ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
            for i, w in enumerate(pool):
                if w.key is None or not (w.conn in ready or w.proc.sentinel in ready):
                    continue
                if not w.conn.poll() and w.proc.is_alive():
                    continue
                done = w.collect()
                if not w.proc.is_alive():
                    w.stop()
                    pool[i] = w = _Worker(ctx)
                if todo:
                    w.submit(*_next(todo, fn))
                yield done
    finally:
        for w in pool:
            w.stop()


def _next(todo: deque, fn: Callable) -> tuple[int, Callable, Any]:
    key, item = todo.popleft()
    return key, fn, item
