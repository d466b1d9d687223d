"""Convert an export of COMPleib (``export_compleib.m``) into ``plants.json``.

COMPleib (F. Leibfritz, "COMPleib: COnstrained Matrix-optimization Problem library -- a
collection of test examples for nonlinear semidefinite programs, control system design and
related problems", Tech. report, Univ. Trier, 2004; version 1.1 of COMPleib.m, 09.03.2005)
is distributed as one MATLAB function plus .mat files. Its plants are

    xdot = A x + B1 w + B u,   z = C1 x + D11 w + D12 u,   y = C x + D21 w   (D22 = 0).

How ``plants.json`` was made (the MATLAB file and the .mat files are not in this repository):

1. a public copy of COMPleib 1.1 (GitHub xi1ngang/Hinf-structured-output-Feedback,
   directory COMPlib_r1_1, commit 76873b7; cm6.mat and cm6_is.mat were absent there) was
   evaluated in GNU Octave 7.3 with ``tests/benchlib/export_compleib.m``, which writes every
   example with nx <= 30 as text (%.17g, so the doubles are exact);
2. this script reads that text and the comment block COMPleib.m has above each example
   (the literature source COMPleib cites for it), keeps plants with nx <= MAX_STATES and
   writes plants.json.

Run: python -m tests.benchlib.convert_compleib EXPORT.txt COMPleib.m
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MAX_STATES = 20
LIBRARY = ("COMPleib 1.1 (F. Leibfritz, COMPleib: COnstrained Matrix-optimization Problem "
           "library, Tech. report, Univ. Trier, 2004; COMPleib.m of 09.03.2005)")
NAMES = ("A", "B1", "B", "C1", "C", "D11", "D12", "D21")


def read_export(path: str) -> tuple[list[dict], list[str]]:
    plants, skipped, cur, mat = [], [], None, None
    for line in Path(path).read_text().splitlines():
        t = line.split()
        if not t:
            continue
        if t[0] == "SKIP":
            skipped.append(" ".join(t[1:]))
        elif t[0] == "PLANT":
            cur = {"name": t[1], "matrices": {}}
        elif t[0] == "MATRIX":
            mat = (t[1], int(t[2]), int(t[3]))
            cur["matrices"][mat[0]] = []
        elif t[0] == "END":
            for k, rows in cur["matrices"].items():
                cur["matrices"][k] = rows
            plants.append(cur)
            cur = None
        else:
            cur["matrices"][mat[0]].append([float(v) for v in t])
    return plants, skipped


def comments(mfile: str) -> dict[str, str]:
    """The comment block above each ``if(strmatch('NAME',ex,'exact'))`` of COMPleib.m."""
    lines = Path(mfile).read_text(errors="replace").splitlines()
    out = {}
    for i, line in enumerate(lines):
        m = re.search(r"strmatch\('([A-Za-z0-9_]+)'", line)
        if not m:
            continue
        block, j = [], i - 1
        while j >= 0 and (lines[j].strip().startswith("%") or not lines[j].strip()):
            s = lines[j].strip().lstrip("%").strip()
            if s and not set(s) <= set("-%"):
                block.append(s)
            elif block and set(s) <= set("-%") and s:
                # a dashed line above the text closes the block
                if j < i - 1 and any(lines[k].strip().lstrip("%").strip() for k in range(j + 1, i)):
                    break
            j -= 1
        out[m.group(1)] = " ".join(reversed(block))
    return out


def main(export: str, mfile: str) -> None:
    plants, skipped = read_export(export)
    notes = comments(mfile)
    out = []
    for p in plants:
        M = {k: np.array(p["matrices"][k], dtype=float).reshape(
            len(p["matrices"][k]), -1) for k in NAMES}
        nx, nw, nu = M["A"].shape[0], M["B1"].shape[1], M["B"].shape[1]
        nz, ny = M["C1"].shape[0], M["C"].shape[0]
        if nx > MAX_STATES:
            skipped.append(f"{p['name']} nx {nx} (> {MAX_STATES})")
            continue
        # empty matrices come out of Octave as 0 x k; make every shape explicit
        shapes = {"A": (nx, nx), "B1": (nx, nw), "B": (nx, nu), "C1": (nz, nx),
                  "C": (ny, nx), "D11": (nz, nw), "D12": (nz, nu), "D21": (ny, nw)}
        for k, s in shapes.items():
            if M[k].size == 0:
                M[k] = np.zeros(s)
            assert M[k].shape == s, (p["name"], k, M[k].shape, s)
        out.append({
            "name": p["name"],
            "source": f"{LIBRARY}, example '{p['name']}'",
            "original_source": notes.get(p["name"], ""),
            "dims": {"nx": nx, "nw": nw, "nu": nu, "nz": nz, "ny": ny},
            "matrices": {k: M[k].tolist() for k in NAMES},
        })
    doc = {
        "description": ("Plants xdot = A x + B1 w + B u, z = C1 x + D11 w + D12 u, "
                        "y = C x + D21 w (D22 = 0), from COMPleib; see convert_compleib.py"),
        "library": LIBRARY,
        "copy_used": "github.com/xi1ngang/Hinf-structured-output-Feedback, COMPlib_r1_1/, commit 76873b7",
        "max_states": MAX_STATES,
        "not_included": skipped,
        "plants": out,
    }
    (HERE / "plants.json").write_text(json.dumps(doc, indent=1) + "\n")
    print(f"{len(out)} plants written, {len(skipped)} not included")


if __name__ == "__main__":
    main(*sys.argv[1:3])
