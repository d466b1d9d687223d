"""Calibration of the unstated scales (paperlib.calibration) and its record (issue 12).

The search logic is tested on a synthetic objective (``evaluate`` replaced by a closed form
whose minimum is known); one real evaluation checks that the calibration's designs are the
reading's own designs (``paperlib.readings.evaluate_reading``).
"""
import json
import math

import pytest

from paperlib import calibration as cb
from paperlib import reference, results, stale
from paperlib.plant import Reading


def test_with_scales_clips_rounds_and_validates():
    r = cb.with_scales(Reading(), {"W_u_gain": 0.0123456, "m": 0.7, "sigma_n": 1e-9})
    assert (r.W_u_gain, r.m, r.sigma_n) == (0.01235, 0.5, 0.01)
    with pytest.raises(ValueError, match="unknown scales"):
        cb.with_scales(Reading(), {"W_T_gain": 1.0})


def _alpha(band, best=0.7):
    return cb.AlphaResult(alphas=(0.5, 0.7, 1.0), index_bounds=(1.0, 1.0, 1.0), best_alpha=best,
                          gamma1_bound=0.2, gamma2_bound=0.3, gamma1=0.2, gamma2=0.3,
                          index_bound=0.06, index_achieved=0.05, index_at_one=0.08, band=band)


def test_alpha_deviation_is_zero_inside_the_flat_band():
    assert _alpha((0.6, 0.9), best=0.9).alpha_deviation == 0.0
    assert _alpha((0.8, 0.9), best=0.9).alpha_deviation == pytest.approx(0.1 / 0.7)
    assert _alpha((0.4, 0.5), best=0.5).alpha_deviation == pytest.approx(0.2 / 0.7)
    assert _alpha((0.6, 0.9)).reduction == pytest.approx(0.25)


def test_alpha_verdict_follows_the_flat_bands():
    """The paper's 0.7 counts as reproduced where it lies in a flat band, as alpha_deviation
    counts it: the default reading's band first, then the fit's; the ends are inclusive."""
    assert cb.alpha_verdict((0.7, 0.9), None) == "reproduced"
    assert cb.alpha_verdict((0.8, 0.9), (0.7, 0.7)) == "reproduced under the calibrated reading"
    assert cb.alpha_verdict((0.8, 0.9), (0.8, 1.0)) == "not reproduced"
    assert cb.alpha_verdict(None, None) == "not reproduced"
    band = (0.6, 0.9)
    assert (cb.alpha_verdict(band, None) == "reproduced") == (_alpha(band, best=0.9).alpha_deviation == 0)


def _fake_evaluation(r: Reading) -> cb.Evaluation:
    """Closed-form 'quantities': every one equals the paper's times a factor that is 1 at
    W_u = 0.02, sigma_n = 0.5, W_s = 0.09, m = 0.25 (worst deviation 0 there)."""
    f = (abs(math.log(r.W_u_gain / 0.02)) + abs(math.log(r.sigma_n / 0.5))
         + abs(math.log(r.W_s_gain / 0.09)) + abs(r.m - 0.25))
    bound = {n: reference.get(n).value * (1 + f) for n in cb.QUANTITIES}
    return cb.Evaluation(r, bound, dict(bound))


def test_refine_finds_the_known_minimum(monkeypatch):
    calls = []

    def fake(readings, processes=2, alphas=None):
        calls.append(len(readings))
        return [_fake_evaluation(r) for r in readings]

    monkeypatch.setattr(cb, "evaluate", fake)
    start = _fake_evaluation(cb.with_scales(Reading(), {"W_u_gain": 0.01, "sigma_n": 1.0}))
    res = cb.refine(start, rounds=6)
    best, history = res.best, res.history
    assert best.worst < start.worst
    assert best.reading.W_u_gain == pytest.approx(0.02, rel=0.25)
    assert best.reading.sigma_n == pytest.approx(0.5, rel=0.25)
    assert all(n <= 2 for n in calls)            # one batch per scale: its two proposals
    assert len(history) == sum(calls)
    # no reading designed twice, although later rounds come back to earlier points
    assert len({e.reading for e in history}) == len(history)
    assert len(res.steps) == 6 * len(cb.SCALES)


def _linear_evaluation(r: Reading) -> cb.Evaluation:
    """Worst deviation 0.1 + 1.0 |ln(W_s / 0.09)| + 0.5 |ln(sigma_n)| + 0.2 |m - 0.25|
    (W_u does not enter): the influence of a first step is known in closed form."""
    f = (0.1 + abs(math.log(r.W_s_gain / 0.09)) + 0.5 * abs(math.log(r.sigma_n))
         + 0.2 * abs(r.m - 0.25))
    bound = {n: reference.get(n).value * (1 + f) for n in cb.QUANTITIES}
    return cb.Evaluation(r, bound, dict(bound))


def test_influence_is_the_first_step_change_and_ranks_the_scales(monkeypatch):
    monkeypatch.setattr(cb, "evaluate", lambda readings, processes=2, alphas=None:
                        [_linear_evaluation(r) for r in readings])
    start = _linear_evaluation(Reading(W_u_gain=0.01))   # at the minimum of every term
    res = cb.refine(start, rounds=1)
    infl = res.influence
    assert res.best is start                             # nothing improves on the minimum
    # one step: W_s and sigma_n by a factor 1.5 (rounded to 4 digits), m by 0.125 kg
    assert infl["W_s_gain"] == pytest.approx(abs(math.log(0.135 / 0.09)), rel=1e-3)
    assert infl["sigma_n"] == pytest.approx(0.5 * math.log(1.5), rel=1e-3)
    assert infl["m"] == pytest.approx(0.2 * 0.125, rel=1e-9)
    assert infl["W_u_gain"] == 0.0
    assert cb.rank_scales(infl) == ["W_s_gain", "sigma_n", "m", "W_u_gain"]


def test_map_values():
    assert cb.map_values(Reading(W_s_gain=0.09), "W_s_gain") == (0.06, 0.09, 0.135)
    assert cb.map_values(Reading(m=0.25), "m") == (0.125, 0.25, 0.375)
    assert cb.map_values(Reading(m=0.0), "m") == (0.0, 0.125)         # Table 1's range
    assert cb.map_values(Reading(W_u_gain=1e-4), "W_u_gain") == (1e-4, 1.5e-4)
    with pytest.raises(ValueError, match="scale"):
        cb.map_values(Reading(), "W_T_gain")


def test_calibrate_maps_the_two_most_influential_scales(monkeypatch):
    """The map's axes are the ranking's first two (here W_s and sigma_n, not the coarse
    grid's W_u x sigma_n), centred on the fit, its points reused where already designed."""
    made = []

    def fake(readings, processes=2, alphas=None):
        made.extend(readings)
        out = [_linear_evaluation(r) for r in readings]
        return out if alphas is None else [cb.with_alpha(e, alphas) for e in out]

    monkeypatch.setattr(cb, "evaluate", fake)
    monkeypatch.setattr(cb, "with_alpha", lambda e, alphas, processes=2: e)
    cal = cb.calibrate(grid={"W_u_gain": (0.005, 0.01), "sigma_n": (0.5, 1.0)}, rounds=1)
    assert set(cal.refinements) == set(cb.STRUCTURES)       # every structure refined
    assert cal.scale_ranking()[:2] == ["W_s_gain", "sigma_n"]
    m = cal.map
    assert m.scales == ("W_s_gain", "sigma_n") and m.structure == cal.best_structure
    assert m.centre == cal.fit.reading
    assert m.values["W_s_gain"] == cb.map_values(cal.fit.reading, "W_s_gain")
    assert len(m.evaluations) == 9
    assert [e.reading for e in m.evaluations] == [
        cb.with_scales(cal.fit.reading, {"W_s_gain": a, "sigma_n": b})
        for a in m.values["W_s_gain"] for b in m.values["sigma_n"]]
    assert len(made) == len(set(made)) == len(cal.evaluations)   # nothing designed twice
    centre = m.evaluations[4]
    assert centre.reading == cal.fit.reading and centre.worst == min(e.worst for e in m.evaluations)


def test_calibrate_refines_only_the_best_structure_if_asked(monkeypatch):
    monkeypatch.setattr(cb, "evaluate", lambda readings, processes=2, alphas=None:
                        [_fake_evaluation(r) for r in readings])
    monkeypatch.setattr(cb, "with_alpha", lambda e, alphas, processes=2: e)
    cal = cb.calibrate(grid={"W_u_gain": (0.01, 0.02), "sigma_n": (0.5, 1.0)},
                       refine_all=False)
    assert list(cal.refinements) == [cal.best_structure]


def test_calibrate_grid_and_winner(monkeypatch):
    monkeypatch.setattr(cb, "evaluate",
                        lambda readings, processes=2, alphas=None:
                        [_fake_evaluation(r) for r in readings])
    monkeypatch.setattr(cb, "with_alpha", lambda e, alphas, processes=2: e)
    cal = cb.calibrate(grid={"W_u_gain": (0.01, 0.02), "sigma_n": (0.5, 1.0)}, rounds=1)
    assert set(cal.grid) == set(cb.STRUCTURES)
    assert all(len(v) == 4 for v in cal.grid.values())
    assert cal.fit.worst == pytest.approx(0.0, abs=1e-12)
    assert (cal.fit.reading.W_u_gain, cal.fit.reading.sigma_n) == (0.02, 0.5)


def _with_fake_alpha(e: cb.Evaluation, alphas, processes=2) -> cb.Evaluation:
    """The alpha search's quantities off the paper by 3 |ln(W_u / 0.01)| (0 at W_u = 0.01),
    0.7 in the flat band: a term the five fixed-weight quantities do not see."""
    g = 3 * abs(math.log(e.reading.W_u_gain / 0.01))
    scaled = {n: reference.get(n).value * (1 + g) for n in cb.SCALED if n != "scaled.alpha"}
    bound = {**e.bound, **scaled, "scaled.alpha": 0.7}
    return cb.Evaluation(e.reading, bound, dict(bound), {}, _alpha((0.7, 1.0)))


@pytest.mark.parametrize("fit_alpha", [True, False])
def test_the_search_minimises_all_nine_quantities(monkeypatch, fit_alpha):
    """From W_u = 0.01, sigma_n = 0.5 the five fixed-weight quantities improve with W_u up
    (their minimum is at 0.02) while the alpha search's worsen faster: the nine-quantity
    objective stays at W_u = 0.01, the five-quantity one moves. The start's fixed-weight
    designs are not made again for its alpha search; the fit is the searched reading."""
    made = []

    def fake(readings, processes=2, alphas=None):
        made.extend(readings)
        out = [_fake_evaluation(r) for r in readings]
        return out if alphas is None else [_with_fake_alpha(e, alphas) for e in out]

    monkeypatch.setattr(cb, "evaluate", fake)
    monkeypatch.setattr(cb, "with_alpha", _with_fake_alpha)
    cal = cb.calibrate(structures={"D_k free": Reading()}, fit_alpha=fit_alpha,
                       grid={"W_u_gain": (0.01,), "sigma_n": (0.5,)}, rounds=1, draw_map=False)
    w_u = cal.fit.reading.W_u_gain
    assert (w_u == 0.01) if fit_alpha else (w_u > 0.01)
    if fit_alpha:
        # a candidate skips its alpha search only where its five quantities already reach
        # the best's nine (it cannot win): W_u = 0.015 is searched (its five are better)
        hist = cal.history["D_k free"]
        searched = [e for e in hist if e.alpha is not None]
        skipped = [e for e in hist if e.alpha is None]
        assert {e.reading.W_u_gain for e in searched} >= {0.01, 0.015} and skipped
        assert all(e.worst >= cal.best["D_k free"].worst for e in skipped)
        assert cal.best["D_k free"].worst == pytest.approx(math.log(2), rel=1e-9)   # sigma_n fixed
    assert len(made) == len(set(made))
    assert cal.fit.reading == cal.best[cal.best_structure].reading
    assert set(cal.fit.bound) == set(cb.QUANTITIES + cb.SCALED)


@pytest.mark.parametrize("kw, name", [(dict(grid={"W_T_gain": (1.0,)}), "grid"),
                                      (dict(processes=0), "processes"),
                                      (dict(rounds=0), "rounds"),
                                      (dict(fit_alphas=(0.5, 0.7)), "fit_alphas"),
                                      (dict(alphas=(0.7, -1.0, 1.0)), "alphas")])
def test_calibrate_rejects_bad_arguments(kw, name):
    with pytest.raises(ValueError, match=name):
        cb.calibrate(**kw)


def test_evaluation_matches_the_reading_search():
    """The calibration's numbers are evaluate_reading's (same designs, FIT_OPTIONS)."""
    from paperlib.readings import evaluate_reading

    r = Reading(W_u_gain=0.01, controller_feedthrough="zero_with_h2")
    e = cb.evaluate([r], processes=1)[0]
    row = evaluate_reading(r, cb.FIT_OPTIONS)
    assert e.bound == row["bound"]
    assert e.ratios["gamma1"] == pytest.approx(row["bound"]["mixed.gamma1"]
                                               / row["bound"]["hinf_alone.gamma1"])
    d = e.deviations["mixed.gamma2"]
    assert d == pytest.approx(row["bound"]["mixed.gamma2"] / 0.327 - 1)


def test_mixed_design_is_the_alpha_search_point_at_one(tmp_path, monkeypatch):
    """FIT_OPTIONS take the mixed design's probe at alpha = 1 as the alpha sweep does, so the
    evaluation's mixed design and the alpha search's point at alpha = 1 are one design: with a
    design store the alpha search reads it (no new design) and its index bound is the
    evaluation's."""
    from paperlib.paths import STORE_ENV
    from paperlib.synthesis import DesignStore

    monkeypatch.setenv(STORE_ENV, str(tmp_path))
    r = Reading(W_u_gain=0.01)
    e = cb.evaluate([r], processes=1)[0]
    store = DesignStore(tmp_path)
    n = store.count()
    assert n == 3                                      # H-inf alone, H2 alone, mixed
    a = cb.alpha_search(r, (1.0,), processes=1)
    assert store.count() == n                          # read, not designed again
    assert a.index_at_one == pytest.approx(e.bound["mixed.index"], rel=1e-12)
    assert a.gamma2_bound == e.bound["mixed.gamma2"]


# ----------------------------------------------------------------------------- the record
def _calibrated(path, value=0.25, verdict="not reproduced"):
    names = results.TABLE_QUANTITIES
    bound = {n: reference.get(n).value * (value / 0.25) for n in names}
    devs = {n: bound[n] / reference.get(n).value - 1 for n in names}
    results.record_calibrated("D_k free", {"W_u_gain": 0.01, "sigma_n": 1.0}, bound, bound,
                              devs, {"gamma1": 1.3, "gamma2": 1.4},
                              [results.Claim("alpha = 0.7", verdict, "notebook 07")],
                              notebook="07", path=path)


def test_record_calibrated_and_readme_table(tmp_path):
    path = tmp_path / "results.json"
    _calibrated(path)
    data = json.loads(path.read_text())
    q = data["calibrated"]["quantities"]
    assert set(q) == set(results.TABLE_QUANTITIES)
    assert q["mixed.gamma1"]["ours"] == 0.241           # 3 digits (its spread)
    text = results.markdown_table(data)
    lines = text.splitlines()
    assert lines[0].endswith("| calibrated | calibrated deviation |")
    assert "| mixed.gamma1 | 0.241 | not computed | - | - | - | 0.241 | +0.00 |" in lines
    assert "| alpha = 0.7 | not reproduced | notebook 07 |" in lines
    assert "closest reading" in text and "1.3 (gamma1)" in text
    with pytest.raises(ValueError, match="verdict"):
        results.Claim("x", "maybe", "y")
    with pytest.raises(ValueError, match="needs hinf_alone.gamma1"):
        results.record_calibrated("s", {}, {"mixed.gamma1": 0.2}, {}, {}, {}, [], path=path)


def test_stale_compares_the_calibrated_block(tmp_path):
    committed, run = tmp_path / "figures", tmp_path / "run"
    committed.mkdir()
    run.mkdir()
    _calibrated(committed / "results.json")
    _calibrated(run / "results.json")
    assert stale.check(run, committed) == []
    _calibrated(run / "results.json", value=0.3)
    assert any("calibrated.mixed.gamma1.ours" in p for p in stale.check(run, committed))
    _calibrated(run / "results.json", verdict="reproduced")
    assert any("verdicts differ" in p for p in stale.check(run, committed))


def test_load_ignores_a_run_record_without_quantities(tmp_path, monkeypatch):
    """Notebook 07 run alone writes only its calibrated block: the table is still read."""
    monkeypatch.setenv("PAPERLIB_OUTPUT_DIR", str(tmp_path))
    _calibrated(results.results_path())
    from paperlib.paths import committed_results

    assert results.load()["quantities"] == json.loads(committed_results().read_text())["quantities"]
