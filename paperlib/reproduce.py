"""Execute the notebooks in order with papermill and normalise their metadata.

Usage (from the repository root, inside the venv)::

    python -m paperlib.reproduce            # every notebooks/[0-9][0-9]_*.ipynb, in order
    python -m paperlib.reproduce 02 03      # a subset, selected by number prefix (or file name)
    python -m paperlib.reproduce --list     # show what would run
    make reproduce NB=02                    # the same through make

Each notebook is executed with the ``python3`` kernel (the venv's interpreter: jupyter_client
substitutes ``sys.executable``), working directory ``notebooks/``, no parameters injected.

**Two lanes.** Up to :data:`LANES` notebooks run at the same time, each in its own process
and kernel, with one BLAS thread each; notebook 07, which reads the records of 03-05, starts
after them (:data:`DEPENDS`).

**Each design once.** The kernels share a design store (:mod:`paperlib.synthesis.store`,
``build/reproduce/designs/``, emptied at the start of every run): a design that two notebooks
need (notebook 07 repeats the default reading's designs of 03-05) is computed once in the run.

**The run is staged, then published at once.** Notebooks are executed into
``build/reproduce/notebooks/`` and write their figures, figure data and ``results.json``
into ``build/reproduce/figures/`` (the kernels get :data:`paperlib.paths.OUTPUT_ENV`). A full
run starts that folder empty, so every published number is computed in this run; a subset
(``NB=02``) starts it as a copy of the committed ``figures/``. Only when every selected
notebook succeeded are the notebooks, ``figures/`` and the README's paper-vs-ours table
replaced, in one step with SIGINT and SIGTERM held back: a failed or interrupted run leaves
every committed file untouched (the failed notebook is kept in ``build/failed/``). Then
:func:`normalise_notebook` has removed the volatile metadata that papermill and nbclient add,
so that two runs give byte-identical files and ``git status`` stays clean.

**What the run reproduces keeps its bytes.** The designs move between machines by about
3e-5 (:data:`paperlib.results.SPREAD`), so figure data stored to 6 digits change in their last
digits on another machine although no result changed. A committed figure (data and pictures),
``results.json`` or notebook that this run reproduces within the stale check's tolerances
(:func:`paperlib.stale.reproduces`, :func:`paperlib.stale.notebook_reproduces`: checked cells'
text identical) is therefore kept as it is, and the run lists the kept files whose bytes it
would have changed;
``--rewrite-all`` (``make reproduce REWRITE=1``) writes every file of the run instead.

``MPLBACKEND`` and ``PYTHONWARNINGS`` are removed from the kernels' environment (the first
hides inline figures, the second can kill kernels); ``MPLCONFIGDIR`` is set to the repository's
``.mplconfig/`` and the font cache is built before the first kernel starts, so no "building the
font cache" message lands in a notebook.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from .paths import (BUILD_DIR, FIGURES_DIR, NOTEBOOKS_DIR, OUTPUT_ENV, README_PATH, REPO_ROOT,
                    STORE_ENV)
from .validate import check_int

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
#: Tag of a code cell whose outputs change with every run (wall times): its outputs are
#: removed from the published notebook, so they never change the repository; they are shown
#: when the notebook is run.
VOLATILE_OUTPUT_TAG = "volatile-output"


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
    *every* cell (markdown too) ``metadata.papermill`` and ``metadata.execution``; adjacent
    stream outputs of a code cell are merged (their split depends on timing). Kept: tags,
    the rest of ``metadata.papermill`` (parameters, version), kernelspec, language_info, outputs
    and execution counts, except the outputs of code cells tagged :data:`VOLATILE_OUTPUT_TAG`,
    which are removed (their execution count stays). ``kernelspec.name`` is set to ``python3``.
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
        if cell.cell_type == "code":
            changed = _coalesce_streams(cell) or changed
            changed = _drop_volatile_outputs(cell) or changed
    return changed


def _drop_volatile_outputs(cell) -> bool:
    """Empty the outputs of a code cell tagged :data:`VOLATILE_OUTPUT_TAG`; True if it changed."""
    if VOLATILE_OUTPUT_TAG not in cell.metadata.get("tags", []) or not cell.get("outputs"):
        return False
    cell["outputs"] = []
    return True


def _coalesce_streams(cell) -> bool:
    """Merge adjacent stream outputs of the same name (stdout, stderr) into one.

    How the kernel splits printed text into messages depends on timing (a loaded machine
    sends one print as two); the merged text does not. Returns True if the cell changed.
    """
    merged: list = []
    for out in cell.get("outputs", []):
        prev = merged[-1] if merged else None
        if (out.get("output_type") == "stream" and prev is not None
                and prev.get("output_type") == "stream" and prev.get("name") == out.get("name")):
            prev["text"] = _text(prev["text"]) + _text(out["text"])
            continue
        merged.append(out)
    if len(merged) == len(cell.get("outputs", [])):
        return False
    cell["outputs"] = merged
    return True


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else value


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
    # one BLAS thread per kernel and worker: lanes and sweep workers already fill the cores
    # (measured in the performance issue: 2 BLAS threads under load made small LAPACK calls
    # 10x slower; one thread against two changed no result)
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    # Sets MPLCONFIGDIR (inherited by kernels) and builds the font cache once, here.
    import paperlib.figures  # noqa: F401
    import matplotlib.font_manager  # noqa: F401
    return removed


def kernel_python() -> str:
    """Interpreter that the ``python3`` kernel will run (for the log)."""
    from jupyter_client.kernelspec import KernelSpecManager

    argv = KernelSpecManager().get_kernel_spec(KERNEL_NAME).argv
    return sys.executable if argv and argv[0] in ("python", "python3", "{python}") else argv[0]


@dataclass(frozen=True)
class Layout:
    """The folders one reproduce run reads and writes (the repository's by default)."""

    notebooks: Path = NOTEBOOKS_DIR
    figures: Path = FIGURES_DIR
    readme: Path = README_PATH
    build: Path = BUILD_DIR

    @property
    def stage(self) -> Path:
        """Staging folder of the run (``build/reproduce``)."""
        return self.build / "reproduce"

    @property
    def failed(self) -> Path:
        """Where the partial copy of a failed notebook is kept."""
        return self.build / "failed"


def run_notebook(path: Path, out: Path, failed_dir: Path) -> float:
    """Execute ``path`` with papermill into ``out``, normalise it, return the wall time [s].

    The committed notebook is not touched. On failure the partial copy is moved to
    ``failed_dir`` and the exception re-raised.
    """
    import papermill

    path, out = Path(path), Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        papermill.execute_notebook(
            str(path), str(out), kernel_name=KERNEL_NAME, cwd=str(path.parent),
            progress_bar=False, log_output=False, report_mode=False,
        )
    except BaseException:
        if out.exists() and out.stat().st_size:
            failed_dir.mkdir(parents=True, exist_ok=True)
            failed = failed_dir / path.name
            shutil.move(str(out), failed)
            normalise_notebook(failed)
            print(f"  failed copy kept in {_shown(failed)}", flush=True)
        out.unlink(missing_ok=True)
        raise
    elapsed = time.perf_counter() - start
    normalise_notebook(out)
    return elapsed


def _shown(path: Path) -> str:
    try:
        return str(path.relative_to(REPO_ROOT))
    except ValueError:
        return str(path)


def _replace_bytes(target: Path, payload: bytes) -> bool:
    """Replace ``target`` by ``payload`` through a temporary file and a rename."""
    if target.exists() and target.read_bytes() == payload:
        return False
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_bytes(payload)
    os.replace(tmp, target)
    return True


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back (delivered on exit) so a publish cannot be cut short."""
    held = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def prepare_stage(layout: Layout, full: bool) -> None:
    """Empty the staging folder; for a subset run, seed its figures with the committed ones."""
    shutil.rmtree(layout.stage, ignore_errors=True)
    (layout.stage / "notebooks").mkdir(parents=True)
    if full or not layout.figures.is_dir():
        (layout.stage / "figures").mkdir()
    else:
        shutil.copytree(layout.figures, layout.stage / "figures")


def publish(layout: Layout, notebooks: Sequence[Path], keep_reproduced: bool = True
            ) -> tuple[list[str], list[str]]:
    """Replace the notebooks, ``figures/`` and the README table by the staged run.

    Everything is computed and checked first (the README's markers included), then written
    with signals held; ``figures/`` ends up holding exactly the staged files. With
    ``keep_reproduced`` a committed file that the run reproduces keeps its bytes
    (:func:`_reproduced`), so a run on another machine rewrites only what changed beyond
    the spread between environments. Returns the changed paths and the kept ones whose
    bytes the run would have changed.

    Raises
    ------
    ValueError
        If the README lacks its table markers (nothing is written).
    """
    from .results import RESULTS_NAME, readme_text

    staged_figures = layout.stage / "figures"
    staged = {nb: layout.stage / "notebooks" / nb.name for nb in notebooks}
    # hidden files (the record's lock, temporary files) are the run's, not the record's
    staged.update({layout.figures / f.name: f for f in sorted(staged_figures.iterdir())
                   if f.is_file() and not f.name.startswith(".")})
    kept = _reproduced(layout, staged, notebooks) if keep_reproduced else set()
    kept_differing = sorted(_shown(t) for t in kept if t.read_bytes() != staged[t].read_bytes())
    writes = {target: (target if target in kept else source).read_bytes()
              for target, source in staged.items()}
    results = layout.figures / RESULTS_NAME
    if results in writes:
        import json

        text = layout.readme.read_text()
        writes[layout.readme] = readme_text(text, json.loads(writes[results])).encode()
    removals = [f for f in sorted(layout.figures.glob("*"))
                if f.is_file() and f not in writes] if layout.figures.is_dir() else []
    changed = []
    with _signals_held():
        for target, payload in writes.items():
            if _replace_bytes(target, payload):
                changed.append(_shown(target))
        for f in removals:
            f.unlink()
            changed.append(_shown(f) + " (removed)")
    shutil.rmtree(layout.stage, ignore_errors=True)
    return changed, kept_differing


def _reproduced(layout: Layout, staged: dict[Path, Path], notebooks: Sequence[Path]
                ) -> set[Path]:
    """The committed files of ``staged`` (target -> staged file) that this run reproduces.

    A figure (its data, SVG and PNG, one stem) is reproduced when each of its data files is
    (:func:`paperlib.stale.reproduces`: the stale check's tolerances); ``results.json`` the
    same way; a notebook when :func:`paperlib.stale.notebook_reproduces` holds and every
    figure it makes (its number prefix) is reproduced. Byte-identical files count too.
    """
    from .stale import notebook_reproduces, reproduces

    present = {t: s for t, s in staged.items() if t.exists()}
    data = [t for t in staged if t.suffix in (".csv", ".json") and t.parent == layout.figures]
    bad = {t.stem for t in data if t not in present or not reproduces(t, present[t])}
    good = {t.stem for t in data} - bad
    kept = {t for t in present if t.parent == layout.figures and t.stem in good}
    for nb in notebooks:
        own = [t for t in staged if t.parent == layout.figures and t.name[:2] == _prefix(nb)]
        if nb in present and all(t in kept for t in own) and \
                notebook_reproduces(nb, present[nb]):
            kept.add(nb)
    return kept


#: Notebooks that read other notebooks' records (07 reads the results of 03-05): started only
#: after those have finished in the same run.
DEPENDS: dict[str, tuple[str, ...]] = {"07": ("03", "04", "05")}
#: Notebooks executed at the same time (the reference machine has 2 cores).
LANES = 2
#: Time budgets of ``make reproduce`` on a quiet 2-core machine with a ready venv [s]
#: (the performance issue): notebooks 01-07 together, each notebook added later on its own
#: (its wall time inside the run), and the whole run. ``tests/benchmark_speed.py`` prints
#: every measured time beside its budget; nothing enforces them at run time.
BUDGET_CORE = 60.0
BUDGETS: dict[str, float] = {"08": 45.0, "09": 30.0}
BUDGET_TOTAL = 120.0


def _prefix(nb: Path) -> str:
    return nb.name[:2]


def _order(notebooks: Sequence[Path]) -> list[Path]:
    """Start order: what other notebooks wait for first (the critical path), in reverse
    number order (05, the longest, before 04 and 03), then the rest in number order."""
    blockers = {d for deps in DEPENDS.values() for d in deps}
    first = sorted((nb for nb in notebooks if _prefix(nb) in blockers), key=_prefix, reverse=True)
    return first + [nb for nb in notebooks if nb not in first]


def _ready(nb: Path, pending: Sequence[Path], running: Iterable[Path]) -> bool:
    waiting = {_prefix(x) for x in [*pending, *running]}
    return not waiting & set(DEPENDS.get(_prefix(nb), ()))


def _execute_in_subprocess(nb: Path, out: Path, failed_dir: Path) -> subprocess.Popen:
    """Start ``python -m paperlib.reproduce --execute NB OUT FAILED`` (one kernel per lane).

    Its output goes to ``<out>.log`` (a file, not a pipe: a pipe read only at the end could
    fill and block the child).
    """
    cmd = [sys.executable, "-m", "paperlib.reproduce", "--execute", str(nb), str(out),
           str(failed_dir)]
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.with_suffix(".log"), "w") as log:
        return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)


def reproduce(notebooks: Sequence[Path], layout: Layout = Layout(), full: bool = True,
              lanes: int = LANES, keep_reproduced: bool = True) -> int:
    """Run ``notebooks`` into the staging folder and publish them if all succeed.

    Up to ``lanes`` notebooks run at once, each in its own process and kernel, in the order
    of :func:`_order`; a notebook of :data:`DEPENDS` starts only after the notebooks it reads
    have finished. Records of notebooks running at the same time are merged under a file
    lock (:mod:`paperlib.results`).

    Parameters
    ----------
    notebooks : sequence of pathlib.Path
        The notebooks to run.
    layout : Layout
        Folders to read and write (the repository's by default).
    full : bool
        Every notebook is selected: the staged figures start empty and ``figures/`` ends up
        holding exactly this run's output.
    lanes : int
        Notebooks run at the same time (1 for one after another).
    keep_reproduced : bool
        Keep the bytes of every committed file that the run reproduces (see :func:`publish`);
        False writes every file of the run.

    Returns
    -------
    int
        0 on success, 1 if a notebook failed (nothing published).

    Raises
    ------
    ValueError
        If ``lanes`` is not an integer in [1, 16] (before anything is run).

    Examples
    --------
    >>> reproduce(discover(["02"]), full=False)  # doctest: +SKIP
    0
    """
    check_int("lanes", lanes, 1, 16)
    prepare_stage(layout, full)
    os.environ[OUTPUT_ENV] = str(layout.stage / "figures")
    # designs computed once per run and shared by the notebooks (emptied with the stage)
    os.environ[STORE_ENV] = str(layout.stage / "designs")
    total = time.perf_counter()
    pending, running = _order(notebooks), {}
    failed = None
    try:
        while (pending or running) and failed is None:
            for nb in [nb for nb in pending if _ready(nb, pending, running)]:
                if len(running) >= lanes:
                    break
                pending.remove(nb)
                print(f"running {_shown(nb)} ...", flush=True)
                running[nb] = (_execute_in_subprocess(
                    nb, layout.stage / "notebooks" / nb.name, layout.failed), time.perf_counter())
            time.sleep(0.1)
            for nb, (proc, start) in list(running.items()):
                if proc.poll() is None:
                    continue
                del running[nb]
                log = (layout.stage / "notebooks" / nb.name).with_suffix(".log")
                text = log.read_text() if log.exists() else ""
                if proc.returncode != 0:
                    failed = (nb, text.strip().splitlines()[-1] if text.strip() else "")
                    break
                print(f"done    {_shown(nb)} in {time.perf_counter() - start:.1f} s", flush=True)
    finally:
        for proc, _ in running.values():
            proc.terminate()
            proc.wait()
    if failed is not None:
        print(f"FAILED {_shown(failed[0])}: {failed[1]}", file=sys.stderr, flush=True)
        print("nothing published: the committed notebooks, figures/ and README are "
              "unchanged", file=sys.stderr, flush=True)
        return 1
    print(f"all {len(notebooks)} notebook(s) in {time.perf_counter() - total:.1f} s "
          f"({lanes} lane(s))")
    changed, kept = publish(layout, notebooks, keep_reproduced)
    print(f"published: {len(changed)} file(s) changed" + "".join(f"\n  {c}" for c in changed))
    if kept:
        print(f"kept: {len(kept)} committed file(s) whose bytes this run changed only within the "
              "stale check's tolerances (paperlib.stale; --rewrite-all writes them)"
              + "".join(f"\n  {k}" for k in kept))
    return 0


def _execute_main(args: Sequence[str]) -> int:
    """``--execute NB OUT FAILED_DIR``: one notebook, in this process (a lane of reproduce)."""
    nb, out, failed_dir = (Path(a) for a in args)
    try:
        run_notebook(nb, out, failed_dir)
    except Exception as exc:  # papermill.PapermillExecutionError and kernel failures
        message = str(exc).strip().splitlines()[-1] if str(exc).strip() else ""
        print(f"{type(exc).__name__}: {message}", flush=True)
        return 1
    return 0


def main(argv: Iterable[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paperlib.reproduce", description=__doc__.split("\n")[0])
    parser.add_argument("notebooks", nargs="*",
                        help="subset by number prefix (02), stem or file name; default: all")
    parser.add_argument("--list", action="store_true", help="list the selected notebooks and exit")
    parser.add_argument("--normalise-only", action="store_true",
                        help="do not execute; only normalise the selected notebooks' metadata")
    parser.add_argument("--lanes", type=int, default=LANES,
                        help=f"notebooks run at the same time (default {LANES})")
    parser.add_argument("--rewrite-all", action="store_true",
                        help="write every file of the run, also those that reproduce the "
                             "committed ones within the stale check's tolerances")
    parser.add_argument("--execute", nargs=3, metavar=("NB", "OUT", "FAILED_DIR"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(list(argv) if argv is not None else None)
    if args.execute:
        return _execute_main(args.execute)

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
            print(_shown(nb))
        return 0
    if args.normalise_only:
        for nb in notebooks:
            state = "normalised" if normalise_notebook(nb) else "unchanged"
            print(f"{_shown(nb)}: {state}")
        return 0

    removed = prepare_environment()
    if removed:
        print(f"not passed to kernels: {', '.join(removed)}")
    print(f"kernel {KERNEL_NAME}: {kernel_python()}")
    try:
        return reproduce(notebooks, full=not args.notebooks, lanes=args.lanes,
                         keep_reproduced=not args.rewrite_all)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
