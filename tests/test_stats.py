"""Rates with their denominators and intervals (stats.py) and the precision-recall summary."""

import numpy as np
import pytest

from cograsp_ms.ce.metrics import average_precision, pr_curve
from cograsp_ms.stats import bootstrap_interval, format_rate, rate, wilson


def test_wilson_interval_known_values():
    # Wilson (1927) / Newcombe (1998) table: 0 of 10 -> [0, 0.2775], 10 of 10 -> [0.7225, 1]
    assert wilson(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    lo, hi = wilson(81, 263)
    assert (lo, hi) == pytest.approx((0.2553, 0.3662), abs=1e-4)
    assert wilson(0, 0) is None


def test_rate_records_its_counts_and_prints_them():
    r = rate(162, 167)
    assert r["k"] == 162 and r["n"] == 167 and r["rate"] == pytest.approx(162 / 167)
    assert format_rate(r) == "97.0 % (162 of 167; 95 % CI 93.2-98.7)"
    assert rate(0, 0)["rate"] is None and format_rate(rate(0, 0)) == "n/a (0 of 0)"


def test_bootstrap_interval_brackets_the_pooled_statistic_and_is_seeded():
    rng = np.random.default_rng(0)
    units = rng.integers(0, 20, (50, 2))
    share = lambda c: c[0] / c.sum()  # noqa: E731
    ci = bootstrap_interval(units, share, resamples=500, seed=1)
    assert ci[0] < share(units.sum(0)) < ci[1]
    assert ci == bootstrap_interval(units, share, resamples=500, seed=1)


def test_average_precision_against_the_definition():
    rng = np.random.default_rng(3)
    p, y = rng.random(200).round(2), rng.random(200) < 0.3  # rounded: ties enter together
    expected = 0.0
    for t in np.unique(p)[::-1]:
        chosen = p >= t
        gained = (chosen & y).sum() - (p > t)[y].sum()
        expected += gained / y.sum() * (chosen & y).sum() / chosen.sum()
    assert average_precision(p, y) == pytest.approx(expected)
    recall, precision = pr_curve(p, y)
    assert recall[-1] == 1 and precision[-1] == pytest.approx(y.mean())


def test_leave_one_group_out_scores_each_group_with_the_others_threshold():
    from cograsp_ms.ce.calibration import leave_one_group_out, rule_scores
    from cograsp_ms.ce.metrics import best_f1_threshold

    # group "a": feasible pairs score 0.8-0.9, infeasible 0.1; group "b": 0.35 vs 0.1
    a = (np.array([0.9, 0.8, 0.1, 0.1]), np.array([True, True, False, False]))
    b = (np.array([0.35, 0.36, 0.1, 0.12]), np.array([True, True, False, False]))
    out = leave_one_group_out([a, b, a], ["a", "b", "a"])
    assert out["thresholds"] == {"a": best_f1_threshold(*b), "b": best_f1_threshold(np.r_[a[0], a[0]], np.r_[a[1], a[1]])}
    # "b" judged by the threshold fitted on "a" (0.8) misses both its feasible pairs
    assert out["recall"]["k"] == 4 and out["recall"]["n"] == 6 and out["precision"]["rate"] == 1.0
    A = np.array([[-np.inf, 2.0, 1.0], [2.0, -np.inf, 0.0], [1.0, 0.0, -np.inf]])
    S = np.array([[0, 1, 0], [1, 0, 0], [0, 0, 0]], bool)
    values, labels = rule_scores(A, S, 1.0, "relative")
    assert values.max() == 0.0 and labels.tolist() == [True, False, False]
