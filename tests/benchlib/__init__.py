"""Benchmark library of published plants (COMPleib) with independently computed references.

Data files (this directory):

* ``plants.json``      -- the plants (see :mod:`tests.benchlib.convert_compleib`);
* ``references.json``  -- H-inf and H2 references made by :mod:`tests.benchlib.make_references`
  (SLICOT Riccati synthesis on a regularized plant, verified on the original plant with the
  norms of :mod:`tests.benchlib.norms`, which do not use paperlib).

A *problem* is a (plant, kind) pair, kind ``"hinf"`` or ``"h2"``, whose reference exists.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PLANTS_FILE = HERE / "plants.json"
REFERENCES_FILE = HERE / "references.json"
MATRICES = ("A", "B1", "B", "C1", "C", "D11", "D12", "D21")


@dataclass(frozen=True)
class Plant:
    name: str
    source: str
    original_source: str
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray

    @property
    def nx(self) -> int:
        return self.A.shape[0]

    @property
    def nw(self) -> int:
        return self.B1.shape[1]

    @property
    def nu(self) -> int:
        return self.B2.shape[1]

    @property
    def nz(self) -> int:
        return self.C1.shape[0]

    @property
    def ny(self) -> int:
        return self.C2.shape[0]

    def blocks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of the generalized plant, inputs [w; u], outputs [z; y]."""
        B = np.hstack([self.B1, self.B2])
        C = np.vstack([self.C1, self.C2])
        D = np.block([[self.D11, self.D12], [self.D21, np.zeros((self.ny, self.nu))]])
        return self.A, B, C, D

    def statespace(self):
        """python-control StateSpace of the generalized plant (inputs [w; u], outputs [z; y])."""
        import control as ct
        return ct.ss(*self.blocks())


def _plant(d: dict) -> Plant:
    m = {k: np.array(d["matrices"][k], dtype=float) for k in MATRICES}
    dims = d["dims"]
    shapes = {"A": (dims["nx"], dims["nx"]), "B1": (dims["nx"], dims["nw"]),
              "B": (dims["nx"], dims["nu"]), "C1": (dims["nz"], dims["nx"]),
              "C": (dims["ny"], dims["nx"]), "D11": (dims["nz"], dims["nw"]),
              "D12": (dims["nz"], dims["nu"]), "D21": (dims["ny"], dims["nw"])}
    for k, s in shapes.items():
        m[k] = m[k].reshape(s)
    return Plant(d["name"], d["source"], d.get("original_source", ""), m["A"], m["B1"],
                 m["B"], m["C1"], m["C"], m["D11"], m["D12"], m["D21"])


@lru_cache(maxsize=1)
def _plants_doc() -> dict:
    return json.loads(PLANTS_FILE.read_text())


def plants_doc() -> dict:
    return _plants_doc()


def load_plants() -> dict[str, Plant]:
    """All plants of plants.json by name, in file order."""
    return {d["name"]: _plant(d) for d in _plants_doc()["plants"]}


def load_references() -> dict:
    """references.json as a dict (``problems``: list of reference records)."""
    return json.loads(REFERENCES_FILE.read_text())


def problems(max_states: int | None = None, only: str | None = None,
             kinds: tuple[str, ...] = ("hinf", "h2")) -> list[dict]:
    """Reference records with a verified reference value, filtered."""
    out = []
    for r in load_references()["problems"]:
        if r.get("reference") is None or r["kind"] not in kinds:
            continue
        if max_states is not None and r["nx"] > max_states:
            continue
        if only is not None and r["plant"] not in only.split(","):
            continue
        out.append(r)
    return out
