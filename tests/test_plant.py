"""Generalized plant (paperlib.plant): eq. (18)-(23) checked in closed form against the blocks."""
from __future__ import annotations

import control as ct
import numpy as np
import pytest
import slycot

from paperlib import weights as wts
from paperlib.plant import (INPUTS, LEDGER, Z_2, Z_INF, GeneralizedPlant, Reading,
                            balanced_weight, design_beam, generalized_plant, regularized,
                            truth_beam)

OMEGA = np.array([0.03, 0.7, 5.0, 36.0, 120.0, 600.0, 3000.0])
S_POINTS = 1j * OMEGA
#: simple stabilizing-or-not test controller; the identities below hold for any K
K_TEST = ct.ss(ct.tf([100.0, 100.0], [1.0, 50.0]))


def resp(sys, out, inp, s=S_POINTS):
    return np.array([complex(np.asarray(sys[out, inp](x)).squeeze()) for x in s])


def blocks(reading: Reading, K=K_TEST):
    """Hand-built S, T, K and the weights at the test points (transfer-function level)."""
    beam = design_beam(reading)
    Pn = resp(beam, "p_tip", "u")
    Kv = np.array([complex(np.asarray(K(x)).squeeze()) for x in S_POINTS])
    S = 1.0 / (1.0 + Pn * Kv)
    ev = lambda W: np.array([complex(np.asarray(W(x)).squeeze()) for x in S_POINTS])  # noqa: E731
    return dict(S=S, T=1.0 - S, K=Kv,
                Ws=ev(wts.W_s(gain=reading.W_s_gain)), Wu=ev(wts.W_u(gain=reading.W_u_gain)),
                WT=ev(wts.W_T(gain=reading.W_T_gain)), Wr=ev(wts.W_r()))


def close(a, b, rtol=1e-8, systems=()):
    """|a - b| <= tol |b| at each test point, tol = max(rtol, 10 eps cond(sI - A)).

    Two realizations of one transfer function agree at s only to the round-off that
    (sI - A)^-1 amplifies: up to eps times its condition number (5.9e9 at s = 0.03j on the
    13-state plant), so the tolerance follows the conditioning of the ``systems`` evaluated.
    """
    tol = np.full(len(S_POINTS), rtol)
    for sys in systems:
        A = np.asarray(sys.A)
        cond = np.array([np.linalg.cond(s * np.eye(A.shape[0]) - A) for s in S_POINTS])
        tol = np.maximum(tol, 10 * np.finfo(float).eps * cond)
    err = np.abs(np.asarray(a) - np.asarray(b))
    assert np.all(err <= tol * np.abs(b) + rtol * np.max(np.abs(b)) * 1e-3), (err / np.abs(b), tol)


# ----------------------------------------------------------------------------- eq. (18)-(21)
@pytest.fixture(scope="module")
def default_gp() -> GeneralizedPlant:
    return generalized_plant(Reading())


def test_default_reading_closed_loop_matches_eq_18_to_21(default_gp):
    cl = default_gp.closed_loop(K_TEST)
    b = blocks(default_gp.reading)
    S, T = b["S"], b["T"]
    close(resp(cl, "z_s", "w_in"), b["Ws"] * S * b["Wr"])          # eq. (19)
    close(resp(cl, "z_u", "w_in"), b["Wu"] * b["K"] * S * b["Wr"])  # eq. (20)
    close(resp(cl, "z_s", "n"), -b["Ws"] * S)                       # eq. (21), measured error
    close(resp(cl, "z_T", "n"), -b["WT"] * T)                       # eq. (18)
    close(resp(cl, "z_T", "w_in"), b["WT"] * T * b["Wr"])
    close(resp(cl, "z_u", "n"), -b["Wu"] * b["K"] * S)
    # the H2 rows are copies of z_s, z_u
    close(resp(cl, "z2_s", "n"), resp(cl, "z_s", "n"), rtol=1e-9, systems=(cl,))
    close(resp(cl, "z2_u", "w_in"), resp(cl, "z_u", "w_in"), rtol=1e-9, systems=(cl,))


def test_static_controller_closed_loop(default_gp):
    K = ct.ss([], [], [], [[3.0]])
    cl = default_gp.closed_loop(K, "P_hinf")
    b = blocks(default_gp.reading, K)
    close(resp(cl, "z_s", "w_in"), b["Ws"] * b["S"] * b["Wr"])
    close(resp(cl, "z_T", "n"), -b["WT"] * b["T"])


def test_true_error_and_output_disturbance():
    rd = Reading(z_s_error="true", inputs=("w_in", "n", "d_out"))
    cl = generalized_plant(rd).closed_loop(K_TEST)
    b = blocks(rd)
    S, T = b["S"], b["T"]
    close(resp(cl, "z_s", "w_in"), b["Ws"] * S * b["Wr"])
    close(resp(cl, "z_s", "n"), b["Ws"] * T)       # true error: e_true = S (r - d) + T n
    close(resp(cl, "z_s", "d_out"), -b["Ws"] * S)
    close(resp(cl, "z_T", "d_out"), -b["WT"] * T)
    close(resp(cl, "z_u", "d_out"), -b["Wu"] * b["K"] * S)


def test_h2_input_scale_scales_every_w_column():
    c = 2.5
    P1 = generalized_plant(Reading()).P
    Pc = generalized_plant(Reading(h2_input_scale=c)).P
    for inp in ("w_in", "n"):
        close(resp(Pc, "z_s", inp), c * resp(P1, "z_s", inp), rtol=1e-9, systems=(Pc, P1))
    close(resp(Pc, "z_u", "u"), resp(P1, "z_u", "u"), rtol=1e-9, systems=(Pc, P1))


def test_tip_and_base_measurement():
    gp = generalized_plant(Reading(measure="tip_and_base"))
    assert gp.nmeas == 2 and gp.y == ("y_e", "y_b")
    close(resp(gp.P, "y_b", "u"), resp(gp.beam, "y_base", "u"), rtol=1e-9, systems=(gp.P, gp.beam))
    close(resp(gp.P, "y_e", "u"), -resp(gp.beam, "p_tip", "u"), rtol=1e-9, systems=(gp.P, gp.beam))


# ----------------------------------------------------------------------------- feedthrough
def test_h2_feedthrough_default_and_true_error(default_gp):
    blk = default_gp.partition()
    n = default_gp.w.index("n")
    assert blk["D11"][Z_INF.index("z_s"), n] == pytest.approx(-0.09, abs=1e-14)
    assert blk["D11"][3 + Z_2.index("z2_s"), n] == pytest.approx(-0.09, abs=1e-14)
    assert default_gp.h2_feedthrough and Reading().h2_feedthrough()
    assert Reading().h2_strictly_proper_resolved is True
    rd = Reading(z_s_error="true")
    gp = generalized_plant(rd)
    assert np.all(gp.partition()["D11"][3:5] == 0.0)
    assert not rd.h2_feedthrough() and rd.h2_strictly_proper_resolved is False
    assert Reading(z_s_error="true", h2_strictly_proper=True).h2_strictly_proper_resolved
    # d_out -> z_s = -W_s S has the feedthrough -0.09 with either error
    assert Reading(z_s_error="true", inputs=("w_in", "n", "d_out")).h2_feedthrough()


# ----------------------------------------------------------------------------- issue 12 fields
def test_sigma_n_scales_the_noise_column_only(default_gp):
    """n enters as sigma_n n: the n column of P scales by sigma_n, every other column not;
    the feedthrough n -> z_s is -W_s(inf) sigma_n (the H-inf floor gamma1 >= 0.09 sigma_n)."""
    sig = 0.3
    gp = generalized_plant(Reading(sigma_n=sig))
    P1, Ps = default_gp.P, gp.P
    for out in ("z_s", "y"):     # the open-loop P: n and w_in reach z_s and y only
        close(resp(Ps, out, "n"), sig * resp(P1, out, "n"), rtol=1e-9, systems=(Ps, P1))
        close(resp(Ps, out, "w_in"), resp(P1, out, "w_in"), rtol=1e-9, systems=(Ps, P1))
    n = gp.w.index("n")
    assert gp.partition()["D11"][0, n] == pytest.approx(-0.09 * sig, rel=1e-12)


def test_separate_channel_columns_and_plants(default_gp):
    """channel_inputs="separate": H-inf from w_in (and d_out), H2 from n (eq. 19-21)."""
    assert default_gp.channel_columns == (None, None)
    assert default_gp.channel_plant("P_h2") is default_gp.P_h2
    gp = generalized_plant(Reading(channel_inputs="separate", inputs=("w_in", "n", "d_out")))
    w_inf, w2 = gp.channel_columns
    assert [gp.w[i] for i in w_inf] == ["w_in", "d_out"] and [gp.w[i] for i in w2] == ["n"]
    Ph2 = gp.channel_plant("P_h2")
    assert list(Ph2.input_labels) == ["n", "u"]
    close(resp(Ph2, "z_s", "n"), resp(gp.P_h2, "z_s", "n"), rtol=1e-12, systems=(Ph2,))
    Pinf = gp.channel_plant("P_hinf")
    assert list(Pinf.input_labels) == ["w_in", "d_out", "u"]
    # the H2 channel's feedthrough is judged on its own column n (-W_s(inf) on z_s)
    assert gp.h2_feedthrough
    sep_true = generalized_plant(Reading(channel_inputs="separate", z_s_error="true",
                                         inputs=("w_in", "n", "d_out")))
    assert not sep_true.h2_feedthrough      # d_out's feedthrough is in the H-inf channel only
    assert generalized_plant(Reading(z_s_error="true", inputs=("w_in", "n", "d_out"))
                             ).h2_feedthrough
    with pytest.raises(ValueError, match="which"):
        gp.channel_plant("P")


def test_controller_feedthrough_modes():
    free, mixed_only, zero = (Reading(controller_feedthrough=m) for m in
                              ("free", "zero_with_h2", "zero"))
    assert [r.dk_zero(False) for r in (free, mixed_only, zero)] == [False, False, True]
    assert [r.dk_zero(True) for r in (free, mixed_only, zero)] == [False, True, True]


# ----------------------------------------------------------------------------- realization
@pytest.mark.parametrize("make", [wts.W_r, wts.W_s, wts.W_T, wts.W_f, wts.T_id])
def test_balanced_weights_reproduce_frequency_response(make):
    W = make()
    Wb = balanced_weight(W)
    w = np.logspace(-4, 5, 200)
    g0 = np.asarray(W(1j * w)).reshape(-1)
    g1 = np.asarray(Wb(1j * w)).reshape(-1)
    assert np.max(np.abs(g1 - g0) / np.abs(g0)) < 1e-10
    assert Wb.input_labels == W.input_labels and Wb.output_labels == W.output_labels
    # balanced: the two gramians are equal and diagonal
    Wc = ct.gram(Wb, "c")
    np.testing.assert_allclose(Wc, ct.gram(Wb, "o"), atol=1e-10 * np.max(np.abs(Wc)))
    np.testing.assert_allclose(Wc, np.diag(np.diag(Wc)), atol=1e-10 * np.max(np.abs(Wc)))


def test_plant_entries_are_moderate(default_gp):
    # no companion-form entries like 600^2 from the weights
    weight_states = [i for i, s in enumerate(default_gp.P.state_labels) if not s.startswith("beam_")]
    A = np.asarray(default_gp.P.A)[np.ix_(weight_states, weight_states)]
    assert np.max(np.abs(A)) < 2e3


# ----------------------------------------------------------------------------- layout
def test_layout(default_gp):
    gp = default_gp
    assert gp.nz2 == 2 and gp.nz_inf == 3 and gp.ncon == 1 and gp.nmeas == 1
    assert gp.P.input_labels == ["w_in", "n", "u"]
    assert gp.P.output_labels == ["z_s", "z_u", "z_T", "z2_s", "z2_u", "y"]
    assert gp.P_hinf.output_labels == ["z_s", "z_u", "z_T", "y"]
    assert gp.P_h2.output_labels == ["z_s", "z_u", "y"]
    assert gp.P.nstates == 13  # 6 beam + 3 W_r + 2 W_s + 2 W_T
    assert gp.P.state_labels[:6] == ["beam_y", "beam_q1", "beam_q2", "beam_y_dot",
                                     "beam_q1_dot", "beam_q2_dot"]
    assert gp.beam.output_labels == ["p_tip", "w_tip", "y_base"]
    blk = gp.partition()
    assert np.all(blk["D22"] == 0.0)
    assert truth_beam(gp.reading).nstates == 18


def test_inputs_canonical_order_and_subsets():
    gp = generalized_plant(Reading(inputs=("d_out", "w_in")))
    assert gp.reading.inputs == ("w_in", "d_out") and gp.w == ("w_in", "d_out")
    gp = generalized_plant(Reading(inputs=("n",)))
    assert gp.P.nstates == 10  # no W_r


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize("kw, field", [
    (dict(m=0.6), "m"), (dict(m=-0.1), "m"), (dict(m="0.1"), "m"),
    (dict(zeta=1.0), "zeta"), (dict(char_eq="exact"), "char_eq"),
    (dict(n_modes=0), "n_modes"), (dict(n_modes=2.0), "n_modes"),
    (dict(inputs=()), "inputs"), (dict(inputs=("w_in", "w_out")), "inputs"),
    (dict(inputs="n"), "inputs"), (dict(inputs=("n", "n")), "inputs"),
    (dict(z_s_error="both"), "z_s_error"), (dict(measure="base"), "measure"),
    (dict(h2_input_scale=0.0), "h2_input_scale"), (dict(h2_input_scale=float("inf")),
                                                   "h2_input_scale"),
    (dict(h2_strictly_proper="yes"), "h2_strictly_proper"),
    (dict(gammas_are="norms"), "gammas_are"), (dict(W_s_gain=-1.0), "W_s_gain"),
    (dict(W_T_gain=0.0), "W_T_gain"), (dict(W_u_gain=True), "W_u_gain"),
    (dict(sigma_n=0.0), "sigma_n"), (dict(sigma_n=float("nan")), "sigma_n"),
    (dict(controller_feedthrough="none"), "controller_feedthrough"),
    (dict(channel_inputs="split"), "channel_inputs"),
    (dict(channel_inputs="separate", inputs=("w_in",)), "channel_inputs"),
    (dict(decay_rate=-1e-3), "decay_rate"), (dict(decay_rate=0.01), "decay_rate"),
    (dict(decay_rate=float("nan")), "decay_rate"),
])
def test_reading_validation(kw, field):
    with pytest.raises(ValueError, match=rf"Reading\.{field} = .* expected"):
        Reading(**kw)


def test_ledger_and_describe():
    fields = {f for f in Reading.__dataclass_fields__}
    assert {a.field for a in LEDGER} == fields
    d = Reading().describe()
    assert d["inputs"] == ["w_in", "n"] and d["m"] == 0.25
    assert d["h2_strictly_proper"] is None and d["h2_strictly_proper_resolved"] is True
    import json
    json.dumps(d)
    assert set(INPUTS) == {"w_in", "n", "d_out"}


# ----------------------------------------------------------------------------- regularized
def test_regularized_generalized_plant(default_gp):
    shift = 1e-4
    r = regularized(generalized_plant(Reading(inputs=("w_in",))),
                    shift=shift, noise=1e-3)
    assert r.added_noise == ("n_reg",) and r.shift == shift
    assert r.P.input_labels == ["w_in", "n_reg", "u"]
    D21 = r.partition()["D21"]
    assert np.linalg.matrix_rank(D21) == r.nmeas
    # beam part: the double integrator moved to -shift, names kept
    beam_idx = [i for i, s in enumerate(r.P.state_labels) if s.startswith("beam_")]
    poles = np.linalg.eigvals(np.asarray(r.P.A)[np.ix_(beam_idx, beam_idx)])
    assert np.sum(np.abs(poles + shift) < 1e-9) == 2
    assert np.all(poles.real < 0)
    assert r.P.state_labels == default_gp.P.state_labels[:6] + r.P.state_labels[6:]
    # default reading already has n: nothing added, D21 = -1
    r0 = regularized(default_gp)
    assert r0.added_noise == () and np.linalg.matrix_rank(r0.partition()["D21"]) == 1


def test_regularized_tip_and_base_and_bare_statespace():
    gp = generalized_plant(Reading(measure="tip_and_base"))
    r = regularized(gp)
    assert r.added_noise == ("n_base_reg",)
    assert np.linalg.matrix_rank(r.partition()["D21"]) == 2
    P = regularized(generalized_plant(Reading(inputs=("w_in",))).P, nmeas=1, ncon=1)
    assert P.input_labels == ["w_in", "n_reg[0]", "u"]
    assert np.asarray(P.D)[-1, 1] == pytest.approx(1e-3)
    beam_idx = [i for i, s in enumerate(P.state_labels) if s.startswith("beam_")]
    poles = np.linalg.eigvals(np.asarray(P.A)[np.ix_(beam_idx, beam_idx)])
    assert np.sum(np.abs(poles + 1e-4) < 1e-9) == 2


def test_regularized_plant_accepted_by_riccati_h2syn():
    # w = w_in only and the true error: D11 = 0 on the H2 rows, D21 = 0 before regularizing
    gp = generalized_plant(Reading(inputs=("w_in",), z_s_error="true"))
    with pytest.raises(slycot.exceptions.SlycotArithmeticError):   # D21 = 0: not regular
        ct.h2syn(gp.P_h2, 1, 1)
    r = regularized(gp)
    K = ct.h2syn(r.P_h2, 1, 1)
    cl = r.closed_loop(K, "P_h2")
    assert np.all(np.linalg.eigvals(np.asarray(cl.A)).real < 0)
