"""A dataset folder that loses nothing: one file per item and result, and an append-only index.

Layout of ``DIR``::

    DIR/batch.json         what the batch is (its settings); a re-run must match it
    DIR/index.jsonl        one JSON line per finished item, appended (and fsync'd) only after
                           the item's files are written atomically
    DIR/<name>/<id>.npz    an item's file named <name> that has a ``save`` method (a Plan)
    DIR/<name>/<id>.json   an item's JSON file named <name> (a report)

A driver killed at any moment (even by SIGKILL) leaves at worst an item whose files exist but
whose index line does not (it is done again), a last index line cut short (dropped on open,
the item is done again) and temporary files of an interrupted atomic write (removed).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from toolkit.errors import DataError
from toolkit.fileio import json_default, write_json

INDEX = "index.jsonl"
META = "batch.json"


class DatasetError(DataError):
    """A dataset folder is unusable: a corrupt or missing file, or settings that do not match."""


def sha256(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class Dataset:
    """A batch's folder: its settings, the index of finished items and their files.

    Args:
        root: The folder (created if missing).
        config: JSON-ready settings of the batch. A folder without ``batch.json`` records
            them there; one with it must hold the same (else :class:`DatasetError`).
            None: open whatever the folder holds, without checking or recording settings.

    Raises:
        DatasetError: The settings differ, or ``index.jsonl`` has a corrupt line (named).
    """

    def __init__(self, root: str | os.PathLike, config: dict | None = None) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        meta = self.root / META
        if meta.exists():
            try:
                held = json.loads(meta.read_text())
            except (OSError, ValueError) as exc:
                raise DatasetError(f"{meta} is corrupt: {exc}") from exc
            if config is not None and _canon(held) != _canon(config):
                raise DatasetError(
                    f"{self.root} holds a batch of other settings ({META}: {held}); use "
                    f"another folder, or the same settings to complete it"
                )
            self.config = held
        else:
            self.config = config or {}
            if config is not None:
                write_json(meta, self.config)
        self._remove_temporaries()
        self.records = self._read_index()

    # ------------------------------------------------------------------ index
    @property
    def index_path(self) -> Path:
        """``DIR/index.jsonl``."""
        return self.root / INDEX

    def _read_index(self) -> dict[str, dict]:
        """Each id's last index record; a cut-short last line is dropped from the file."""
        path = self.index_path
        if not path.exists():
            return {}
        data = path.read_bytes()
        cut = data.rfind(b"\n") + 1
        if cut < len(data):  # a line the driver did not finish (killed while appending)
            with open(path, "r+b") as f:
                f.truncate(cut)
                os.fsync(f.fileno())
        out: dict[str, dict] = {}
        for n, line in enumerate(data[:cut].splitlines(), 1):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
                out[str(rec["id"])] = rec
            except (ValueError, KeyError, TypeError) as exc:
                raise DatasetError(f"{path}: line {n} is corrupt ({exc})") from exc
        return out

    def append(self, record: dict) -> None:
        """Append one record to the index and fsync it (call after its files are written)."""
        line = json.dumps(record, default=json_default, allow_nan=True) + "\n"
        with open(self.index_path, "ab") as f:
            f.write(line.encode("utf-8"))
            f.flush()
            os.fsync(f.fileno())
        self.records[str(record["id"])] = record

    # ------------------------------------------------------------------ files
    def write_files(self, item_id: str, files: dict) -> tuple[dict, dict]:
        """Write an item's files atomically; their paths (relative to DIR) and SHA-256.

        Args:
            item_id: The item's id (the file stem).
            files: name -> an object with ``save(path)`` (written as ``.npz``, e.g. a Plan),
                or JSON-ready data (written as ``.json``).

        Returns:
            ``(name -> relative path, name -> sha256)``.
        """
        paths, sums = {}, {}
        for name, obj in files.items():
            if hasattr(obj, "save"):
                written = Path(obj.save(self.root / name / f"{item_id}.npz"))
            else:
                written = write_json(self.root / name / f"{item_id}.json", obj)
            paths[name] = written.relative_to(self.root).as_posix()
            sums[name] = sha256(written)
        for folder in {(self.root / p).parent for p in paths.values()}:
            _fsync_dir(folder)
        return paths, sums

    def path(self, item_id: str, name: str) -> Path:
        """The file ``name`` of a finished item."""
        rec = self.records.get(str(item_id))
        if rec is None or name not in rec.get("files", {}):
            raise DatasetError(f"{self.root}: item {item_id!r} has no file {name!r}")
        return self.root / rec["files"][name]

    def read_json(self, item_id: str, name: str):
        """A finished item's JSON file (a corrupt one raises :class:`DatasetError` naming it)."""
        path = self.path(item_id, name)
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise DatasetError(f"{path} is corrupt or unreadable: {exc}") from exc

    def verify(self, ids=None) -> dict[str, list[str]]:
        """Check the files of finished items against their recorded SHA-256.

        Args:
            ids: Items to check (default: all in the index).

        Returns:
            item id -> one line per missing or altered file, naming it (empty: all intact).
        """
        bad: dict[str, list[str]] = {}
        for item_id in self.records if ids is None else ids:
            rec = self.records[str(item_id)]
            for name, rel in rec.get("files", {}).items():
                path = self.root / rel
                if not path.is_file():
                    bad.setdefault(str(item_id), []).append(f"{path}: missing")
                elif sha256(path) != rec.get("sha256", {}).get(name):
                    bad.setdefault(str(item_id), []).append(
                        f"{path}: corrupt (content differs from the index's SHA-256)"
                    )
        return bad

    def _remove_temporaries(self) -> None:
        """Delete temporary files of atomic writes that a killed driver left behind."""
        for tmp in self.root.glob("**/.*.tmp"):
            try:
                tmp.unlink()
            except OSError:
                pass


def _canon(obj) -> str:
    return json.dumps(obj, sort_keys=True, default=json_default)
