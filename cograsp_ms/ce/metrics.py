"""Offline metrics of a CE model (paper Tables II and III), numpy only.

Top-k success: at least one truly feasible pair among the model's k best distinct
unordered pairs (ranking.py). The random baseline draws k distinct pairs uniformly from the
same eligible pairs (other handle), so its success is exactly 1 - C(n - f, k) / C(n, k)
with n eligible and f feasible pairs. Scenarios without a feasible pair cannot count
either way: they are left out of top-k and counted.

Classification is over the same eligible unordered pairs, each scored as it is ranked
(ranking.py: the mean of A_ij and A_ji) through the training's P(D = 1) = sigmoid(. / tau):
accuracy, precision, recall and F1 at the threshold that maximises F1 on
the validation split (chosen when training ends and stored in the checkpoint), and
AUC-ROC as the rank statistic (Mann-Whitney U, ties counted half), and average precision.
Every rate also comes with its n of N and a 95 % interval (stats.py).

Screened top-k (where the file holds each pair's reason): the same over the pairs that
pass the planner's screens (reasons.SCREENS: other handle, bases apart, grasps that hold,
both candidates able to carry the object alone), as the `ce_screened` policy ranks them;
exact from the labels, since a pair fails a screen exactly when its reason is one of
them. Its random baseline draws from the same screened pairs.
"""

from __future__ import annotations

import numpy as np

from cograsp_ms.ce.loss import eligible
from cograsp_ms.ce.ranking import pair_scores, ranked_pairs
from cograsp_ms.reasons import SCREENS
from cograsp_ms.stats import bootstrap_interval, rate

KS = (1, 3, 5)


def topk_hits(A: np.ndarray, S: np.ndarray, ks=KS) -> dict[int, bool]:
    pairs = ranked_pairs(A, max(ks))
    hit = [bool(S[i, j] or S[j, i]) for i, j in pairs]
    return {k: any(hit[:k]) for k in ks}


def passes_screens(reason: np.ndarray) -> np.ndarray:
    """(m, m) bool: the pairs whose reason code is none of the screens (reasons.SCREENS)."""
    return ~np.isin(reason, [r.code for r in SCREENS])


def screened(A: np.ndarray, reason: np.ndarray) -> np.ndarray:
    """A with every pair a screen rules out at -inf, so no ranking reads it."""
    return np.where(passes_screens(reason), np.asarray(A, dtype=float), -np.inf)


def random_topk(S: np.ndarray, handle: np.ndarray, ks=KS, allowed: np.ndarray | None = None) -> dict[int, float]:
    """Exact success probability of k distinct uniformly drawn eligible unordered pairs
    (and, with an `allowed` (m, m) mask, allowed ones)."""
    upper = np.triu(eligible(handle) if allowed is None else eligible(handle) & allowed, 1)
    n, f = int(upper.sum()), int(((S | S.T) & upper).sum())
    return {k: random_hit_probability(n, f, k) for k in ks}


def random_hit_probability(n: int, f: int, k: int) -> float:
    """Probability that k distinct draws from n items, f of them feasible, hold a feasible
    one: 1 - C(n - f, k) / C(n, k), as a product (exact in floats for any n)."""
    miss = 1.0
    for t in range(min(k, n)):
        miss *= max(n - f - t, 0) / (n - t)
    return 1.0 - miss


def pair_probabilities(A: np.ndarray, S: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """(P(D = 1), label) of every eligible unordered pair."""
    i, j, score = pair_scores(A)
    return 1.0 / (1.0 + np.exp(-score / tau)), S[i, j] | S[j, i]


def _cumulative(p: np.ndarray, y: np.ndarray):
    """True and false positives when predicting p >= each distinct score, highest first."""
    if len(p) == 0:
        return p, np.zeros(0, int), np.zeros(0, int)
    order = np.argsort(-p, kind="stable")
    p, y = p[order], y[order]
    last = np.r_[np.flatnonzero(np.diff(p)), len(p) - 1]  # last index of each run of equal scores
    return p[last], np.cumsum(y)[last], np.cumsum(~y)[last]


def best_f1_threshold(p: np.ndarray, y: np.ndarray) -> float:
    """The score t maximising F1 of the rule p >= t (0.5 when there is no positive)."""
    if len(p) == 0 or not y.any():
        return 0.5
    scores, tp, fp = _cumulative(p, y)
    f1 = 2 * tp / (tp + fp + y.sum())
    return float(scores[int(np.argmax(f1))])


def confusion(p: np.ndarray, y: np.ndarray, threshold: float) -> np.ndarray:
    """(tp, fp, fn, tn) of the rule p >= threshold."""
    predicted = p >= threshold
    return np.array([(predicted & y).sum(), (predicted & ~y).sum(), (~predicted & y).sum(), (~predicted & ~y).sum()], dtype=np.int64)


def f1_of(counts: np.ndarray) -> float:
    tp, fp, fn, _ = counts
    return float(2 * tp / (2 * tp + fp + fn)) if tp else 0.0


def classification(p: np.ndarray, y: np.ndarray, threshold: float) -> dict:
    tp, fp, fn, tn = (int(v) for v in confusion(p, y, threshold))
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    return {"accuracy": (tp + tn) / max(len(p), 1), "precision": precision, "recall": recall, "f1": f1_of(np.array([tp, fp, fn, tn]))}


def classification_rates(per_scenario: np.ndarray) -> dict:
    """Accuracy, precision and recall as rates with counts and Wilson intervals (stats.py;
    over pairs, which a scenario's clustering makes optimistic), and F1 with a bootstrap
    interval over scenarios, from per-scenario (tp, fp, fn, tn)."""
    tp, fp, fn, tn = (int(v) for v in per_scenario.sum(0)) if len(per_scenario) else (0, 0, 0, 0)
    return {
        "accuracy": rate(tp + tn, tp + fp + fn + tn),
        "precision": rate(tp, tp + fp),
        "recall": rate(tp, tp + fn),
        "f1": {"rate": f1_of(np.array([tp, fp, fn, tn])), "ci95": bootstrap_interval(per_scenario, f1_of), "interval": "bootstrap over scenarios"},
    }


def average_precision(p: np.ndarray, y: np.ndarray) -> float:
    """Area under the precision-recall step curve: sum over thresholds of precision times
    the recall gained (ties of equal score enter together)."""
    if not y.any():
        return float("nan")
    _, tp, fp = _cumulative(p, y)
    recall = tp / y.sum()
    return float(np.sum(np.diff(np.r_[0.0, recall]) * tp / (tp + fp)))


def pr_curve(p: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(recall, precision) at every distinct threshold, highest first."""
    _, tp, fp = _cumulative(p, y)
    return tp / max(y.sum(), 1), tp / np.maximum(tp + fp, 1)


def auc_roc(p: np.ndarray, y: np.ndarray) -> float:
    positives, negatives = int(y.sum()), int((~y).sum())
    if positives == 0 or negatives == 0:
        return float("nan")
    _, inverse, counts = np.unique(p, return_inverse=True, return_counts=True)
    ends = np.cumsum(counts)
    ranks = ((ends - counts + 1 + ends) / 2)[inverse]  # 1-based, ties get their mean rank
    return float((ranks[y].sum() - positives * (positives + 1) / 2) / (positives * negatives))


def roc_curve(p: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(false positive rate, true positive rate) from (0, 0) to (1, 1)."""
    _, tp, fp = _cumulative(p, y)
    return np.r_[0.0, fp / max((~y).sum(), 1)], np.r_[0.0, tp / max(y.sum(), 1)]


def scenario_metrics(model, scenarios, threshold: float | None = None) -> tuple[dict, dict]:
    """(metrics, curves): top-k, random top-k, classification at `threshold` (None: the one
    maximising F1 on these scenarios, as training does on validation), AUC, average
    precision and counts; `intervals` gives each rate with its n of N and 95 % interval,
    top-k both over scenarios with a feasible pair and over all (those without one count
    as misses, as they do in physics). Curves hold the ROC, the precision-recall curve and
    the affinity of the scenario with the most feasible pairs, and `scored` every
    scenario's (A, S)."""
    tau = model.config.tau
    hits, chance, probabilities, labels, scored = {k: [] for k in KS}, {k: [] for k in KS}, [], [], []
    screened_hits, screened_chance = {k: [] for k in KS}, {k: [] for k in KS}
    shown = None
    for s in scenarios:
        S, handle = np.asarray(s.S, dtype=bool), np.asarray(s.handle)
        A = model.affinity(s.map, s.V, s.G, s.handle).double().numpy()
        scored.append((A, S))
        if s.reason is not None and S.any():
            for k, value in topk_hits(screened(A, s.reason), S).items():
                screened_hits[k].append(value)
            for k, value in random_topk(S, handle, allowed=passes_screens(s.reason)).items():
                screened_chance[k].append(value)
        if shown is None or S.sum() > shown["S"].sum():
            shown = {"A": A, "S": S, "index": s.index}
        p, y = pair_probabilities(A, S, tau)
        probabilities.append(p)
        labels.append(y)
        if y.any():
            for k, value in topk_hits(A, S).items():
                hits[k].append(value)
            for k, value in random_topk(S, handle).items():
                chance[k].append(value)
    p, y = np.concatenate(probabilities or [np.zeros(0)]), np.concatenate(labels or [np.zeros(0, bool)])
    with_feasible = len(hits[KS[0]])
    threshold = best_f1_threshold(p, y) if threshold is None else threshold
    out = {f"top{k}": float(np.mean(hits[k])) if with_feasible else float("nan") for k in KS}
    out |= {f"random_top{k}": float(np.mean(chance[k])) if with_feasible else float("nan") for k in KS}
    out |= classification(p, y, threshold) | {"auc": auc_roc(p, y), "average_precision": average_precision(p, y), "threshold": float(threshold)}
    out |= {
        "scenarios": len(scenarios),
        "topk_scenarios": with_feasible,
        "scenarios_without_feasible": len(scenarios) - with_feasible,
        "pairs": int(len(y)),
        "feasible_pairs": int(y.sum()),
    }
    per_scenario = np.array([confusion(ps, ys, threshold) for ps, ys in zip(probabilities, labels)]).reshape(-1, 4)
    intervals = {f"top{k}": rate(sum(hits[k]), with_feasible) for k in KS}
    intervals |= {f"top{k}_all": rate(sum(hits[k]), len(scenarios)) for k in KS}
    out["intervals"] = intervals | classification_rates(per_scenario)
    if all(s.reason is not None for s in scenarios) and with_feasible:
        out["screened"] = {f"top{k}": rate(sum(screened_hits[k]), with_feasible) for k in KS}
        out["screened"] |= {f"random_top{k}": float(np.mean(screened_chance[k])) for k in KS}
    return out, {"roc": roc_curve(p, y), "pr": pr_curve(p, y), "affinity": shown, "scored": scored}
