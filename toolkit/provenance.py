"""Where a result came from: the command line and the versions of the stack that produced it."""

from __future__ import annotations

import shlex
import sys
from importlib import metadata
from pathlib import Path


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
