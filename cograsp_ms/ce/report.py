"""Human-readable outputs of training and evaluation: the markdown report mirroring the
paper's Tables II and III, the ROC plot, an affinity heat-map beside the true S, and the
training curves. Plots use matplotlib's Agg backend (no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cograsp_ms.stats import format_bootstrap, format_rate
from cograsp_ms.writing import atomic_output, write_text_atomic

PAPER = {
    "top1": 0.8305,
    "top3": 0.9639,
    "top5": 0.9922,
    "random_top1": 0.2000,
    "random_top3": 0.3002,
    "random_top5": 0.4111,
    "accuracy": 0.9056,
    "precision": 0.9202,
    "recall": 0.9056,
    "f1": 0.9091,
    "auc": 0.9602,
}
"""The paper's Tables II and III (held-out 10 % of its training data)."""


def _pct(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{100 * value:.2f}"


def _ks(results: dict) -> list[int]:
    """The k of the results' top-k (read from them: this module does not import metrics.py)."""
    return sorted(int(key[3:]) for key in results if key.startswith("top") and key[3:].isdigit())


def report_markdown(results: dict) -> str:
    ks = _ks(results)
    top = " | ".join(f"Top-{k} %" for k in ks)
    rows = [
        f"| CE model (ours) | {' | '.join(_pct(results[f'top{k}']) for k in ks)} |",
        f"| Random, exact expectation (ours) | {' | '.join(_pct(results[f'random_top{k}']) for k in ks)} |",
        f"| CE model (paper) | {' | '.join(_pct(PAPER[f'top{k}']) for k in ks)} |",
        f"| Random (paper) | {' | '.join(_pct(PAPER[f'random_top{k}']) for k in ks)} |",
    ]
    names = ("accuracy", "precision", "recall", "f1", "auc")
    intervals = results["intervals"]
    rates = [f"| top-{k}, scenarios with a feasible pair | {format_rate(intervals[f'top{k}'])} |" for k in ks]
    rates += [f"| top-{k}, all scenarios (none feasible = miss) | {format_rate(intervals[f'top{k}_all'])} |" for k in ks]
    if "screened" in results:
        rates += [
            f"| top-{k} of `ce_screened` (screened pairs), scenarios with a feasible pair | {format_rate(results['screened'][f'top{k}'])} |"
            for k in ks
        ]
    rates += [f"| {n} (pairs) | {format_rate(intervals[n], 2)} |" for n in ("accuracy", "precision", "recall")]
    rates.append(f"| F1 | {format_bootstrap(intervals['f1'], 2)} |")
    protocol = f" under protocol `{results['protocol']}`" if results.get("protocol") else ""
    return "\n".join(
        [
            f"# CE model evaluation: split `{results['split']}` of `{results['data']}`{protocol}",
            "",
            f"Model `{results['model']}`; dataset content_sha256 `{results['data_sha256']}`.",
            "",
            "## Top-k success (paper Table II)",
            "",
            f"| Method | {top} |",
            "|---|" + "---|" * len(ks),
            *rows,
            "",
            f"{results['topk_scenarios']} of {results['scenarios']} scenarios have a feasible pair and count; "
            f"{results['scenarios_without_feasible']} without one are left out (the paper's physical tables count them as misses: below).",
            "",
            "## Discriminative performance (paper Table III)",
            "",
            "| | Accuracy % | Precision % | Recall % | F1 % | AUC-ROC % |",
            "|---|---|---|---|---|---|",
            f"| ours | {' | '.join(_pct(results[n]) for n in names)} |",
            f"| paper | {' | '.join(_pct(PAPER[n]) for n in names)} |",
            "",
            f"Over {results['pairs']} eligible unordered pairs ({results['feasible_pairs']} feasible), P(D=1) >= "
            f"{results['threshold']:.4f} (the threshold maximising F1 on validation); average precision "
            f"{_pct(results['average_precision'])} %.",
            "",
            "## Every rate with its denominator and 95 % interval",
            "",
            "| | value |",
            "|---|---|",
            *rates,
            "",
            "Wilson score intervals; the pair-level ones treat pairs as independent, which pairs of one scenario are not.",
            "",
        ]
    )


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight", format="png")


def plot_roc(fpr: np.ndarray, tpr: np.ndarray, auc: float, path: Path) -> None:
    plt = _figure()
    fig, ax = plt.subplots(figsize=(4, 4))
    ax.plot(fpr, tpr, label=f"CE model (AUC {auc:.3f})")
    ax.plot([0, 1], [0, 1], "--", color="grey", label="chance")
    ax.set(xlabel="false positive rate", ylabel="true positive rate", title="ROC, eligible pairs")
    ax.legend(loc="lower right")
    _save(fig, path)
    plt.close(fig)


def plot_pr(recall: np.ndarray, precision: np.ndarray, average_precision: float, threshold_point, path: Path) -> None:
    plt = _figure()
    fig, ax = plt.subplots(figsize=(4, 4))
    ax.plot(recall, precision, label=f"CE model (AP {average_precision:.3f})")
    if threshold_point is not None:
        ax.plot(*threshold_point, "o", color="C3", label="at the stored threshold")
    ax.set(xlabel="recall", ylabel="precision", title="precision-recall, eligible pairs", xlim=(0, 1), ylim=(0, 1.02))
    ax.legend(loc="lower left")
    _save(fig, path)
    plt.close(fig)


def plot_affinity(A: np.ndarray, S: np.ndarray, path: Path, title: str) -> None:
    plt = _figure()
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4.2))
    shown = np.where(np.isfinite(A), A, np.nan)
    image = left.imshow(shown, cmap="viridis", interpolation="nearest")
    left.set(title="affinity A (same handle blank)", xlabel="context j", ylabel="centre i")
    fig.colorbar(image, ax=left, fraction=0.046)
    right.imshow(S, cmap="gray_r", interpolation="nearest")
    right.set(title=f"true S ({int(S.sum())} feasible)", xlabel="context j")
    fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)


def plot_curves(history: list[dict], path: Path) -> None:
    plt = _figure()
    fig, (loss, lr) = plt.subplots(1, 2, figsize=(9, 3.5))
    epochs = [row["epoch"] for row in history]
    loss.plot(epochs, [row["train_loss"] for row in history], label="train")
    loss.plot(epochs, [row["val_loss"] for row in history], label="validation")
    loss.set(xlabel="epoch", ylabel="loss per centre", title="negative-sampling loss")
    loss.legend()
    lr.plot(epochs, [row["lr"] for row in history])
    lr.set(xlabel="epoch", ylabel="learning rate", yscale="log", title="ReduceLROnPlateau")
    _save(fig, path)
    plt.close(fig)


def write_evaluation(results: dict, curves: dict, out_dir: Path) -> dict:
    """report.md, roc.png, pr.png and affinity.png in out_dir; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"markdown": out_dir / "report.md", "roc": out_dir / "roc.png", "pr": out_dir / "pr.png", "affinity": out_dir / "affinity.png"}
    write_text_atomic(paths["markdown"], report_markdown(results))
    plot_roc(*curves["roc"], results["auc"], paths["roc"])
    plot_pr(*curves["pr"], results["average_precision"], (results["recall"], results["precision"]), paths["pr"])
    if curves["affinity"] is not None:
        shown = curves["affinity"]
        plot_affinity(shown["A"], shown["S"], paths["affinity"], f"scenario {shown['index']} of {Path(results['data']).name}")
    else:
        del paths["affinity"]
    return {k: str(v) for k, v in paths.items()}
