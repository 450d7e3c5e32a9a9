"""The log-log fit of a sweep (binform_sim.analysis.powerlaw): the t quantile against printed
tables, exact and noisy synthetic power laws with known slopes, and the interval's coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from binform_sim.analysis.powerlaw import fit_power_law, student_t_cdf, student_t_quantile

# t_{0.975, nu} and t_{0.995, nu} as printed in statistics tables
T_TABLE = {
    1: (12.706, 63.657),
    2: (4.303, 9.925),
    3: (3.182, 5.841),
    5: (2.571, 4.032),
    10: (2.228, 3.169),
    30: (2.042, 2.750),
    120: (1.980, 2.617),
}


@pytest.mark.parametrize("nu", sorted(T_TABLE))
def test_t_quantiles_match_the_tables(nu):
    q975, q995 = T_TABLE[nu]
    assert student_t_quantile(0.975, nu) == pytest.approx(q975, abs=6e-4)
    assert student_t_quantile(0.995, nu) == pytest.approx(q995, abs=6e-4)
    assert student_t_quantile(0.025, nu) == pytest.approx(-q975, abs=6e-4)


def test_t_cdf_inverts_the_quantile_and_is_cauchy_for_one_degree():
    for nu in (1, 2.5, 7, 40):
        for p in (0.6, 0.9, 0.99):
            assert student_t_cdf(student_t_quantile(p, nu), nu) == pytest.approx(p, abs=1e-10)
    assert student_t_cdf(1.0, 1) == pytest.approx(0.5 + math.atan(1.0) / math.pi)
    assert student_t_cdf(0.0, 4) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="inside"):
        student_t_quantile(1.0, 3)


def test_an_exact_power_law_gives_its_slope_and_a_zero_width_interval():
    x = np.array([0.016, 0.008, 0.004, 0.002])
    fit = fit_power_law(x, 3.0 * x**1.5)
    assert fit.slope == pytest.approx(1.5, abs=1e-12)
    assert fit.intercept == pytest.approx(math.log(3.0), abs=1e-10)
    assert fit.ci_high - fit.ci_low == pytest.approx(0.0, abs=1e-9)
    assert fit.r_squared == pytest.approx(1.0) and fit.points == 4


def test_a_noisy_power_law_is_inside_its_interval():
    rng = np.random.default_rng(7)
    x = np.geomspace(1e-3, 1e-1, 12)
    y = 0.5 * x**0.8 * np.exp(rng.normal(0.0, 0.1, x.size))
    fit = fit_power_law(x, y)
    assert fit.ci_low < 0.8 < fit.ci_high
    assert 0.0 < fit.ci_high - fit.ci_low < 0.2
    assert fit.slope == pytest.approx(np.polyfit(np.log(x), np.log(y), 1)[0], abs=1e-12)


def test_the_95_percent_interval_covers_the_true_slope_95_percent_of_the_time():
    rng = np.random.default_rng(2024)
    x = np.array([1.0, 2.0, 4.0, 8.0, 16.0])
    trials = 2000
    covered = 0
    for _ in range(trials):
        fit = fit_power_law(x, 2.0 * x**1.0 * np.exp(rng.normal(0.0, 0.2, x.size)))
        covered += fit.ci_low <= 1.0 <= fit.ci_high
    # binomial(2000, 0.95): standard deviation ~0.005; a z-interval (1.96) would cover ~0.88
    assert 0.935 <= covered / trials <= 0.965, covered / trials


def test_two_points_have_a_slope_but_no_interval_and_bad_data_is_refused():
    fit = fit_power_law([1.0, 2.0], [1.0, 4.0])
    assert fit.slope == pytest.approx(2.0) and math.isnan(fit.ci_low)
    assert "no CI with 2 points" in fit.text()
    with pytest.raises(ValueError, match="positive"):
        fit_power_law([1.0, -2.0, 3.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="two distinct"):
        fit_power_law([2.0, 2.0, 2.0], [1.0, 2.0, 3.0])


def test_sweep_fits_one_slope_per_combination_of_the_other_varied_fields():
    from binform_sim.sweep.table import fit_slopes, numeric_axes, varied_axes

    rows = []
    for model, c in (("periodic", 2.0), ("on_change", 3.0)):
        for duration in (20, 30):
            for dt in (0.008, 0.004, 0.002):
                band = c * dt * (1 if duration == 30 else 1.1)
                rows.append(
                    {"dt": dt, "T": duration, "model": model, "agents": 5}
                    | {"status": "ok", "band": band}
                )
    rows.append(
        {"dt": 0.001, "T": 20, "model": "periodic", "agents": 5}
        | {"status": "failed", "band": None}
    )
    axes = ["dt", "T", "model", "agents"]
    assert varied_axes(axes, rows) == ["dt", "T", "model"]  # agents has one value: a setting
    assert numeric_axes(axes, rows) == ["dt", "T"]
    fits = fit_slopes(axes, rows)
    by_dt = {f.fixed: f for f in fits if f.axis == "dt"}
    assert set(by_dt) == {
        (("T", t), ("model", m)) for t in (20, 30) for m in ("periodic", "on_change")
    }
    for f in by_dt.values():
        assert f.fit.slope == pytest.approx(1.0) and f.fit.points == 3  # the failed row is out
    by_t = [f for f in fits if f.axis == "T"]
    assert len(by_t) == 6 and all(f.fit.points == 2 for f in by_t)
    assert all(f.fit.slope == pytest.approx(math.log(1 / 1.1) / math.log(1.5)) for f in by_t)
