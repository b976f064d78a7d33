"""Human-readable outputs of training and evaluation: the markdown report mirroring the
paper's Tables II and III, the ROC plot, an affinity heat-map beside the true S, and the
training curves. Plots use matplotlib's Agg backend (no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cograsp_ms.ce.metrics import KS
from cograsp_ms.writing import atomic_output, write_text_atomic

PAPER = {"top1": 0.8305, "top3": 0.9639, "top5": 0.9922, "random_top1": 0.2000, "random_top3": 0.3002, "random_top5": 0.4111,
         "accuracy": 0.9056, "precision": 0.9202, "recall": 0.9056, "f1": 0.9091, "auc": 0.9602}  # fmt: skip
"""The paper's Tables II and III (held-out 10 % of its training data)."""


def _pct(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{100 * value:.2f}"


def report_markdown(results: dict) -> str:
    top = " | ".join(f"Top-{k} %" for k in KS)
    rows = [f"| CE model (ours) | {' | '.join(_pct(results[f'top{k}']) for k in KS)} |",
            f"| Random, exact expectation (ours) | {' | '.join(_pct(results[f'random_top{k}']) for k in KS)} |",
            f"| CE model (paper) | {' | '.join(_pct(PAPER[f'top{k}']) for k in KS)} |",
            f"| Random (paper) | {' | '.join(_pct(PAPER[f'random_top{k}']) for k in KS)} |"]  # fmt: skip
    names = ("accuracy", "precision", "recall", "f1", "auc")
    return "\n".join([
        f"# CE model evaluation: split `{results['split']}` of `{results['data']}`", "",
        f"Model `{results['model']}`; dataset content_sha256 `{results['data_sha256']}`.", "",
        f"## Top-k success (paper Table II)", "", f"| Method | {top} |", "|---|" + "---|" * len(KS), *rows, "",
        f"{results['topk_scenarios']} of {results['scenarios']} scenarios have a feasible pair and count; "
        f"{results['scenarios_without_feasible']} without one are left out.", "",
        "## Discriminative performance (paper Table III)", "",
        "| | Accuracy % | Precision % | Recall % | F1 % | AUC-ROC % |", "|---|---|---|---|---|---|",
        f"| ours | {' | '.join(_pct(results[n]) for n in names)} |",
        f"| paper | {' | '.join(_pct(PAPER[n]) for n in names)} |", "",
        f"Over {results['pairs']} eligible unordered pairs ({results['feasible_pairs']} feasible), P(D=1) >= "
        f"{results['threshold']:.4f} (the threshold maximising F1 on validation).", "",
    ])  # fmt: skip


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
    """report.md, roc.png and affinity.png in out_dir; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"markdown": out_dir / "report.md", "roc": out_dir / "roc.png", "affinity": out_dir / "affinity.png"}
    write_text_atomic(paths["markdown"], report_markdown(results))
    plot_roc(*curves["roc"], results["auc"], paths["roc"])
    if curves["affinity"] is not None:
        shown = curves["affinity"]
        plot_affinity(shown["A"], shown["S"], paths["affinity"], f"scenario {shown['index']} of {Path(results['data']).name}")
    else:
        del paths["affinity"]
    return {k: str(v) for k, v in paths.items()}
