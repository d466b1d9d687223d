"""The design store (paperlib.synthesis.store): a stored design is the design the call computes."""
import numpy as np
import pytest

from paperlib.errors import InfeasibleError
from paperlib.synthesis import DesignStore, Synthesizer, h2hinfsyn_lmi, hinfsyn_lmi
from paperlib.paths import REPO_ROOT
from paperlib.synthesis.store import STORE_ENV
from test_synthesis import SGC_HINF, SGC_MIXED


def same_design(a, b):
    for M in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(a.K, M), getattr(b.K, M))
    assert (a.gamma1_bound, a.gamma2_bound, a.gamma1, a.gamma2) == \
        (b.gamma1_bound, b.gamma2_bound, b.gamma1, b.gamma2)
    assert a.info == b.info


def test_stored_design_equals_a_fresh_one_and_is_read_not_recomputed(tmp_path, monkeypatch):
    store = DesignStore(tmp_path)
    fresh = hinfsyn_lmi(SGC_HINF, 1, 1, synthesizer=Synthesizer(store=None))
    first = hinfsyn_lmi(SGC_HINF, 1, 1, synthesizer=Synthesizer(store=store))
    assert store.count() == 1
    same_design(fresh, first)

    def boom(*args, **kwargs):
        raise AssertionError("recomputed although stored")

    monkeypatch.setattr(Synthesizer, "_compute", boom)
    again = hinfsyn_lmi(SGC_HINF, 1, 1, synthesizer=Synthesizer(store=store))
    same_design(fresh, again)
    assert again.K.input_labels == fresh.K.input_labels


def test_key_changes_with_every_input(tmp_path):
    store = DesignStore(tmp_path)
    P = SGC_MIXED
    base = store.key(P, 1, 1, "spec", "opts")
    A = np.array(P.A, dtype=float)
    A[0, 0] = np.nextafter(A[0, 0], np.inf)          # one unit in the last place
    import control as ct
    nudged = ct.ss(A, P.B, P.C, P.D, inputs=P.input_labels, outputs=P.output_labels,
                   name=P.name)
    assert store.key(nudged, 1, 1, "spec", "opts") != base
    assert store.key(P, 1, 1, "spec2", "opts") != base
    assert store.key(P, 1, 1, "spec", "opts2") != base
    assert store.key(P, 1, 1, "spec", "opts") == base


def test_mixed_design_through_the_store_and_failures_are_not_stored(tmp_path):
    store = DesignStore(tmp_path)
    kw = dict(weights=(0.5, 0.5))
    fresh = h2hinfsyn_lmi(SGC_MIXED, 1, 1, 1, synthesizer=Synthesizer(store=None), **kw)
    stored = h2hinfsyn_lmi(SGC_MIXED, 1, 1, 1, synthesizer=Synthesizer(store=store), **kw)
    same_design(fresh, stored)
    # a cap far below the H-inf optimum: infeasible every time (no failure is stored; the
    # cap's logic first designs without the cap, and that verified design is stored)
    for _ in range(2):
        with pytest.raises(InfeasibleError):
            h2hinfsyn_lmi(SGC_MIXED, 1, 1, 1, hinf_max=1e-3,
                          synthesizer=Synthesizer(store=store), **kw)
    assert store.count() == 2


def test_store_from_environment_and_bad_arguments(tmp_path, monkeypatch):
    monkeypatch.delenv(STORE_ENV, raising=False)
    assert Synthesizer().store is None
    monkeypatch.setenv(STORE_ENV, str(tmp_path / "designs"))
    assert Synthesizer().store.folder == tmp_path / "designs"
    monkeypatch.setenv(STORE_ENV, "build/x/designs")       # relative: from the repository root
    monkeypatch.chdir(tmp_path)
    assert Synthesizer().store.folder == REPO_ROOT / "build" / "x" / "designs"
    monkeypatch.setenv(STORE_ENV, "  ")
    assert DesignStore.from_environment() is None
    with pytest.raises(ValueError, match="store = 'disk'"):
        Synthesizer(store="disk")
    with pytest.raises(TypeError, match="store must be a DesignStore"):
        Synthesizer(store=3)
    with pytest.raises(TypeError, match="folder must be a path"):
        DesignStore(3)


def test_a_stored_probe_is_read_by_another_synthesizer_and_changes_nothing(tmp_path):
    """A sweep's workers share the probe through the store: a design whose probe was read
    from the store (another process computed it) equals one that solved its own probe."""
    store = DesignStore(tmp_path)
    kw = dict(weights=(0.5, 0.5), probe_lyapunov_scale=1.0)
    first = h2hinfsyn_lmi(SGC_MIXED, 1, 1, 1, lyapunov_scale=1.0,
                          synthesizer=Synthesizer(store=store), **kw)
    assert store.count("probe") == 1 and store.count() == 1
    own = h2hinfsyn_lmi(SGC_MIXED, 1, 1, 1, lyapunov_scale=2.0,
                        synthesizer=Synthesizer(store=None), **kw)
    shared = h2hinfsyn_lmi(SGC_MIXED, 1, 1, 1, lyapunov_scale=2.0,
                           synthesizer=Synthesizer(store=store), **kw)
    assert store.count("probe") == 1 and store.count() == 2
    same_design(own, shared)
    assert shared.iterations < own.iterations          # the probe's iterations were saved
    assert first.gamma1_bound is not None
