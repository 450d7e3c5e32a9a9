"""How a band scales with a parameter: a power law y = c x^a fitted on log-log axes.

The paper's analysis is for continuous time; a sampled loop holds each sign for one step, so
the formation error settles in a band instead of at zero (READING_GUIDE, "What to expect
numerically"). A first-order law, band ~ dt, shows as slope a = 1 of log(band) against
log(dt). :func:`fit_power_law` fits that slope by least squares and gives its two-sided
t-based confidence interval; :func:`student_t_quantile` is the t quantile it needs (no SciPy).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class PowerLawFit:
    """log y = intercept + slope log x, fitted to ``points`` points; the slope's confidence
    interval [ci_low, ci_high] at ``confidence`` (NaN with fewer than 3 points)."""

    slope: float
    intercept: float
    stderr: float
    ci_low: float
    ci_high: float
    confidence: float
    points: int
    r_squared: float

    def text(self) -> str:
        """``"0.97 (95 % CI 0.91..1.03, 4 points)"``."""
        level = f"{100 * self.confidence:g} %"
        if math.isnan(self.ci_low):
            return f"{self.slope:.3g} (no CI with {self.points} points)"
        interval = f"{self.ci_low:.3g}..{self.ci_high:.3g}"
        return f"{self.slope:.3g} ({level} CI {interval}, {self.points} points)"


def _beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of the regularized incomplete beta function (modified Lentz)."""
    tiny, eps = 1e-300, 1e-15
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        for numerator in (
            m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1)),
        ):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < eps:
            break
    return h


def incomplete_beta(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b), 0 <= x <= 1."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    front = math.exp(
        math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    )
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_fraction(a, b, x) / a
    return 1.0 - front * _beta_fraction(b, a, 1.0 - x) / b


def student_t_cdf(t: float, nu: float) -> float:
    """P(T <= t) for Student's t with ``nu`` degrees of freedom:
    1 - I_{nu/(nu+t^2)}(nu/2, 1/2) / 2 for t >= 0, by symmetry below."""
    tail = 0.5 * incomplete_beta(nu / 2.0, 0.5, nu / (nu + t * t))
    return 1.0 - tail if t >= 0 else tail


@lru_cache(maxsize=256)
def student_t_quantile(p: float, nu: float) -> float:
    """The t with P(T <= t) = p for ``nu`` > 0 degrees of freedom (0 < p < 1), by bisection
    on :func:`student_t_cdf` to 1e-12."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"p = {p} must be inside (0, 1)")
    if not nu > 0:
        raise ValueError(f"nu = {nu} degrees of freedom must be positive")
    if p < 0.5:
        return -student_t_quantile(1.0 - p, nu)
    low, high = 0.0, 1.0
    while student_t_cdf(high, nu) < p:
        high *= 2.0
    while high - low > 1e-12 * max(1.0, high):
        mid = 0.5 * (low + high)
        if student_t_cdf(mid, nu) < p:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)


def fit_power_law(x: Sequence[float], y: Sequence[float], confidence: float = 0.95) -> PowerLawFit:
    """Least squares of log y on log x (x, y > 0, at least 2 distinct x). The slope's
    standard error is s / sqrt(sum (log x - mean)^2) with s^2 the residual variance over
    n - 2 degrees of freedom, and its interval slope -+ t_{(1+confidence)/2, n-2} stderr."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if xa.shape != ya.shape or xa.ndim != 1:
        raise ValueError("x and y must be two sequences of one length")
    if not (np.all(np.isfinite(xa) & (xa > 0)) and np.all(np.isfinite(ya) & (ya > 0))):
        raise ValueError("a power-law fit needs positive, finite x and y")
    lx, ly = np.log(xa), np.log(ya)
    n = lx.size
    sxx = float(np.sum((lx - lx.mean()) ** 2))
    if n < 2 or sxx == 0.0:
        raise ValueError("a power-law fit needs at least two distinct x values")
    slope = float(np.sum((lx - lx.mean()) * (ly - ly.mean())) / sxx)
    intercept = float(ly.mean() - slope * lx.mean())
    residual = ly - (intercept + slope * lx)
    ss_res = float(np.sum(residual**2))
    ss_tot = float(np.sum((ly - ly.mean()) ** 2))
    r_squared = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    if n < 3:
        nan = float("nan")
        return PowerLawFit(slope, intercept, nan, nan, nan, confidence, n, r_squared)
    stderr = math.sqrt(ss_res / (n - 2) / sxx)
    half = student_t_quantile(0.5 + confidence / 2.0, n - 2) * stderr
    return PowerLawFit(
        slope, intercept, stderr, slope - half, slope + half, confidence, n, r_squared
    )
