"""Numbers and the report of an evaluation, computed from its episodes alone.

`summarise` gives success@k per policy (the first physical success within k attempts),
per object and per table (at the largest k: the paper's Fig. 8), success against the
number of candidates (Fig. 9), the planner's label against the physical outcome of
every executed pair (a planned pair that fails in physics is a disagreement, listed
with its reason; a pair the planner rejects is never executed, so the other direction
is not measured), failure reasons, and planner calls and seconds until the first
success, compared on the scenarios where every policy succeeded. `write_report` writes
report.md and its figures.
"""

from __future__ import annotations

import os
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from cograsp_ms.stats import format_rate, rate
from cograsp_ms.writing import atomic_output, write_text_atomic


def success_at(episodes: list[dict], k: int) -> float | None:
    return success_rate(episodes, k)["rate"]


def success_rate(episodes: list[dict], k: int) -> dict:
    """success@k as stats.rate: the fraction, n of N and its Wilson 95 % interval."""
    return rate(sum(e["first_success"] is not None and e["first_success"] <= k for e in episodes), len(episodes))


def summarise(episodes: list[dict], names: list[str], ks: list[int]) -> dict:
    """The JSON of `cograsp evaluate`: the evaluated policy (names[0]) first-class, the
    others (random, brute force, ...) beside it."""
    by_policy = {n: sorted((e for e in episodes if e["policy"] == n), key=lambda e: e["index"]) for n in names}
    top, primary = max(ks), by_policy[names[0]]
    out = {"policy": names[0], "episodes": len(primary), "k": list(ks)}
    for k in ks:
        out[f"top{k}"] = success_at(primary, k)
        out[f"random_top{k}"] = success_at(by_policy.get("random", []), k)
    out["policies"] = {
        n: {**{f"top{k}": success_at(eps, k) for k in ks}, "scenarios": len(eps), "intervals": {f"top{k}": success_rate(eps, k) for k in ks}}
        for n, eps in by_policy.items()
    }
    out["per_object"] = _grouped(by_policy, lambda e: e["object"], top)
    out["per_table"] = _grouped(by_policy, lambda e: f"{e['scene']}/t{e['table']}", top)
    out["agreement"] = agreement(episodes)
    out["reasons"] = {
        n: dict(Counter(_failure(a) for e in eps for a in e["attempts"] if not a["success"]).most_common()) for n, eps in by_policy.items()
    }
    out["cost_to_success"] = cost_to_success(by_policy)
    out["policy_errors"] = {
        n: [{"scenario": e["scenario"], "error": e["policy_error"]} for e in eps if e.get("policy_error")] for n, eps in by_policy.items()
    }
    return out


def _failure(attempt: dict) -> str:
    """A failed attempt's reason; an unplannable pair's with the planner's reason."""
    return attempt["reason"] if attempt["executed"] else f"{attempt['reason']}/{attempt['planned']}"


def _grouped(by_policy: dict, key, k: int) -> dict:
    groups: dict = defaultdict(lambda: defaultdict(list))
    for name, eps in by_policy.items():
        for e in eps:
            groups[key(e)][name].append(e)
    return {
        g: {
            "scenarios": max(len(v) for v in per.values()),
            "mean_m": float(np.mean([e["m"] for e in next(iter(per.values()))])),
            **{name: success_at(v, k) for name, v in per.items()},
        }
        for g, per in sorted(groups.items())
    }


def agreement(episodes: list[dict]) -> dict:
    executed = [(e, a) for e in episodes for a in e["attempts"] if a["executed"]]
    disagree = [
        {
            "scenario": e["scenario"],
            "policy": e["policy"],
            "pair": a["pair"],
            "planned": a["planned"],
            "reason": a["reason"],
            "max_slip_m": a.get("max_slip_m"),
            "final_pos_err_m": a.get("final_pos_err_m"),
        }
        for e, a in executed
        if not a["success"]
    ]
    n = len(executed)
    return {"executed": n, "succeeded": n - len(disagree), "rate": (n - len(disagree)) / n if n else None, "disagreements": disagree}


COSTS = (("planner_calls", "planner_calls_to_success"), ("seconds", "seconds_to_success"), ("cpu_seconds", "cpu_seconds_to_success"))


def cost_to_success(by_policy: dict) -> dict:
    """Per other policy: mean and median planner calls, wall and CPU seconds until the first
    success of it and of the evaluated policy (the first), over the scenarios where both
    succeeded, so each comparison is like with like."""
    (first, first_eps), *others = by_policy.items()
    out = {}
    for name, eps in others:
        common = {e["index"] for e in first_eps if e["success"]} & {e["index"] for e in eps if e["success"]}
        out[name] = {"scenarios": len(common), **{n: _costs([e for e in v if e["index"] in common]) for n, v in ((first, first_eps), (name, eps))}}
    return out


def _costs(rows: list[dict]) -> dict:
    out = {}
    for cost, field in COSTS:
        values = [e.get(field) for e in rows if e.get(field) is not None]
        out[f"{cost}_mean"], out[f"{cost}_median"] = _stat(np.mean, values), _stat(np.median, values)
    return out


def _stat(fn, values) -> float | None:
    return float(fn(values)) if values else None


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.1f} %"


def write_report(out_dir: str | Path, summary: dict, episodes: list[dict], title: str) -> str:
    """report.md (+ success_by_group.png, success_vs_candidates.png, reasons.png) in `out_dir`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    names, ks = list(summary["policies"]), summary["k"]
    lines = [
        f"# Evaluation: {title}",
        "",
        f"{summary['episodes']} scenarios; success@k = the object arrived, held by friction, "
        f"within the first k pairs of the policy's order (an unplannable pair is a failed attempt).",
        "",
        "| policy | " + " | ".join(f"success@{k}" for k in ks) + " |",
        "|---" * (len(ks) + 1) + "|",
    ]
    lines += [f"| {n} | " + " | ".join(_pct(summary["policies"][n][f"top{k}"]) for k in ks) + " |" for n in names]
    lines += [
        "",
        "With n of N and the Wilson 95 % interval:",
        "",
        "| policy | " + " | ".join(f"success@{k}" for k in ks) + " |",
        "|---" * (len(ks) + 1) + "|",
    ]
    lines += [f"| {n} | " + " | ".join(format_rate(summary["policies"][n]["intervals"][f"top{k}"]) for k in ks) + " |" for n in names]
    errors = {n: v for n, v in summary["policy_errors"].items() if v}
    for n, v in errors.items():
        lines += [
            "",
            f"Policy {n} failed in {len(v)} scenario(s), counted as failures: " + "; ".join(f"{e['scenario']}: {e['error']}" for e in v[:5]),
        ]
    lines += [
        "",
        "## Planner calls and seconds to the first physical success",
        "",
        "On the scenarios where both policies succeeded; mean / median.",
        "",
        "| policy | scenarios | planner calls | wall seconds | CPU seconds |",
        "|---|---|---|---|---|",
    ]
    for other, cost in summary["cost_to_success"].items():
        for n in (names[0], other):
            c = cost[n]
            lines.append(
                f"| {n if n == other else f'{n} (vs {other})'} | {cost['scenarios']} | "
                + " | ".join(f"{_num(c[f'{k}_mean'])} / {_num(c[f'{k}_median'])}" for k, _ in COSTS)
                + " |"
            )
    figures = {"success_by_group.png": _by_group, "success_vs_candidates.png": _vs_candidates, "reasons.png": _reasons}
    for name, draw in figures.items():
        fig = draw(plt, summary, episodes, names)
        with atomic_output(out_dir / name) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
        plt.close(fig)
    top = max(ks)
    lines += [
        "",
        f"## Per object and per table (success@{top})",
        "",
        "![per object and table](success_by_group.png)",
        "",
        "![success vs candidates](success_vs_candidates.png)",
        "",
    ]
    lines += ["| group | scenarios | mean m | " + " | ".join(names) + " |", "|---" * (3 + len(names)) + "|"]
    for group in ("per_object", "per_table"):
        for g, row in summary[group].items():
            lines.append(f"| {g} | {row['scenarios']} | {row['mean_m']:.0f} | " + " | ".join(_pct(row.get(n)) for n in names) + " |")
    agree = summary["agreement"]
    lines += [
        "",
        "## Planner label against the physical outcome",
        "",
        f"{agree['succeeded']} of {agree['executed']} planner-feasible pairs executed succeeded in physics ({_pct(agree['rate'])}). "
        "Pairs the planner rejects are not executed.",
        "",
    ]
    if agree["disagreements"]:
        lines += ["| scenario | policy | pair | planner | physics | slip (mm) | goal error (m) |", "|---|---|---|---|---|---|---|"]
        for d in agree["disagreements"]:
            lines.append(
                f"| {d['scenario']} | {d['policy']} | {d['pair'][0]}, {d['pair'][1]} | {d['planned']} | {d['reason']} | "
                f"{_num(None if d['max_slip_m'] is None else 1000 * d['max_slip_m'])} | {_num(d['final_pos_err_m'])} |"
            )
    lines += ["", "## Failed attempts by reason", "", "![reasons](reasons.png)", ""]
    videos = [(e, a) for e in episodes for a in e["attempts"] if a.get("video")]
    if videos:
        lines += ["## Videos", ""]
        lines += [f"- [{e['scenario']} pair {a['pair'][0]}-{a['pair'][1]}: {a['reason']}]({_relative(a['video'], out_dir)})" for e, a in videos]
    path = out_dir / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n")
    return str(path)


def _num(v) -> str:
    return "-" if v is None else f"{v:.3g}"


def _relative(path: str, folder: Path) -> str:
    return os.path.relpath(Path(path).resolve(), folder.resolve())


def _by_group(plt, summary, episodes, names):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, group in zip(axes, ("per_object", "per_table")):
        groups = list(summary[group])
        width = 0.8 / len(names)
        for n_index, name in enumerate(names):
            values = [100 * (summary[group][g].get(name) or 0) for g in groups]
            ax.bar(np.arange(len(groups)) + n_index * width, values, width, label=name)
        ax.set_xticks(np.arange(len(groups)) + 0.4 - width / 2, groups, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_ylabel(f"success@{max(summary['k'])} (%)")
        ax.set_title(group.replace("_", " "))
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _vs_candidates(plt, summary, episodes, names):
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in names:
        rows = summary["per_table"]
        ax.plot([r["mean_m"] for r in rows.values()], [100 * (r.get(name) or 0) for r in rows.values()], "o", label=f"{name}, per table")
        for g, r in rows.items():
            if name == names[0]:
                ax.annotate(g.split("/")[-1], (r["mean_m"], 100 * (r.get(name) or 0)), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("mean number of candidates m")
    ax.set_ylabel(f"success@{max(summary['k'])} (%)")
    ax.set_ylim(-5, 105)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _reasons(plt, summary, episodes, names):
    reasons = sorted({r for n in names for r in summary["reasons"][n]})
    fig, ax = plt.subplots(figsize=(7, 3.5))
    width = 0.8 / len(names)
    for n_index, name in enumerate(names):
        ax.bar(np.arange(len(reasons)) + n_index * width, [summary["reasons"][name].get(r, 0) for r in reasons], width, label=name)
    ax.set_xticks(np.arange(len(reasons)) + 0.4 - width / 2, reasons, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("failed attempts")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
