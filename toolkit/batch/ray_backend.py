"""The Ray backend: a local instance on loopback, or an existing cluster by address."""

from __future__ import annotations

import os
import socket
import sys
from collections.abc import Callable, Iterator

from toolkit.batch.calls import WORKER_ENV, Done, call
from toolkit.errors import SolverOptionError

#: Environment Ray needs before it is imported: bind and advertise 127.0.0.1 only, no token.
LOOPBACK_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "disabled"}

#: Object store of a local instance [bytes] (small: results are plans of tens of kB).
OBJECT_STORE_BYTES = 80_000_000


def import_ray(loopback: bool = True):
    """``import ray``, with the loopback environment set first for a local instance.

    Args:
        loopback: Set ``LOOPBACK_ENV`` (a local instance). False for a driver that joins a
            cluster (by address): the cluster's own network and auth settings apply.

    Raises:
        SolverOptionError: Ray is not installed.
    """
    env = LOOPBACK_ENV if loopback else {}
    for key, value in env.items():
        os.environ.setdefault(key, value)
    try:
        import ray
    except ImportError as exc:
        raise SolverOptionError(
            "backend 'ray' needs Ray: pip install 'contact-toolkit[ray]' (or use backend 'process')"
        ) from exc
    return ray


def start(workers: int | None = None, address: str | None = None):
    """Connect to Ray unless already connected: a cluster at ``address``, else a local instance.

    The local instance listens on 127.0.0.1 only, without dashboard, with a small object
    store and ``workers`` CPUs (default: the machine's cores). Its workers get the driver's
    ``sys.path`` (through ``PYTHONPATH``), so they import what the driver imports.

    Args:
        workers: CPUs of a local instance.
        address: ``"host:port"`` or ``"ray://host:10001"`` of a running cluster.

    Returns:
        The ``ray`` module, initialised.
    """
    ray = import_ray(loopback=not address)
    if ray.is_initialized():
        return ray
    if address:
        _check_reachable(address)
        try:
            ray.init(address=address, log_to_driver=False)
        except Exception as exc:  # noqa: BLE001 - Ray raises ConnectionError, RuntimeError, ...
            raise SolverOptionError(
                f"cannot connect to the Ray cluster at {address}: {exc}"
            ) from exc
        return ray
    paths = [p for p in sys.path if p] + os.environ.get("PYTHONPATH", "").split(os.pathsep)
    saved = {k: os.environ.get(k) for k in (*WORKER_ENV, "PYTHONPATH")}
    os.environ.update(WORKER_ENV, PYTHONPATH=os.pathsep.join(dict.fromkeys(p for p in paths if p)))
    try:
        ray.init(
            address="local",
            num_cpus=int(workers or os.cpu_count() or 1),
            include_dashboard=False,
            object_store_memory=OBJECT_STORE_BYTES,
            log_to_driver=False,
            configure_logging=False,
        )
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return ray


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Refuse a cluster address that no server answers (``ray.init`` would retry for minutes).

    Raises:
        SolverOptionError: The address is malformed or nothing listens there.
    """
    if address == "auto":
        return
    hostport = address.split("://", 1)[-1]
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise SolverOptionError(f"Ray address {address!r} is not HOST:PORT or ray://HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise SolverOptionError(f"no Ray cluster answers at {address}: {exc}") from exc


def _error(exc: BaseException) -> str:
    """One line for a Ray failure (a dead worker or node, a lost object)."""
    name = type(exc).__name__
    first = str(exc).strip().splitlines()
    text = first[0] if first else ""
    if "WorkerCrashed" in name or "died" in text or "exit" in text.lower():
        return f"worker died: {name}: {text}"[:500]
    return f"{name}: {text}"[:500]


def run_ray(fn: Callable, items: list, workers: int | None, address: str | None) -> Iterator[Done]:
    """Ray tasks (one CPU each, no retries), yielded as they finish.

    ``workers`` tasks are in flight at once (None: twice the cluster's CPUs).
    Ray is started (or connected to) right away, so a bad address raises here.
    """
    return _stream(start(workers, address), fn, items, workers)


def _stream(ray, fn: Callable, items: list, workers: int | None) -> Iterator[Done]:
    task = ray.remote(num_cpus=1, max_retries=0)(call)
    cpus = int(ray.cluster_resources().get("CPU", 1))
    window = int(workers) if workers else 2 * cpus  # W given: at most W items at once
    fn_ref = ray.put(fn)
    keys: dict = {}
    nxt = 0
    try:
        while nxt < len(items) or keys:
            while nxt < len(items) and len(keys) < window:
                keys[task.remote(fn_ref, items[nxt])] = nxt
                nxt += 1
            ready, _ = ray.wait(list(keys), num_returns=1)
            for ref in ready:
                key = keys.pop(ref)
                try:
                    ok, value, error, dt = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - a dead worker or node fails its item
                    yield Done(key, False, None, _error(exc), None)
                    continue
                yield Done(key, ok, value, error, dt)
    finally:
        for ref in keys:
            ray.cancel(ref, force=True)
