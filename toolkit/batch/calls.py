"""One item's call in a worker: its result record and the worker's thread settings."""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: Thread counts of numerical libraries in worker processes (one core per worker).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass
class Done:
    """One finished item.

    Attributes:
        key: Position of the item in the submitted sequence.
        ok: The function returned (False: it raised, or its worker died).
        value: What the function returned (None unless ok).
        error: ``"ExceptionType: message"`` or ``"worker died: ..."`` (None if ok).
        time_s: Wall time of the call in its worker [s] (None if the worker died).
    """

    key: int
    ok: bool
    value: Any = None
    error: str | None = None
    time_s: float | None = None


def call(fn: Callable, item) -> tuple[bool, Any, str | None, float]:
    """``fn(item)`` with its wall time [s]; an exception becomes ``(False, None, message, t)``."""
    t0 = time.perf_counter()
    try:
        value = fn(item)
    except Exception as exc:  # noqa: BLE001 - any failure of one item is recorded, not raised
        last = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" (at {last[0].filename}:{last[0].lineno})" if last else ""
        return False, None, f"{type(exc).__name__}: {exc}{where}", time.perf_counter() - t0
    return True, value, None, time.perf_counter() - t0
