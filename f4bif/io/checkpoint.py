"""Checkpoints of chunked runs: a folder beside the result file with one atomically written `.npz` per
finished chunk and the key of the run, so that `--resume` picks up exactly the chunks already done."""

from __future__ import annotations

import os
import shutil

import numpy as np

from f4bif.errors import CaseError
from f4bif.files import atomic_path, write_text


class Checkpoint:
    """`<result stem>.chunks/`: `key.txt` (what run the chunks belong to) and `chunk_NNNNNN.npz`."""

    def __init__(self, result_path: str, key: str, *, resume: bool):
        self.dir = os.path.splitext(os.fspath(result_path))[0] + ".chunks"
        self.key = key
        kfile = os.path.join(self.dir, "key.txt")
        if os.path.isdir(self.dir) and resume:
            old = open(kfile, encoding="utf-8").read() if os.path.isfile(kfile) else ""
            if old != key:
                raise CaseError("the checkpoint belongs to another run (case, settings or samples changed); "
                                "run without --resume to start again", file=self.dir)
        elif os.path.isdir(self.dir):
            shutil.rmtree(self.dir)
        self._kfile = kfile

    def _path(self, i: int) -> str:
        return os.path.join(self.dir, f"chunk_{i:06d}.npz")

    def done(self) -> list[int]:
        """Indices of the chunks stored."""
        if not os.path.isdir(self.dir):
            return []
        return sorted(int(f[6:12]) for f in os.listdir(self.dir) if f.startswith("chunk_") and f.endswith(".npz"))

    def append(self, i: int, arrays: dict[str, np.ndarray]) -> None:
        """Store chunk i (numeric and string arrays; strings are kept as unicode)."""
        if not os.path.isfile(self._kfile):
            write_text(self._kfile, self.key)
        out = {k: (np.asarray(v).astype(str) if np.asarray(v).dtype == object else np.asarray(v))
               for k, v in arrays.items()}
        with atomic_path(self._path(i), suffix=".npz") as tmp, open(tmp, "wb") as fh:
            np.savez(fh, **out)

    def load(self, i: int) -> dict[str, np.ndarray]:
        with np.load(self._path(i), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}

    def remove(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)
