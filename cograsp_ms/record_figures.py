"""What a result record (docs/results/NAME.json, results.py) says: its top-k rates over all
its scenarios, its headline figure and the checkpoint it evaluated; shared by the results
pages (results.py) and the model cards (model_card.py)."""

from __future__ import annotations

import shlex
from pathlib import Path

from cograsp_ms.policies.pair_policies import MODEL_POLICIES

KINDS = ("offline", "physics")
KS = (1, 3, 5)


def percent(r: dict | None, unit: str = "") -> str:
    """'90.0 [85.9, 93.3]' (a stats.rate; `unit` after the rate), or a dash."""
    if r is None or not r.get("n"):
        return "–"
    lo, hi = r["ci95"]
    return f"{100 * r['rate']:.1f}{unit} [{100 * lo:.1f}, {100 * hi:.1f}]"


def top_rates(entry: dict, policy: str | None = None) -> tuple[dict, int]:
    """The top-k rates over all scenarios of a record (as physics counts them) and N."""
    result = entry["result"]
    if entry["kind"] == "offline":
        rates = {k: result["intervals"][f"top{k}_all"] for k in KS}
        return rates, result["scenarios"]
    eps = result["policies"][policy or result["policy"]]
    return {k: eps["intervals"].get(f"top{k}") for k in KS}, eps["scenarios"]


def model_of(entry: dict) -> str | None:
    """File name of the CE checkpoint a record evaluated, None if it evaluated none: an
    offline record names it; a physics one that ran the ce policy names it in its output
    (older records: in their command's --model, else the bundled default of their day,
    unknown now)."""
    result = entry["result"]
    if entry["kind"] == "offline":
        return Path(str(result.get("model", ""))).name or None
    if not set(result["policies"]) & set(MODEL_POLICIES):
        return None
    if result.get("model"):
        return Path(result["model"]).name
    words = shlex.split(entry.get("command", ""))
    given = [w.split("=", 1)[1] for w in words if w.startswith("--model=")]
    given += [words[k + 1] for k, w in enumerate(words[:-1]) if w == "--model"]
    return Path(given[-1]).name if given else None


def headline(entry: dict) -> str:
    """'top-1 60 of 64 (93.8 % [85.0, 97.5])' over all the record's scenarios; physics:
    'success@1 ...'."""
    r = top_rates(entry)[0][1]
    word = "top-1" if entry["kind"] == "offline" else "success@1"
    return f"{word} {r['k']} of {r['n']} ({percent(r, unit=' %')})" if r and r.get("n") else f"{word} –"
