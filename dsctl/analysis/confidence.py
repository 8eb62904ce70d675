"""95% confidence intervals for what sampling estimates.

A probability (the share of runs that end one way, or follow one trace) gets the Wilson score
interval: unlike the textbook p ± z·sqrt(p(1-p)/n) it never leaves [0, 1] and has a positive width
when no run, or every run, ended that way. A mean (the run length) gets Student's t interval,
mean ± t(0.975, n-1)·s/sqrt(n) with the sample standard deviation s; with fewer than two runs it is
unbounded.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

LEVEL = 0.95
Z = 1.959963984540054  # the 0.975 quantile of the standard normal distribution


@dataclass(frozen=True)
class Estimate:
    """An estimated value with its 95% confidence interval [low, high]."""

    value: float
    low: float
    high: float
    method: str  # "wilson" | "t"

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2


def wilson(successes: int, n: int) -> Estimate:
    """The Wilson score interval for a binomial proportion ``successes / n``."""
    if n <= 0:
        return Estimate(math.nan, 0.0, 1.0, "wilson")
    p = successes / n
    z2 = Z * Z
    denom = 1 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = Z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    # the exact ends at 0 and n (rounding must not push them inside)
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return Estimate(p, low, high, "wilson")


def t_quantile(df: int) -> float:
    """The 0.975 quantile of Student's t distribution with ``df`` degrees of freedom."""
    if df <= 0:
        return math.inf
    from scipy.special import stdtrit  # only when a mean is estimated

    return float(stdtrit(df, 0.975))


def mean_interval(counts: Iterable[tuple[int, int]]) -> Estimate:
    """Student's t interval for the mean of a sample given as (value, how often) pairs."""
    pairs = [(v, c) for v, c in counts if c]
    n = sum(c for _, c in pairs)
    if n == 0:
        return Estimate(math.nan, -math.inf, math.inf, "t")
    mean = sum(v * c for v, c in pairs) / n
    if n == 1:
        return Estimate(mean, -math.inf, math.inf, "t")
    var = sum(c * (v - mean) ** 2 for v, c in pairs) / (n - 1)
    half = t_quantile(n - 1) * math.sqrt(var / n)
    return Estimate(mean, mean - half, mean + half, "t")


def precise_enough(probabilities: Iterable[Estimate], mean: Estimate, precision: float) -> bool:
    """The stopping rule of ``--precision``: every probability's half-width at most ``precision``, and
    the mean's half-width at most ``precision`` times the mean (a relative precision: the run length
    is counted in actions, not on the scale of a probability)."""
    if any(not e.half_width <= precision for e in probabilities):
        return False
    if mean.half_width == 0:
        return True
    return mean.half_width <= precision * abs(mean.value)


__all__ = ["LEVEL", "Estimate", "wilson", "mean_interval", "precise_enough", "t_quantile"]
