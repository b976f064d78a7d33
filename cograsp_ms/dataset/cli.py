"""The dataset subcommands of `cograsp`: `generate`, `merge-datasets` and `dataset-info` (parsers and handlers;
cograsp_ms/cli.py adds them beside the others)."""

from __future__ import annotations

import os

from cograsp_ms.cli_args import add_radial_argument, add_ray_argument, add_team_swing_argument, bounded_int, planner_config, positive_int, seed
from cograsp_ms.errors import InputError
from cograsp_ms.progress import terminal_progress, tqdm_bar

TEAM_LABELS = 20000
"""Triples `generate --robots 3` labels per scenario at most: every one of a 53-candidate
scenario (14.7k), a uniform sample of the 150k of a 98-candidate one."""
MAP_SIZE_MAX = 2048
"""Largest map image `generate` renders (12 MB of RGB per scenario; the CE model reads 224)."""


def add_parsers(sub, add_output) -> None:
    generate = sub.add_parser("generate", help="dataset of a split: rendered maps, candidates and labels of every pair (HDF5)")
    generate.add_argument("--split", required=True, help="shipped split name (train, generalization, lab, smoke) or a split .json")
    add_output(generate, "--out", required=True, help="HDF5 file to write; a run killed before the end resumes with the same command")
    generate.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1, help="labelling processes (default: the core count)")
    add_ray_argument(generate)
    generate.add_argument("--limit", type=positive_int, default=None, help="only the first N scenarios of the split")
    generate.add_argument("--seed", type=seed, default=0, help="seed of the map renders (default 0)")
    generate.add_argument(
        "--map-size", type=bounded_int(MAP_SIZE_MAX, "a map size"), default=224, help="side of the map image in pixels (default 224)"
    )
    generate.add_argument("--overwrite", action="store_true", help="replace a file or unfinished run of other settings at --out")
    generate.add_argument(
        "--robots", type=int, choices=(2, 3), default=2, help="3: also label each scenario's triples of candidates (a three-robot dataset)"
    )
    generate.add_argument(
        "--team-labels",
        type=positive_int,
        default=TEAM_LABELS,
        help=f"with --robots 3: triples labelled per scenario at most, a uniform sample where there are more (default {TEAM_LABELS})",
    )
    add_radial_argument(generate)
    add_team_swing_argument(generate)
    generate.set_defaults(handler=_generate)

    merge = sub.add_parser("merge-datasets", help="one dataset file from several made with the same settings (e.g. train + procedural)")
    merge.add_argument("inputs", nargs="+", help="dataset .h5 files, in the order their scenarios are to appear")
    add_output(merge, "--out", required=True, help="HDF5 file to write")
    merge.set_defaults(handler=_merge)

    info = sub.add_parser("dataset-info", help="what a dataset file holds (counts, m, feasibility, reasons) and a contact sheet")
    info.add_argument("file", help="dataset .h5")
    info.add_argument("--verify", action="store_true", help="check every scenario group against the file's content_sha256 (reads all records)")
    add_output(info, "--plot", help="PNG contact sheet: maps with their candidates and one feasible pair")
    info.set_defaults(handler=_dataset_info)


def _merge(args) -> dict:
    from cograsp_ms.dataset.merge import merge_datasets

    summary = merge_datasets(args.inputs, args.out)
    if not args.json:
        print(f"{args.out}: {summary['scenarios']} scenarios from {len(args.inputs)} files; content_sha256 {summary['content_sha256'][:16]}")
    return summary


def _generate(args) -> dict:
    from cograsp_ms.dataset.generate import GenerateOptions, generate
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.ray_jobs import address_of

    if args.team_swing and args.robots != 3:
        raise InputError("--team-swing: only with --robots 3 (a pair swings where it must anyway)")
    split = load_split(args.split)

    options = GenerateOptions(
        workers=args.workers,
        use_ray=args.ray is not None,
        ray_address=address_of(args.ray),
        limit=args.limit,
        seed=args.seed,
        map_size=args.map_size,
        overwrite=args.overwrite,
        teams=args.team_labels if args.robots == 3 else None,
        config=planner_config(args.radial, args.team_swing),
    )
    with terminal_progress(args.json, lambda: tqdm_bar(f"generate {split.name}")) as bar:
        summary = generate(split, args.out, options, progress=bar)
    if not args.json:
        print(
            f"{args.out}: {summary['scenarios']} scenarios, {summary['feasible']} of {summary['pairs']} ordered pairs feasible, "
            f"{summary['seconds']:.0f} s; content_sha256 {summary['content_sha256'][:16]}"
        )
        if summary.get("label_worker_peak_rss_bytes"):
            print(f"largest labelling worker: {summary['label_worker_peak_rss_bytes'][0] / 2**30:.2f} GiB resident at its peak")
    return summary


def _dataset_info(args) -> dict:
    from cograsp_ms.dataset.info import contact_sheet, describe

    summary = describe(args.file, verify=args.verify)
    if args.plot:
        contact_sheet(args.file, args.plot)
    if not args.json:
        print(
            f"{args.file}: split {summary['split']}, {summary['scenarios']} scenarios "
            f"({'unknown' if summary['physical_scenarios'] is None else summary['physical_scenarios']} physically distinct), "
            f"m {summary['m_min']}-{summary['m_max']} "
            f"(median {summary['m_median']:g}), {summary['feasible_fraction']:.1%} of pairs feasible, "
            f"{summary['scenarios_without_feasible_pair']} scenarios without a feasible pair"
            f"{'; every record matches its content_sha256' if summary['verified'] else ''}"
        )
        for reason, count in sorted(summary["reasons"].items(), key=lambda kv: -kv[1]):
            print(f"  {reason:24s} {count}")
        if "triples" in summary:
            print(
                f"labelled triples: {summary['triples']}, {summary['feasible_triple_fraction']:.1%} feasible, "
                f"{summary['scenarios_without_feasible_triple']} scenarios without a feasible triple"
            )
            for reason, count in sorted(summary["triple_reasons"].items(), key=lambda kv: -kv[1]):
                print(f"  {reason:24s} {count}")
    return summary
