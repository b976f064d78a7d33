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
AUC-ROC as the rank statistic (Mann-Whitney U, ties counted half).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cograsp_ms.ce.checkpoint import CheckpointError, load_model
from cograsp_ms.ce.data import SPLITS, dataset_sha256, load_scenarios, split_indices
from cograsp_ms.ce.loss import eligible
from cograsp_ms.ce.ranking import pair_scores, ranked_pairs
from cograsp_ms.dataset.torch_data import ScenarioDataset
from cograsp_ms.errors import InputError

KS = (1, 3, 5)


def topk_hits(A: np.ndarray, S: np.ndarray, ks=KS) -> dict[int, bool]:
    pairs = ranked_pairs(A, max(ks))
    hit = [bool(S[i, j] or S[j, i]) for i, j in pairs]
    return {k: any(hit[:k]) for k in ks}


def random_topk(S: np.ndarray, handle: np.ndarray, ks=KS) -> dict[int, float]:
    """Exact success probability of k distinct uniformly drawn eligible unordered pairs."""
    upper = np.triu(eligible(handle), 1)
    n, f = int(upper.sum()), int(((S | S.T) & upper).sum())
    out = {}
    for k in ks:
        miss = 1.0  # C(n - f, k) / C(n, k) as a product, exact in floats for any n
        for t in range(min(k, n)):
            miss *= max(n - f - t, 0) / (n - t)
        out[k] = 1.0 - miss
    return out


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


def classification(p: np.ndarray, y: np.ndarray, threshold: float) -> dict:
    predicted = p >= threshold
    tp, fp = int((predicted & y).sum()), int((predicted & ~y).sum())
    fn, tn = int((~predicted & y).sum()), int((~predicted & ~y).sum())
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    return {"accuracy": (tp + tn) / max(len(p), 1), "precision": precision, "recall": recall,
            "f1": 2 * precision * recall / (precision + recall) if precision + recall else 0.0}  # fmt: skip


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
    maximising F1 on these scenarios, as training does on validation), AUC and counts;
    curves holds the ROC and the affinity of the scenario with the most feasible pairs."""
    tau = model.config.tau
    hits, chance, probabilities, labels = {k: [] for k in KS}, {k: [] for k in KS}, [], []
    shown = None
    for index, s in enumerate(scenarios):
        S, handle = np.asarray(s["S"], dtype=bool), np.asarray(s["handle"])
        A = model.affinity(s["map"], s["V"], s["G"], s["handle"]).double().numpy()
        if shown is None or S.sum() > shown["S"].sum():
            shown = {"A": A, "S": S, "index": int(s.get("index", index))}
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
    out |= classification(p, y, threshold) | {"auc": auc_roc(p, y), "threshold": float(threshold)}
    out |= {"scenarios": len(scenarios), "topk_scenarios": with_feasible, "scenarios_without_feasible": len(scenarios) - with_feasible,
            "pairs": int(len(y)), "feasible_pairs": int(y.sum())}  # fmt: skip
    return out, {"roc": roc_curve(p, y), "affinity": shown}


def evaluate_model(data_path: str | Path, model_path: str | Path, split: str = "test", out_dir: str | Path | None = None) -> dict:
    """Offline metrics of a checkpoint on a split of a dataset file; with `out_dir`, also the
    markdown report, the ROC plot and an affinity heat-map there. "train", "val" and "test"
    are the checkpoint's own split of its training dataset; any other dataset (e.g. the
    generalization split) is evaluated whole, with split "all"."""
    if split not in SPLITS:
        raise InputError(f"--split: expected one of {SPLITS}, got {split!r}")
    model, checkpoint = load_model(model_path)
    sha = dataset_sha256(data_path)
    if split != "all" and sha != checkpoint["data_sha256"]:
        raise InputError(f"--data {data_path}: not the dataset {model_path} was trained on, so it has no {split} split "
                         "of that training; evaluate it whole with --split all")  # fmt: skip
    if checkpoint.get("threshold") is None:
        raise CheckpointError(f"{model_path}: a checkpoint of an unfinished run (no validation threshold); rerun its training command to finish it")
    stored = checkpoint.get("info", {}).get("split")
    if split == "all":
        indices, protocol = list(range(len(ScenarioDataset(data_path)))), None
    elif stored is not None:
        indices, protocol = stored[split], stored["protocol"]
    else:  # a version-1 checkpoint: the paper's split, recomputed from its seed
        indices, protocol = split_indices(data_path, checkpoint["config"])[split], checkpoint["config"].protocol
    results, curves = scenario_metrics(model, load_scenarios(data_path, indices), checkpoint["threshold"])
    results |= {"split": split, "protocol": protocol, "data": str(data_path), "data_sha256": sha, "model": str(model_path)}
    if out_dir is not None:
        from cograsp_ms.ce.report import write_evaluation

        results["report"] = write_evaluation(results, curves, Path(out_dir))
    return results
