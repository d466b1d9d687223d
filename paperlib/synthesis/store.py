"""A content-addressed store of designs on disk, so one run computes each design once.

Notebooks of one run often need the same design: the reading search of notebook 07 repeats
the default reading's designs of notebooks 03-05, later notebooks start from the final
controller of notebook 06 or from the Pareto sweep of notebook 04. A :class:`DesignStore`
keeps every verified :class:`~paperlib.synthesis.records.Design` under a key that is the
SHA-256 of everything the design depends on:

- the plant's matrices (their bytes), its signal names, ``nmeas`` and ``ncon``;
- the problem (channels, objective weights, Lyapunov scale, cap: the internal ``_Spec``);
- every numerical option (:class:`~paperlib.synthesis.options.SynthesisOptions`);
- the source code of the engine (this subpackage and :mod:`paperlib.norms`), so a changed
  engine never reads an old design.

Equal keys mean equal inputs to a deterministic computation, so a design read from the
store is the design the call would compute (tested), except its ``wall_time`` and
``solve_time``, which are those of the run that computed it. Failed designs are not stored.
The scaling probes (:mod:`paperlib.synthesis.scaling`) are stored too, under their own key,
so the workers of a sweep and the notebooks of a run solve a shared probe once.

The store is an object its caller owns (``Synthesizer(store=...)``), a folder on disk that
several processes may share (files are written atomically). ``make reproduce`` and
``make test`` name a folder inside the git-ignored ``build/`` through :data:`STORE_ENV`,
empty at the start of each run, so every design is still computed in that run; without the
variable no store is used.

Examples
--------
>>> import tempfile
>>> store = DesignStore(tempfile.mkdtemp())
>>> store.count()
0
"""
from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from ..paths import REPO_ROOT, STORE_ENV
from .records import Design

__all__ = ["DesignStore", "STORE_ENV", "pack_statespace", "unpack_statespace"]

#: Source files whose code a stored design depends on (relative to the ``paperlib`` package).
_ENGINE_SOURCES = ("norms.py", "synthesis")


def pack_statespace(sys: Any) -> Any:
    """Picklable form of a StateSpace (python-control's own cannot be pickled).

    Anything that is not a StateSpace is returned as ``("raw", sys)``.

    Examples
    --------
    >>> K = ct.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]], name="K")
    >>> unpack_statespace(pack_statespace(K)).C.tolist()
    [[2.0]]
    """
    if not isinstance(sys, ct.StateSpace):
        return ("raw", sys)
    return (np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D),
            list(sys.input_labels), list(sys.output_labels), sys.name)


def unpack_statespace(packed: tuple) -> Any:
    """Inverse of :func:`pack_statespace`."""
    if isinstance(packed[0], str):   # ("raw", obj)
        return packed[1]
    A, B, C, D, inputs, outputs, name = packed
    return ct.ss(A, B, C, D, inputs=inputs, outputs=outputs, name=name)


def _engine_digest() -> bytes:
    """SHA-256 of the engine's source files (computed per call: no module-level cache)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for entry in _ENGINE_SOURCES:
        path = root / entry
        files = sorted(path.glob("*.py")) if path.is_dir() else [path]
        for f in files:
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.digest()


class DesignStore:
    """Designs on disk under the hash of their inputs (see the module docstring).

    Parameters
    ----------
    folder : str or pathlib.Path
        Folder of the store (created on the first write).

    Raises
    ------
    TypeError
        If ``folder`` is not a path.

    Examples
    --------
    >>> import tempfile
    >>> DesignStore(tempfile.mkdtemp()).load("0" * 64) is None
    True
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        if not isinstance(folder, (str, os.PathLike)):
            raise TypeError(f"folder must be a path, got {type(folder).__name__}")
        self.folder = Path(folder)
        self._engine = _engine_digest()

    @classmethod
    def from_environment(cls) -> DesignStore | None:
        """The store named by ``$PAPERLIB_DESIGN_STORE``, or None if it is unset or empty.

        A relative folder is taken from the repository root (notebook kernels run inside
        ``notebooks/``), as :func:`paperlib.paths.output_dir` does.
        """
        value = os.environ.get(STORE_ENV, "").strip()
        if not value:
            return None
        path = Path(value)
        return cls(path if path.is_absolute() else REPO_ROOT / path)

    def key(self, P: ct.StateSpace, nmeas: int, ncon: int, spec: Any, opts: Any) -> str:
        """Hex SHA-256 of a design's inputs (plant, dimensions, problem, options, engine)."""
        h = hashlib.sha256(self._engine)
        for M in (P.A, P.B, P.C, P.D):
            arr = np.ascontiguousarray(M, dtype=float)
            h.update(repr(arr.shape).encode())
            h.update(arr.tobytes())
        h.update(repr((list(P.input_labels), list(P.output_labels), P.name, int(nmeas),
                       int(ncon), spec, opts)).encode())
        return h.hexdigest()

    def _path(self, key: str, kind: str = "design") -> Path:
        return self.folder / f"{key}.{kind}.pickle"

    def _write(self, path: Path, obj: Any) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_bytes(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))
        os.replace(tmp, path)   # atomic: a reader sees no file or the whole file

    def _probe_path(self, probe_key: bytes) -> Path:
        return self._path(hashlib.sha256(self._engine + probe_key).hexdigest(), "probe")

    def load_probe(self, probe_key: bytes) -> tuple | None:
        """The stored scaling probe (level factor, Lyapunov transform) of ``probe_key``."""
        path = self._probe_path(probe_key)
        return pickle.loads(path.read_bytes()) if path.exists() else None

    def save_probe(self, probe_key: bytes, probe: tuple) -> None:
        """Store a scaling probe (:func:`paperlib.synthesis.scaling._scaled_by_probe`)."""
        self._write(self._probe_path(probe_key), probe)

    def load(self, key: str) -> Design | None:
        """The stored design of ``key``, or None if there is none."""
        path = self._path(key)
        if not path.exists():
            return None
        fields = pickle.loads(path.read_bytes())
        return dataclasses.replace(fields, K=unpack_statespace(fields.K),
                                   closed_loop=unpack_statespace(fields.closed_loop))

    def save(self, key: str, design: Design) -> None:
        """Store ``design`` under ``key`` (atomic: a reader sees the old file or the new)."""
        plain = dataclasses.replace(design, K=pack_statespace(design.K),
                                    closed_loop=pack_statespace(design.closed_loop))
        self._write(self._path(key), plain)

    def count(self, kind: str = "design") -> int:
        """Number of stored designs (``kind="probe"``: of stored scaling probes)."""
        if not self.folder.exists():
            return 0
        return len(list(self.folder.glob(f"*.{kind}.pickle")))
