"""Rates reported with their denominator and a 95 % interval, so a figure from 14 or 58
scenarios is never read as if it came from thousands.

`rate(k, n)` is the one record every offline and physical figure uses: the fraction, the
counts and the Wilson score interval (good at small n and at rates near 0 or 1, where the
normal approximation fails). Statistics that are not a single proportion (F1) get a
bootstrap over scenarios, the unit that is drawn independently (pairs of one scenario are
not).
"""

from __future__ import annotations

import math

import numpy as np

Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float] | None:
    """Wilson score interval of k successes in n trials (None for n = 0)."""
    if n == 0:
        return None
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate(k: int, n: int) -> dict:
    """{"rate", "k", "n", "ci95"}; rate and interval are None when n = 0."""
    return {"rate": k / n if n else None, "k": int(k), "n": int(n), "ci95": wilson(k, n)}


def format_rate(r: dict, digits: int = 1) -> str:
    """'97.0 % (162 of 167; 95 % CI 93.2-98.7)'."""
    if r["n"] == 0:
        return "n/a (0 of 0)"
    lo, hi = r["ci95"]
    f = f"{{:.{digits}f}}"
    return f"{f.format(100 * r['rate'])} % ({r['k']} of {r['n']}; 95 % CI {f.format(100 * lo)}-{f.format(100 * hi)})"


def format_bootstrap(r: dict, digits: int = 1) -> str:
    """'76.8 % (95 % CI 75.2-78.4, bootstrap over scenarios)' of {"rate", "ci95", "interval"}."""
    if r.get("rate") is None:
        return "n/a"
    f, ci = f"{{:.{digits}f}}", r.get("ci95")
    interval = "n/a" if ci is None else f"{f.format(100 * ci[0])}-{f.format(100 * ci[1])}"
    return f"{f.format(100 * r['rate'])} % (95 % CI {interval}, {r['interval']})"


def bootstrap_interval(per_unit: np.ndarray, statistic, resamples: int = 2000, seed: int = 0) -> tuple[float, float] | None:
    """Percentile 95 % interval of `statistic(rows summed over a resample of units)`:
    per_unit is (units, ...) counts, e.g. tp / fp / fn per scenario."""
    if len(per_unit) == 0:
        return None
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, len(per_unit), (resamples, len(per_unit)))
    values = np.array([statistic(per_unit[d].sum(0)) for d in draws], dtype=float)
    values = values[np.isfinite(values)]
    return (float(np.percentile(values, 2.5)), float(np.percentile(values, 97.5))) if len(values) else None
