"""Make references.json: H-inf and H2 references by an independent (Riccati) method.

For every plant of plants.json and kind in (hinf, h2):

1. regularize: z is augmented with e_z x and e_z u, w with e_w (state noise) and e_w
   (measurement noise), ``e_z = r max(|C1|, |D12|)``, ``e_w = r max(|B1|, |D21|)``, so that
   D12 has full column rank, D21 full row rank and no invariant zero is on the imaginary
   axis (SLICOT's assumptions); the augmented closed-loop norm bounds the original one;
2. synthesize with SLICOT through slycot, for r in RELS (decreasing): H-inf by bisection on
   gamma with sb10fd (suboptimal controller at given gamma; see :func:`_hinf_tries` for why
   not sb10ad's own gamma iteration), H2 with sb10hd;
3. verify each controller on the ORIGINAL plant with :mod:`tests.benchlib.norms`
   (closed loop written out, eigenvalues for stability, Hamiltonian bisection for H-inf,
   Lyapunov equations for H2 -- SLICOT's own gamma is not used);
4. the reference is the smallest verified achieved norm over all tries: an achievable upper
   bound on the optimum of the original problem. ``settled`` says whether a verified value
   at another r lies within SETTLE_RTOL of it (if not, the value still moves with the
   regularization -- e.g. an infimum not attained, or 0 -- and the reference is only an
   upper bound far from the optimum; the benchmark reports those problems apart).

Plants not stabilizable through u or not detectable through y (PBH test on the unstable
and imaginary-axis modes) get no reference, with the reason recorded; so do H2 problems
with D11 != 0 (finite H2 norm would need D11 + D12 Dk D21 = 0).

Run: python -m tests.benchlib.make_references [--jobs 2] [--only NAME,...]
"""
from __future__ import annotations

import argparse
import datetime
import json
import multiprocessing as mp
import subprocess
import time
import warnings

import numpy as np

from . import HERE, REFERENCES_FILE, Plant, load_plants
from .norms import verify

RELS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
BISECT_RTOL = 1e-4   # not finer: at gamma within 1e-6 of the optimum the controllers were so
                     # ill-conditioned that the closed-loop response was noisy at 1e-4 (NN3)
SETTLE_RTOL = 1e-3
PBH_RTOL = 1e-9


def _unstable_modes_ok(A, M, controllability: bool) -> tuple[bool, list]:
    """PBH test of the modes with Re >= -tol (the ones a controller must move)."""
    ev = np.linalg.eigvals(A)
    n = A.shape[0]
    scale = max(1.0, np.linalg.norm(A, 2))
    bad = []
    for lam in ev:
        if lam.real < -1e-9 * scale:
            continue
        if controllability:
            T = np.hstack([A - lam * np.eye(n), M])
        else:
            T = np.vstack([A - lam * np.eye(n), M])
        s = np.linalg.svd(T, compute_uv=False)
        if s[n - 1] <= PBH_RTOL * max(s[0], 1.0):
            bad.append(complex(lam))
    return (not bad), bad


def regularized(p: Plant, r: float) -> tuple[np.ndarray, ...]:
    """(A, B, C, D, nw_aug, nz_aug) of the regularized plant, inputs [w; wx; wy; u]."""
    nx, nw, nu, nz, ny = p.nx, p.nw, p.nu, p.nz, p.ny
    ez = r * max(np.linalg.norm(p.C1, 2), np.linalg.norm(p.D12, 2), 1e-300)
    ew = r * max(np.linalg.norm(p.B1, 2), np.linalg.norm(p.D21, 2), 1e-300)
    B1 = np.hstack([p.B1, ew * np.eye(nx), np.zeros((nx, ny))])
    D21 = np.hstack([p.D21, np.zeros((ny, nx)), ew * np.eye(ny)])
    C1 = np.vstack([p.C1, ez * np.eye(nx), np.zeros((nu, nx))])
    D12 = np.vstack([p.D12, np.zeros((nx, nu)), ez * np.eye(nu)])
    D11 = np.zeros((nz + nx + nu, nw + nx + ny))
    D11[:nz, :nw] = p.D11
    B = np.hstack([B1, p.B2])
    C = np.vstack([C1, p.C2])
    D = np.block([[D11, D12], [D21, np.zeros((ny, nu))]])
    return p.A, B, C, D


def _hinf_tries(p: Plant, r: float) -> list[dict]:
    """Bisection on gamma with SLICOT's sb10fd (suboptimal controller at a given gamma).

    SLICOT's own gamma iteration (sb10ad, job 1) was found unreliable here: on NN1 it
    returned gamma 434 from an initial 1e8 and 13.13 from 1e100, and its job-4 test declared
    every gamma < 434 "not admissible" while sb10fd gives verified controllers down to 13.13.
    A gamma counts as achieved when sb10fd returns a controller whose closed loop with the
    ORIGINAL plant is stable with H-inf norm <= gamma (1 + 1e-6); the bisection stops when
    hi / lo - 1 <= BISECT_RTOL. Every verified controller is kept as a try.
    """
    from slycot import sb10ad, sb10fd
    A, B, C, D = regularized(p, r)
    n, m, np_ = A.shape[0], B.shape[1], C.shape[0]
    out: list[dict] = []

    def attempt(g: float) -> bool:
        rec = dict(rel_eps=r, gamma=g)
        try:
            Ak, Bk, Ck, Dk = sb10fd(n, m, np_, p.nu, p.ny, g, A, B, C, D)[:4]
        except Exception as exc:  # noqa: BLE001 -- slycot raises several types
            rec["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:120]}"
            out.append(rec)
            return False
        rec.update(verify(p, Ak, Bk, Ck, Dk, "hinf"))
        rec["controller"] = dict(Ak=np.asarray(Ak).tolist(), Bk=np.asarray(Bk).tolist(),
                                 Ck=np.asarray(Ck).tolist(), Dk=np.asarray(Dk).tolist())
        out.append(rec)
        return bool(rec["stable"] and rec["achieved"] is not None
                    and rec["achieved"] <= g * (1 + 1e-6))

    # an upper bound: SLICOT's gamma iteration from 1e100, else increasing gammas
    hi = None
    try:
        g_ad = float(sb10ad(n, m, np_, p.nu, p.ny, 1e100, A, B, C, D, job=1)[0])
        if np.isfinite(g_ad) and attempt(g_ad * (1 + 1e-6)):
            hi = g_ad * (1 + 1e-6)
    except Exception:  # noqa: BLE001
        pass
    scale = max(np.linalg.norm(D, 2), np.linalg.norm(C, 2) * np.linalg.norm(B, 2), 1e-12)
    g = scale
    while hi is None and g < 1e12 * scale:
        if attempt(g):
            hi = g
        g *= 10.0
    if hi is None:
        return out
    lo = 0.0
    for _ in range(200):
        if lo > 0 and hi / lo - 1 <= BISECT_RTOL:
            break
        mid = np.sqrt(lo * hi) if lo > 0 else hi / 4
        if attempt(mid):
            hi = mid
        else:
            lo = mid
    return out


def _h2_tries(p: Plant, r: float) -> list[dict]:
    from slycot import sb10hd
    A, B, C, D = regularized(p, r)
    n, m, np_ = A.shape[0], B.shape[1], C.shape[0]
    rec = dict(rel_eps=r)
    try:
        Ak, Bk, Ck, Dk = sb10hd(n, m, np_, p.nu, p.ny, A, B, C, D)[:4]
    except Exception as exc:  # noqa: BLE001
        rec["error"] = f"{type(exc).__name__}: {str(exc)[:200]}"
        return [rec]
    rec.update(verify(p, Ak, Bk, Ck, Dk, "h2"))
    rec["controller"] = dict(Ak=np.asarray(Ak).tolist(), Bk=np.asarray(Bk).tolist(),
                             Ck=np.asarray(Ck).tolist(), Dk=np.asarray(Dk).tolist())
    return [rec]


def _best(tries: list[dict]) -> dict | None:
    ok = [t for t in tries if t.get("stable") and t.get("achieved") is not None]
    return min(ok, key=lambda t: t["achieved"]) if ok else None


def reference(p: Plant, kind: str) -> dict:
    t0 = time.perf_counter()
    rec = dict(plant=p.name, kind=kind, nx=p.nx, nw=p.nw, nu=p.nu, nz=p.nz, ny=p.ny,
               reference=None)
    ok_c, bad_c = _unstable_modes_ok(p.A, p.B2, True)
    ok_o, bad_o = _unstable_modes_ok(p.A, p.C2, False)
    if not ok_c or not ok_o:
        why = []
        if not ok_c:
            why.append("not stabilizable from u (modes " + ", ".join(f"{z:.4g}" for z in bad_c) + ")")
        if not ok_o:
            why.append("not detectable from y (modes " + ", ".join(f"{z:.4g}" for z in bad_o) + ")")
        rec["excluded"] = "; ".join(why)
        return rec
    if kind == "h2" and np.linalg.norm(p.D11) > 0:
        rec["excluded"] = ("D11 != 0: the H2 norm is finite only if D11 + D12 Dk D21 = 0 "
                           "(not a standard H2 problem)")
        return rec
    tries = []
    for r in RELS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tries += _hinf_tries(p, r) if kind == "hinf" else _h2_tries(p, r)
    best = _best(tries)
    per_r = []
    for r in RELS:
        b = _best([t for t in tries if t["rel_eps"] == r])
        if b is not None:
            per_r.append((r, b["achieved"]))
    rec["per_eps_best"] = [dict(rel_eps=r, achieved=a) for r, a in per_r]
    if best is None:
        rec["excluded"] = "no SLICOT controller verified on the original plant"
        errs = sorted({t.get("error", "unstable closed loop") for t in tries})
        rec["errors"] = errs[:5]
    else:
        rec["reference"] = best["achieved"]
        rec["verified"] = dict(stable=best["stable"], spectral_abscissa=best["spectral_abscissa"],
                               achieved=best["achieved"],
                               achieved_lower=best.get("achieved_lower"),
                               achieved_obs=best.get("achieved_obs"),
                               achieved_ctrb=best.get("achieved_ctrb"),
                               norm_method=best.get("norm_method"),
                               controller_order=best["controller_order"])
        rec["rel_eps"] = best["rel_eps"]
        rec["gamma"] = best.get("gamma")
        others = [a for r, a in per_r if r != best["rel_eps"]]
        # settled: another eps gave a verified value within SETTLE_RTOL of the best
        rec["settled"] = bool(others and min(others) <= best["achieved"] * (1 + SETTLE_RTOL))
        rec["controller"] = best["controller"]
    rec["tries"] = [{k: v for k, v in t.items() if k != "controller"} for t in tries]
    rec["time"] = time.perf_counter() - t0
    return rec


def _job(args):
    name, kind = args
    import os
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return reference(load_plants()[name], kind)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default=None)
    ap.add_argument("--out", default=str(REFERENCES_FILE))
    a = ap.parse_args(argv)
    plants = load_plants()
    names = list(plants) if a.only is None else a.only.split(",")
    work = [(n, k) for n in names for k in ("hinf", "h2")]
    t0 = time.perf_counter()
    if a.jobs > 1:
        with mp.get_context("spawn").Pool(min(a.jobs, 2)) as pool:
            recs = pool.map(_job, work, chunksize=1)
    else:
        recs = [_job(w) for w in work]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE,
                            capture_output=True, text=True).stdout.strip()
    import scipy, slycot, control
    doc = dict(
        description=("References: SLICOT (slycot sb10ad / sb10hd) on a regularized plant, "
                     "each controller verified on the original plant by tests/benchlib/norms.py; "
                     "'reference' is the smallest verified achieved norm (an achievable upper "
                     "bound on the optimum). See make_references.py."),
        generated=datetime.datetime.now().isoformat(timespec="seconds"),
        commit=commit, rels=list(RELS), bisect_rtol=BISECT_RTOL, settle_rtol=SETTLE_RTOL,
        versions=dict(numpy=np.__version__, scipy=scipy.__version__,
                      slycot=slycot.__version__, control=control.__version__),
        problems=recs)
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1, default=float)
        f.write("\n")
    n_ok = sum(r["reference"] is not None for r in recs)
    print(f"{n_ok} of {len(recs)} problems have a verified reference "
          f"({time.perf_counter() - t0:.1f} s); written to {a.out}")
    for r in recs:
        if r["reference"] is None:
            print(f"  no reference: {r['plant']} {r['kind']}: {r.get('excluded')}")
        elif not r["settled"]:
            print(f"  not settled: {r['plant']} {r['kind']}: "
                  + ", ".join(f"{e['rel_eps']:.0e}:{e['achieved']:.6g}" for e in r["per_eps_best"]))


if __name__ == "__main__":
    main()
