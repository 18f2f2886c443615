"""The objects' value codes and certainties kept beside each snapshot, so that an update
after an outcome re-votes without reading every object's values from the store."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

__all__ = ["save_codes", "load_codes", "kept_files"]


def save_codes(snapshot: Path, object_ids: np.ndarray | None, codes: np.ndarray | None,
                certainties: dict[str, np.ndarray] | None, *, previous: Path | None = None,
                moved: bool = True) -> None:
    """Keep the objects' codes and certainties beside a snapshot, for its updates. An
    update links (or copies) the previous snapshot's files where nothing in them changed:
    the codes never do (a change to objects rebuilds); ``None`` arrays mean unchanged."""
    def keep(name: str, write) -> None:
        target = snapshot.with_name(snapshot.stem + name)
        source = None if previous is None else previous.with_name(previous.stem + name)
        if write is None or (source is not None and name == ".codes.npz"):
            assert source is not None
            try:
                os.link(source, target)
            except OSError:
                shutil.copyfile(source, target)
            return
        with open(target, "wb") as handle:
            write(handle)
    keep(".codes.npz", None if codes is None else lambda h: np.savez(
        h, object_ids=object_ids, codes=codes.astype(np.int32)))
    keep(".certainty.npz", None if certainties is None or not moved else lambda h: np.savez(
        h, **{f"c:{name}": values for name, values in certainties.items()}))


def load_codes(snapshot: Path) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]] | None:
    try:
        with np.load(snapshot.with_name(snapshot.stem + ".codes.npz"),
                     allow_pickle=False) as data:
            object_ids, codes = data["object_ids"], data["codes"].astype(np.int64)
        with np.load(snapshot.with_name(snapshot.stem + ".certainty.npz"),
                     allow_pickle=False) as data:
            certainties = {k[2:]: data[k] for k in data.files if k.startswith("c:")}
        return object_ids, codes, certainties
    except (FileNotFoundError, ValueError, KeyError, OSError):
        return None


def kept_files(snapshot: Path) -> list[Path]:
    return [snapshot.with_name(snapshot.stem + name) for name in (".codes.npz",
                                                                  ".certainty.npz")]


