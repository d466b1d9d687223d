"""Execute the notebooks in order with papermill and normalise their metadata.

Usage (from the repository root, inside the venv)::

    python -m paperlib.reproduce            # every notebooks/[0-9][0-9]_*.ipynb, in order
    python -m paperlib.reproduce 02 03      # a subset, selected by number prefix (or file name)
    python -m paperlib.reproduce --list     # show what would run
    make reproduce NB=02                    # the same through make

Each notebook is executed with the ``python3`` kernel (the venv's interpreter: jupyter_client
substitutes ``sys.executable``), working directory ``notebooks/``, no parameters injected. The
result is written to a temporary file in ``build/tmp/``; only after a successful run is the
notebook replaced (so a failed run leaves the committed notebook untouched and keeps the
failed copy in ``build/failed/`` for inspection). Then :func:`normalise_notebook` removes the
volatile metadata that papermill and nbclient add, so that two runs give byte-identical files
and ``git status`` stays clean.

``MPLBACKEND`` and ``PYTHONWARNINGS`` are removed from the kernels' environment (the first
hides inline figures, the second can kill kernels); ``MPLCONFIGDIR`` is set to the repository's
``.mplconfig/`` and the font cache is built before the first kernel starts, so no "building the
font cache" message lands in a notebook.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

REPO_ROOT: Path = Path(__file__).resolve().parent.parent
NOTEBOOKS_DIR: Path = REPO_ROOT / "notebooks"
FAILED_DIR: Path = REPO_ROOT / "build" / "failed"
TMP_DIR: Path = REPO_ROOT / "build" / "tmp"
KERNEL_NAME = "python3"
PATTERN = "[0-9][0-9]_*.ipynb"

#: Environment variables never passed to kernels.
BLOCKED_ENV = ("MPLBACKEND", "PYTHONWARNINGS")

#: Volatile keys of ``metadata.papermill`` in the notebook (timing, machine-specific paths).
NOTEBOOK_PAPERMILL_VOLATILE = ("start_time", "end_time", "duration", "exception",
                               "input_path", "output_path")
#: Keys removed from every cell's metadata: ``papermill`` (start/end/duration/status/exception)
#: and nbclient's ``execution`` timestamps (``iopub.*``, ``shell.execute_reply``).
CELL_VOLATILE = ("papermill", "execution")


def discover(selection: Sequence[str] = (), notebooks_dir: Path = NOTEBOOKS_DIR) -> list[Path]:
    """Notebooks matching ``[0-9][0-9]_*.ipynb`` in name order, optionally filtered.

    ``selection`` items match a notebook by number prefix (``"02"``), by stem
    (``"02_weights"``) or by file name; an item matching nothing raises ValueError.
    """
    all_nbs = sorted(notebooks_dir.glob(PATTERN))
    if not selection:
        return all_nbs
    chosen: list[Path] = []
    for item in selection:
        key = Path(item).name
        hits = [nb for nb in all_nbs
                if nb.name == key or nb.stem == key or nb.name.startswith(f"{key}_")]
        if not hits:
            names = ", ".join(nb.name for nb in all_nbs) or "none"
            raise ValueError(f"no notebook matches {item!r} (available: {names})")
        chosen.extend(h for h in hits if h not in chosen)
    return sorted(chosen)


def normalise(nb) -> bool:
    """Remove volatile metadata from the notebook node ``nb`` in place; True if it changed.

    Removed: ``metadata.papermill`` timing/paths (:data:`NOTEBOOK_PAPERMILL_VOLATILE`), and in
    *every* cell (markdown too) ``metadata.papermill`` and ``metadata.execution``. Kept: tags,
    the rest of ``metadata.papermill`` (parameters, version), kernelspec, language_info, outputs
    and execution counts. ``kernelspec.name`` is set to ``python3``.
    """
    changed = False
    pm = nb.metadata.get("papermill")
    if pm is not None:
        for key in NOTEBOOK_PAPERMILL_VOLATILE:
            if key in pm:
                del pm[key]
                changed = True
    ks = nb.metadata.get("kernelspec")
    if ks is not None and ks.get("name") != KERNEL_NAME:
        ks["name"] = KERNEL_NAME
        changed = True
    for cell in nb.cells:
        for key in CELL_VOLATILE:
            if key in cell.metadata:
                del cell.metadata[key]
                changed = True
    return changed


def normalise_notebook(path: Path) -> bool:
    """Normalise the notebook file at ``path`` (see :func:`normalise`); rewrite if changed.

    The file is always re-serialised by nbformat (sorted keys, indent 1, trailing newline), so
    the bytes depend only on the content.
    """
    import nbformat

    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    changed = normalise(nb)
    text = nbformat.writes(nb) + "\n"
    old = path.read_text(encoding="utf-8")
    if text != old:
        path.write_text(text, encoding="utf-8")
        return True
    return changed


def prepare_environment() -> list[str]:
    """Make the kernels' environment reproducible; return the names of removed variables."""
    removed = [name for name in BLOCKED_ENV if os.environ.pop(name, None) is not None]
    # Sets MPLCONFIGDIR (inherited by kernels) and builds the font cache once, here.
    import paperlib.figures  # noqa: F401
    import matplotlib.font_manager  # noqa: F401
    return removed


def kernel_python() -> str:
    """Interpreter that the ``python3`` kernel will run (for the log)."""
    from jupyter_client.kernelspec import KernelSpecManager

    argv = KernelSpecManager().get_kernel_spec(KERNEL_NAME).argv
    return sys.executable if argv and argv[0] in ("python", "python3", "{python}") else argv[0]


def run_notebook(path: Path) -> float:
    """Execute ``path`` in place with papermill, normalise it, return the wall time [s]."""
    import papermill

    path = Path(path)
    TMP_DIR.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f"{path.stem}.", suffix=".ipynb", dir=TMP_DIR)
    os.close(fd)
    tmp = Path(tmp_name)
    start = time.perf_counter()
    try:
        papermill.execute_notebook(
            str(path), str(tmp), kernel_name=KERNEL_NAME, cwd=str(path.parent),
            progress_bar=False, log_output=False, report_mode=False,
        )
    except BaseException:
        if tmp.exists() and tmp.stat().st_size:
            FAILED_DIR.mkdir(parents=True, exist_ok=True)
            failed = FAILED_DIR / path.name
            shutil.move(str(tmp), failed)
            normalise_notebook(failed)
            print(f"  failed copy kept in {failed.relative_to(REPO_ROOT)}", flush=True)
        tmp.unlink(missing_ok=True)
        raise
    elapsed = time.perf_counter() - start
    normalise_notebook(tmp)
    payload = tmp.read_bytes()
    if not path.exists() or path.read_bytes() != payload:
        path.write_bytes(payload)  # keeps the file's mode and inode
    tmp.unlink()
    return elapsed


def main(argv: Iterable[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paperlib.reproduce", description=__doc__.split("\n")[0])
    parser.add_argument("notebooks", nargs="*",
                        help="subset by number prefix (02), stem or file name; default: all")
    parser.add_argument("--list", action="store_true", help="list the selected notebooks and exit")
    parser.add_argument("--normalise-only", action="store_true",
                        help="do not execute; only normalise the selected notebooks' metadata")
    args = parser.parse_args(list(argv) if argv is not None else None)

    try:
        notebooks = discover(args.notebooks)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not notebooks:
        print(f"no notebooks matching notebooks/{PATTERN}: nothing to do")
        return 0
    if args.list:
        for nb in notebooks:
            print(nb.relative_to(REPO_ROOT))
        return 0
    if args.normalise_only:
        for nb in notebooks:
            state = "normalised" if normalise_notebook(nb) else "unchanged"
            print(f"{nb.relative_to(REPO_ROOT)}: {state}")
        return 0

    removed = prepare_environment()
    if removed:
        print(f"not passed to kernels: {', '.join(removed)}")
    print(f"kernel {KERNEL_NAME}: {kernel_python()}")
    total = time.perf_counter()
    times: list[tuple[Path, float]] = []
    for i, nb in enumerate(notebooks, 1):
        rel = nb.relative_to(REPO_ROOT)
        print(f"[{i}/{len(notebooks)}] running {rel} ...", flush=True)
        try:
            elapsed = run_notebook(nb)
        except Exception as exc:  # papermill.PapermillExecutionError and kernel failures
            print(f"[{i}/{len(notebooks)}] FAILED {rel}: {type(exc).__name__}: "
                  f"{str(exc).strip().splitlines()[-1] if str(exc).strip() else ''}",
                  file=sys.stderr, flush=True)
            return 1
        times.append((rel, elapsed))
        print(f"[{i}/{len(notebooks)}] done    {rel} in {elapsed:.1f} s", flush=True)
    print(f"all {len(times)} notebook(s) in {time.perf_counter() - total:.1f} s")
    from .results import RESULTS_PATH, update_readme
    if RESULTS_PATH.exists():
        state = "updated" if update_readme() else "unchanged"
        print(f"README paper-vs-ours table {state} from {RESULTS_PATH.relative_to(REPO_ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
