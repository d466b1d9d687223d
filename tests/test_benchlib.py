"""The COMPleib benchmark library (tests/benchlib): data, references, and the engine on a subset.

(a) plants.json and references.json load, dimensions are consistent, and every reference
    is re-verified here: its stored SLICOT controller, closed with the original plant, is
    stable and achieves the stored value (tests/benchlib/norms.py, independent of paperlib).
(b) The engine (default options) on the plants with nx <= FAST_STATES: a returned design
    must be stable with an achieved norm (re-verified independently) at most 2 % above the
    reference; an exception must be a paperlib.errors.SynthesisError subclass (a typed error
    is a miss, counted by tests/benchmark_library.py, not a wrong answer).

Problems whose reference did not settle under decreasing regularization (``settled`` false
in references.json: the value kept moving with eps, e.g. an H-inf infimum of 0 that no
controller attains) are not in (b): their reference is a loose upper-bound artefact of the
smallest eps tried, not an estimate of the optimum. tests/benchmark_library.py runs and
lists them separately.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from tests import benchlib
from tests.benchlib import norms
from tests.benchmark_library import SERIOUS, run_problem

FAST_STATES = 8


def _refs():
    return benchlib.load_references()["problems"]


def test_plants_load_with_consistent_dimensions():
    doc = benchlib.plants_doc()
    plants = benchlib.load_plants()
    assert len(plants) >= 50
    assert len(plants) == len(doc["plants"])
    for d in doc["plants"]:
        p = plants[d["name"]]
        dims = d["dims"]
        assert "COMPleib" in d["source"] and d["name"] in d["source"]
        assert (p.nx, p.nw, p.nu, p.nz, p.ny) == (dims["nx"], dims["nw"], dims["nu"],
                                                   dims["nz"], dims["ny"])
        assert p.B1.shape == (p.nx, p.nw) and p.B2.shape == (p.nx, p.nu)
        assert p.C1.shape == (p.nz, p.nx) and p.C2.shape == (p.ny, p.nx)
        assert p.D11.shape == (p.nz, p.nw) and p.D12.shape == (p.nz, p.nu)
        assert p.D21.shape == (p.ny, p.nw)
        for M in (p.A, p.B1, p.B2, p.C1, p.C2, p.D11, p.D12, p.D21):
            assert np.all(np.isfinite(M))
        P = p.statespace()
        assert P.ninputs == p.nw + p.nu and P.noutputs == p.nz + p.ny


def test_references_cover_the_library():
    refs = _refs()
    plants = benchlib.load_plants()
    names = {r["plant"] for r in refs}
    assert names == set(plants)
    with_ref = [r for r in refs if r["reference"] is not None]
    assert len(with_ref) >= 100
    assert len({r["plant"] for r in with_ref}) >= 50
    for r in refs:
        assert r["kind"] in ("hinf", "h2")
        if r["reference"] is None:
            assert r.get("excluded"), r["plant"]     # every exclusion says why


@pytest.mark.parametrize("rec", [r for r in _refs() if r["reference"] is not None],
                         ids=lambda r: f"{r['plant']}-{r['kind']}")
def test_reference_reverified(rec):
    """The stored reference controller is stable on the original plant and achieves it."""
    p = benchlib.load_plants()[rec["plant"]]
    v = rec["verified"]
    assert v["stable"] and v["spectral_abscissa"] < 0
    assert v["achieved"] == rec["reference"] > 0
    K = rec["controller"]
    again = norms.verify(p, K["Ak"], K["Bk"], K["Ck"], K["Dk"], rec["kind"])
    assert again["stable"]
    # not-settled references come from ill-conditioned loops (smallest eps): their H2 from
    # the Lyapunov solves moved by 7e-4 (DLR1) and 2e-5 (ROC4) between BLAS thread counts;
    # they are not used by the engine assertion below
    # settled: 1e-5 (NN9 H-inf moved by 1.1e-6 under the second OpenBLAS kernel of CI)
    rel = 1e-5 if rec["settled"] else 1e-2
    assert again["achieved"] == pytest.approx(rec["reference"], rel=rel)
    if rec["kind"] == "h2" and rec["settled"]:   # controllability and observability Gramians
        assert v["achieved_ctrb"] == pytest.approx(v["achieved_obs"], rel=1e-6)


def test_independent_hinf_norm_against_frequency_grid():
    rng = np.random.default_rng(1)
    for _ in range(10):
        n, m, q = 6, 2, 3
        A = rng.standard_normal((n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + 0.05) * np.eye(n)   # lightly damped
        B, C, D = rng.standard_normal((n, m)), rng.standard_normal((q, n)), rng.standard_normal((q, m))
        r = norms.hinf_norm(A, B, C, D)
        w = np.logspace(-3, 3, 20001)
        grid = max(norms._sigma(A, B, C, D, x) for x in w)
        assert grid <= r["value"] * (1 + 1e-9)
        assert r["value"] <= r["lower"] * (1 + 3e-7)


FAST = [r for r in _refs() if r["reference"] is not None and r["nx"] <= FAST_STATES
        and r["settled"]]

#: Problems of FAST on which the engine returns a design more than 2 % above the reference
#: on some machines (issue #10 open; measured with tests/benchmark_library.py), with the
#: excess asserted instead and why. FS H2 was a strict xfail until the second numerical
#: environment of CI passed it (within 2 %) while the default one gave +2.65 %: a result on
#: the threshold that the BLAS kernel decides, so the test asserts the known band instead.
KNOWN_MISSES = {
    ("FS", "h2"): (0.05, "achieved 17240.2 against 16795 (+2.65 %) with the default OpenBLAS "
                         "kernel, within 2 % under the second environment; 17190.7 with "
                         "time_scale=1, 17026.6 without io scaling: the solver stops at a "
                         "different point per normalisation, all above the Riccati reference"),
}


def _case(rec):
    return pytest.param(rec, id=f"{rec['plant']}-{rec['kind']}")


@pytest.mark.parametrize("rec", [_case(r) for r in FAST])
def test_engine_not_worse_than_reference(rec):
    from paperlib.errors import SynthesisError  # noqa: F401  (run_problem catches it)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = run_problem(rec)
    assert not out["untyped"], f"untyped exception: {out['status']}: {out['error']}"
    if not out["status"].startswith("design"):
        return      # a typed SynthesisError: allowed (counted as a miss by the benchmark)
    assert out["stable"], "returned controller does not stabilize the original plant"
    allowed, why = KNOWN_MISSES.get((rec["plant"], rec["kind"]), (SERIOUS, ""))
    assert out["achieved"] <= rec["reference"] * (1 + allowed), (
        f"achieved {out['achieved']:.6g} > reference {rec['reference']:.6g} + "
        f"{100 * allowed:g} % ({100 * out['rel']:+.2f} %) {why}")


@pytest.mark.parametrize("rec", [r for r in _refs() if r["plant"] in ("TF1", "TF2", "TF3")
                                 and r.get("settled", False)],
                         ids=lambda r: f"{r['plant']}-{r['kind']}")
def test_integrator_chain_plants_design_within_half_a_percent(rec):
    """COMPleib's TF1-TF3 (a triple pole at 0 next to poles at -1e-5 and -3.2e-3) were refused
    as "not detectable at s = 0": the PBH test balanced A alone, whose Osborne scaling
    (up to 3.4e10) blew C2 up until [A; C2] looked rank deficient. Balanced together with
    B2 and C2 they are stabilizable and detectable, and the designs reach the reference."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = run_problem(rec)
    assert out["status"].startswith("design"), f"{out['status']}: {out['error']}"
    assert out["stable"]
    assert abs(out["rel"]) <= 0.005, f"{100 * out['rel']:+.3f} % from the reference"


@pytest.mark.parametrize("name", ["ROC8", "ROC9"])
def test_loop_with_a_pole_on_the_axis_is_redesigned_with_a_decay_floor(name):
    """COMPleib's ROC8 and ROC9 H2 problems: every candidate's loop had a pole within 1e-11
    .. 1e-8 of the imaginary axis (least damping ratio below the required 1e-6), and the
    engine raised VerificationError. It now repeats the design with a decay-rate floor of
    DECAY_FLOOR_RTOL times the plant's time scale, stated in the Design, and the verified
    loop is within 0.5 % of the reference."""
    from paperlib.synthesis import h2syn_lmi
    from paperlib.synthesis.options import DECAY_FLOOR_RTOL

    rec = next(r for r in _refs() if r["plant"] == name and r["kind"] == "h2")
    plant = benchlib.load_plants()[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = h2syn_lmi(plant.statespace(), plant.ny, plant.nu)
    sigma = DECAY_FLOOR_RTOL * d.info.scaling.time_scale
    assert d.info.decay_rate == pytest.approx(sigma, rel=1e-12)
    assert d.info.attempts[0].startswith("without a decay-rate floor")
    assert np.linalg.eigvals(d.closed_loop.A).real.max() <= -sigma
    assert abs(d.gamma2 / rec["reference"] - 1) <= 0.005


#: COMPleib problems beyond FAST_STATES that the engine returned more than 2 % (AC7 H-inf,
#: +2.16 %) or nearly 2 % (ROC2 H-inf, +1.92 %) above the reference before the optimisation
#: stage re-solved in the coordinates balancing its own optimum (``resolve_passes``).
RESOLVED = [r for r in _refs() if (r["plant"], r["kind"]) in (("AC7", "hinf"), ("ROC2", "hinf"))]


@pytest.mark.parametrize("rec", [_case(r) for r in RESOLVED])
def test_rebalanced_resolve_keeps_singular_problems_within_two_percent(rec):
    """Neither problem is regular (D12 or D21 rank deficient: no exact optimum), and the LMI
    infimum is approached only by growing variables, so where Clarabel stops depends on the
    coordinates. Re-solved in the coordinates balancing the previous optimum, AC7 came down
    to +1.2 % and ROC2 to +0.75 % (tests/benchlib/last_run.txt). Asserted: within 2 % by
    default, a kept re-solve that gained more than 1e-3, and the design without re-solves
    at least 0.5 % worse in achieved level (measured 0.9 % on AC7, 1.2 % on ROC2)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = run_problem(rec)
        without = run_problem(rec, options={"resolve_passes": 0})
    assert out["status"].startswith("design"), f"{out['status']}: {out['error']}"
    assert out["stable"]
    assert out["achieved"] <= rec["reference"] * (1 + SERIOUS), f"{100 * out['rel']:+.2f} %"
    assert min(out["resolve_changes"]) < -1e-3
    assert without["status"].startswith("design") and without["resolve_changes"] == ()
    assert out["achieved"] <= without["achieved"] * (1 - 5e-3)
