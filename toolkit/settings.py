"""Settings made of frozen dataclasses, one part per concern: change a field by its name."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from toolkit.errors import ProblemError


def part(factory: Callable[[], Any]) -> Any:
    """A dataclass field holding a part of a settings object (its fields change by name).

    Args:
        factory: makes the part's default.
    """
    return dataclasses.field(default_factory=factory, metadata={"part": True})


def _parts(obj: Any) -> list[str]:
    """Names of the fields of ``obj`` declared with :func:`part`."""
    return [f.name for f in dataclasses.fields(obj) if f.metadata.get("part")]


def field_names(obj: Any) -> list[str]:
    """Every leaf field name of a settings object and its parts, depth first.

    Raises:
        ProblemError: a name that two parts share (changes by name would be ambiguous).
    """
    names: list[str] = []
    parts = set(_parts(obj))
    for f in dataclasses.fields(obj):
        sub = field_names(getattr(obj, f.name)) if f.name in parts else [f.name]
        for n in sub:
            if n in names:
                raise ProblemError(f"settings field {n!r} appears twice in {type(obj).__name__}")
            names.append(n)
    return names


def changed(obj: Any, **changes: Any) -> Any:
    """A copy of a settings object with fields replaced by name, wherever the part is.

    ``changed(options, time_budget_s=None, N=20)`` replaces ``time_budget_s`` in the part
    that holds it and ``N`` in its own; each part re-validates itself.

    Args:
        obj: a dataclass instance whose fields may be dataclass instances (parts).
        **changes: leaf field names and their new values.

    Returns:
        The new object (``obj`` itself when there are no changes).

    Raises:
        ProblemError: a name no part has (the message lists the known ones).
    """
    if not changes:
        return obj
    unknown = sorted(set(changes) - set(field_names(obj)))
    if unknown:
        raise ProblemError(
            f"{type(obj).__name__} has no field(s) {unknown}; fields: {field_names(obj)}"
        )
    own = {f.name for f in dataclasses.fields(obj)}
    parts = _parts(obj)
    direct = {k: v for k, v in changes.items() if k in own and k not in parts}
    for name in parts:
        sub = getattr(obj, name)
        mine = {k: v for k, v in changes.items() if k in set(field_names(sub))}
        if mine:
            direct[name] = changed(sub, **mine)
    return dataclasses.replace(obj, **direct)
