"""Thresholds for "is this pair feasible?" that hold on objects the model never saw.

The threshold stored at training maximises F1 on validation scenarios of the training
objects; on new objects the scores shift and that threshold passes many infeasible pairs
(precision falls while the ranking stays good). Two rules, each calibrated on held-out
objects only:

- `absolute`: P(D = 1) >= t, one t for all scenarios (the stored rule);
- `relative`: the pair's score measured from the best pair of its own scenario,
  (s - max s) / tau >= t, so a scenario-wide shift of the scores cancels.

`leave_one_group_out` fits t on every group but one (e.g. all objects but one, by F1) and
applies it to the one left out, for each group in turn, and pools the confusion counts:
no scenario is scored with a threshold fitted on its own object.
"""

from __future__ import annotations

import numpy as np

from cograsp_ms.ce.metrics import best_f1_threshold, classification_rates, confusion
from cograsp_ms.ce.ranking import pair_scores

RULES = ("absolute", "relative")


def rule_scores(A: np.ndarray, S: np.ndarray, tau: float, rule: str) -> tuple[np.ndarray, np.ndarray]:
    """(value the rule thresholds, label) of every eligible unordered pair of a scenario."""
    i, j, score = pair_scores(A)
    label = S[i, j] | S[j, i]
    if rule == "absolute":
        return 1.0 / (1.0 + np.exp(-score / tau)), label
    return (score - (score.max() if len(score) else 0.0)) / tau, label


def leave_one_group_out(scored: list[tuple[np.ndarray, np.ndarray]], groups: list) -> dict:
    """Pooled classification of held-out-group thresholds: {"thresholds": {group: t},
    accuracy / precision / recall / f1 as stats rates}. `scored` is per scenario (values,
    labels) of one rule."""
    names = sorted(set(groups), key=str)
    thresholds, per_scenario = {}, []
    for held in names:
        fit = [s for s, g in zip(scored, groups) if g != held]
        values = np.concatenate([v for v, _ in fit] or [np.zeros(0)])
        labels = np.concatenate([y for _, y in fit] or [np.zeros(0, bool)])
        thresholds[str(held)] = t = best_f1_threshold(values, labels)
        per_scenario += [confusion(v, y, t) for (v, y), g in zip(scored, groups) if g == held]
    return {"thresholds": thresholds, **classification_rates(np.array(per_scenario).reshape(-1, 4))}
