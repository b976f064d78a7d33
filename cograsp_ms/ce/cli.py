"""The CE model's subcommands of `cograsp`: `train`, `pretrain-map`, `evaluate-model`,
`held-out`, `export-model`, `export-encoder` and `record-seen`
(parsers and handlers; cograsp_ms/cli.py adds them beside the others)."""

from __future__ import annotations

from dataclasses import replace

from cograsp_ms.cli_args import finite_float, integer, positive_int, seed
from cograsp_ms.progress import terminal_progress


def add_parsers(sub, add_output) -> None:
    train = sub.add_parser("train", help="train the CE model on a dataset file (paper, Sec. III; 70/20/10 split under --protocol)")
    train.add_argument("--data", required=True, help="dataset .h5 written by `cograsp generate`")
    add_output(train, "--out", folder=True, required=True, help="run folder: model.pt, last.pt, metrics.csv, curves.png, run.json")
    train.add_argument("--epochs", type=positive_int, default=None, help="default: the paper's 83")
    train.add_argument("--seed", type=seed, default=None, help="initialisation and sampling seed (default 0)")
    add_split_arguments(train)
    train.add_argument(
        "--map-encoder", choices=("frozen", "scratch"), default=None, help="frozen ResNet18 conv blocks (paper; default) or trained end to end"
    )
    train.add_argument("--map-encoder-weights", default=None, help="torchvision ResNet18 state dict for the frozen encoder")
    train.add_argument(
        "--init",
        default=None,
        metavar="CHECKPOINT",
        help="fine-tune: start from this CE checkpoint's weights (its architecture is taken; what it learnt from must not be held out here)",
    )
    train.add_argument("--threads", type=positive_int, default=None, help="torch threads (part of what makes a run reproducible; default 1)")
    train.add_argument(
        "--config", default=None, metavar="FILE.json", help="CEConfig fields as JSON (any subset, or a run.json); the flags above win over it"
    )
    _add_config_fields(train)
    train.set_defaults(handler=_train)

    pretrain = sub.add_parser("pretrain-map", help="self-made ResNet18 pretraining: predict occupancy rasters from rendered maps")
    pretrain.add_argument("--data", required=True, help="dataset .h5 (only its training scenarios are used)")
    add_output(pretrain, "--out", required=True, help="ResNet18 state dict (.pt) for --map-encoder-weights")
    pretrain.add_argument("--epochs", type=positive_int, default=None)
    pretrain.add_argument(
        "--map-size", type=positive_int, default=None, help="input resolution (default 224): the CE run's --map-size it is made for"
    )
    add_split_arguments(pretrain)
    pretrain.set_defaults(handler=_pretrain)

    evaluate = sub.add_parser("evaluate-model", help="offline metrics of a CE model on a dataset (paper, Tables II-IV)")
    evaluate.add_argument("--data", required=True, help="dataset .h5")
    evaluate.add_argument("--model", required=True, help="model.pt written by `cograsp train`")
    evaluate.add_argument(
        "--split",
        choices=("test", "val", "all"),
        default="test",
        help="scenarios to score: the held-out 10 %% / 20 %% of the training split, or all (another dataset)",
    )
    evaluate.add_argument(
        "--include-seen", action="store_true", help="with --split all: score a dataset even where the model saw some of its scenarios (not held out)"
    )
    add_output(evaluate, "--report", folder=True, default=None, help="folder for report.md, roc.png, pr.png and affinity.png")
    evaluate.add_argument(
        "--calibrate-by",
        choices=("object",),
        default=None,
        help="also classify with thresholds fitted leave-one-object-out (absolute and per-scenario relative rules)",
    )
    evaluate.set_defaults(handler=_evaluate)

    held_out = sub.add_parser("held-out", help="a trained model's test (or val, train) part of its dataset as a split .json for `cograsp evaluate`")
    held_out.add_argument("--data", required=True, help="the dataset .h5 the model was trained on")
    held_out.add_argument("--model", required=True, help="model.pt written by `cograsp train` (or an exported checkpoint)")
    held_out.add_argument("--part", choices=("test", "val", "train"), default="test", help="which part of the model's split (default test)")
    add_output(held_out, "--out", required=True, help="split .json to write")
    held_out.set_defaults(handler=_held_out)

    export = sub.add_parser("export-model", help="a trained model.pt as a small fp16 checkpoint to ship (no training state)")
    export.add_argument("--model", required=True, help="model.pt written by `cograsp train`")
    add_output(export, "--out", required=True, help="checkpoint to write (e.g. assets/models/ce_train.pt)")
    export.set_defaults(handler=_export)

    encoder = sub.add_parser("export-encoder", help="a CE checkpoint's frozen map encoder as --map-encoder-weights for another run")
    encoder.add_argument("--model", required=True, help="CE checkpoint with a frozen map encoder (e.g. assets/models/ce_twin-free.pt)")
    encoder.add_argument(
        "--seen-split", required=True, help="the split whose scenarios the encoder may have seen (recorded, so no run holding one out can use it)"
    )
    add_output(encoder, "--out", required=True, help="ResNet18 state dict to write (its record beside it, OUT.json)")
    encoder.set_defaults(handler=_export_encoder)

    record = sub.add_parser("record-seen", help="write the record of what weights made before records existed learnt from (WEIGHTS.json)")
    record.add_argument("--weights", required=True, help="a CE checkpoint or encoder weights with no record of their own")
    what = record.add_mutually_exclusive_group(required=True)
    what.add_argument("--seen-split", help="a split covering every scenario the weights (and what they started from) learnt from")
    what.add_argument("--data", help="a CE checkpoint's own dataset: its training part is what it learnt from (its map encoder too)")
    record.add_argument("--overwrite", action="store_true", help="replace a record the weights already have")
    record.set_defaults(handler=_record_seen)


TRAIN_FLAGS = ("epochs", "seed", "split_seed", "split_fractions", "protocol", "map_encoder", "map_encoder_weights", "init", "threads")
"""CEConfig fields with a flag of their own above; `_add_config_fields` gives the others one."""


def _add_config_fields(parser) -> None:
    """A flag for every other number or string of CEConfig (--lr, --batch-size, --tau, ...):
    values are checked by CEConfig itself, so a bad one is the same one-line refusal."""
    from dataclasses import fields

    from cograsp_ms.ce.config import CEConfig

    types = {"int": integer, "float": finite_float, "str": str}
    for field in fields(CEConfig):
        if field.name not in TRAIN_FLAGS and field.type in types:
            parser.add_argument(
                f"--{field.name.replace('_', '-')}", type=types[field.type], default=None, help=f"CEConfig.{field.name} (default {field.default!r})"
            )


def _config_overrides(args) -> dict:
    from dataclasses import fields

    from cograsp_ms.ce.config import CEConfig

    return _overrides(args, [f.name for f in fields(CEConfig)])


def config_file(path: str) -> dict:
    """CEConfig fields from a JSON file: an object of fields (any subset) or a run.json
    (its "config"); unknown fields are refused naming the file."""
    import json
    from dataclasses import fields
    from pathlib import Path

    from cograsp_ms.ce.config import CEConfig, ConfigError

    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError(f"--config {path}: file not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ConfigError(f"--config {path}: not a readable JSON file ({err})") from None
    if isinstance(data, dict) and isinstance(data.get("config"), dict):
        data = data["config"]
    if not isinstance(data, dict):
        raise ConfigError(f"--config {path}: expected a JSON object of CEConfig fields, got {type(data).__name__}")
    names = {f.name for f in fields(CEConfig)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"--config {path}: {unknown[0]}: not a CEConfig field")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}


def _from_file(base, path: str):
    """`base` with the fields of a --config file, a refusal naming the file."""
    from cograsp_ms.ce.config import ConfigError

    try:
        return replace(base, **config_file(path))
    except ConfigError as err:
        message = str(err)
        raise ConfigError(message if message.startswith("--config") else f"--config {path}: {message}") from None
    except TypeError as err:
        raise ConfigError(f"--config {path}: {err}") from None


def _checked_config(base, overrides: dict):
    """`base` with `overrides`, its refusal naming the flag (--batch-size) not the field."""
    from cograsp_ms.ce.config import ConfigError

    try:
        return replace(base, **overrides)
    except ConfigError as err:
        name, _, rest = str(err).partition(":")
        raise ConfigError(f"--{name.replace('_', '-')}:{rest}" if name in overrides else str(err)) from None


def add_split_arguments(parser) -> None:
    from cograsp_ms.ce.protocols import PROTOCOLS

    parser.add_argument(
        "--protocol",
        choices=PROTOCOLS,
        default=None,
        help="how the 70/20/10 split holds scenarios out: twin-free (default: no twin or 15° yaw neighbour of a held-out "
        "scenario in training), unseen-table (whole tables held out) or paper (random by scenario, with twins)",
    )
    parser.add_argument("--split-seed", type=seed, default=None, help="seed of the split (default 0)")
    parser.add_argument(
        "--split-fractions",
        type=finite_float,
        nargs=3,
        default=None,
        metavar=("TRAIN", "VAL", "TEST"),
        help="fractions of the training, validation and test parts (default 0.7 0.2 0.1)",
    )


def _overrides(args, names) -> dict:
    """The given flags' values by field name (lists as the tuples a config holds)."""
    given = {name: getattr(args, name) for name in names if getattr(args, name, None) is not None}
    return {name: tuple(value) if isinstance(value, list) else value for name, value in given.items()}


def _train(args) -> dict:
    from cograsp_ms.ce.config import CEConfig
    from cograsp_ms.ce.train import EpochBars, train

    base = CEConfig() if args.config is None else _from_file(CEConfig(), args.config)
    init = args.init or base.init
    if init is not None:  # the networks' shape is the checkpoint's; flags can still name it (and are then checked against it)
        base = replace(base, map_encoder_weights=None, **architecture(init))
    config = _checked_config(base, _config_overrides(args))
    with terminal_progress(args.json, lambda: EpochBars(config.epochs)) as bars:
        summary = train(args.data, args.out, config, progress=bars)
    if not args.json:
        print(
            f"{summary['epochs']} epochs, best validation loss {summary['best_val_loss']:.4f} (epoch {summary['best_epoch']}), "
            f"{summary['seconds']:.0f} s; model {summary['out']}/model.pt"
        )
    return summary


def _pretrain(args) -> dict:
    from cograsp_ms.ce.config import PretrainConfig
    from cograsp_ms.ce.pretrain import pretrain

    summary = pretrain(
        args.data, args.out, _checked_config(PretrainConfig(), _overrides(args, ("epochs", "map_size", "split_seed", "split_fractions", "protocol")))
    )
    if not args.json:
        print(f"wrote {summary['out']} ({summary['epochs']} epochs, validation IoU {summary['val_iou']}, {summary['seconds']:.0f} s)")
    return summary


def _evaluate(args) -> dict:
    from cograsp_ms.ce.evaluate import evaluate_model
    from cograsp_ms.ce.seen import warn_unrecorded

    results = evaluate_model(
        args.data, args.model, split=args.split, out_dir=args.report, calibrate_by=args.calibrate_by, include_seen=args.include_seen
    )
    if not args.json:
        from cograsp_ms.stats import format_rate

        seen = results["seen_scenarios"]
        if seen is None:
            warn_unrecorded(args.model)
        elif seen:
            print(f"{seen} of the {results['scenarios']} scenarios (or a twin or yaw neighbour) are in what the model learnt from")

        rates = results["intervals"]
        for k in (1, 3, 5):
            print(
                f"top-{k} {format_rate(rates[f'top{k}'])}; over all scenarios {format_rate(rates[f'top{k}_all'])}; "
                f"random {results[f'random_top{k}']:.1%}"
            )
        for k in (1, 3, 5) if "screened" in results else ():
            screened = results["screened"]
            print(f"screened top-{k} {format_rate(screened[f'top{k}'])}; random over the screened pairs {screened[f'random_top{k}']:.1%}")
        for name in ("accuracy", "precision", "recall"):
            print(f"{name} {format_rate(rates[name], 2)} at P(D=1) >= {results['threshold']:.3f}")
        print(f"F1 {results['f1']:.3f}, AUC {results['auc']:.4f}, average precision {results['average_precision']:.4f}")
        for rule in ("absolute", "relative") if "calibration" in results else ():
            c = results["calibration"][rule]
            print(
                f"{rule} threshold, leave-one-{args.calibrate_by}-out: precision {format_rate(c['precision'], 2)}, "
                f"recall {format_rate(c['recall'], 2)}, F1 {c['f1']['rate']:.3f}"
            )
    return results


def _export(args) -> dict:
    from cograsp_ms.ce.checkpoint import export_half

    summary = export_half(args.model, args.out)
    if not args.json:
        print(f"wrote {summary['out']} ({summary['bytes'] / 1e6:.1f} MB)")
    return summary


def _export_encoder(args) -> dict:
    from cograsp_ms.ce.pretrain import export_encoder
    from cograsp_ms.dataset.splits import load_split

    summary = export_encoder(args.model, args.out, load_split(args.seen_split))
    if not args.json:
        print(f"wrote {summary['out']} (seen: the {summary['seen_scenarios']} scenarios of split {summary['seen_split']})")
    return summary


def architecture(checkpoint: str) -> dict:
    """The ARCHITECTURE fields of the --init checkpoint's configuration."""
    from pathlib import Path

    from cograsp_ms.ce.checkpoint import read_checkpoint
    from cograsp_ms.ce.config import ARCHITECTURE
    from cograsp_ms.errors import InputError

    if not Path(checkpoint).is_file():
        raise InputError(f"--init {checkpoint}: file not found")
    config = read_checkpoint(checkpoint)["config"]
    return {name: getattr(config, name) for name in ARCHITECTURE}


def _record_seen(args) -> dict:
    from pathlib import Path

    from cograsp_ms.ce.seen import sidecar, write_split_record, write_training_record
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.errors import InputError

    if not Path(args.weights).is_file():
        raise InputError(f"--weights {args.weights}: file not found")
    if sidecar(args.weights).exists() and not args.overwrite:
        raise InputError(f"--weights {args.weights}: it has a record already ({sidecar(args.weights).name}); pass --overwrite to replace it")
    if args.data is not None:
        summary = write_training_record(args.weights, args.data)
        what = f"the {summary['seen_scenarios']} training scenarios of {args.data}"
    else:
        summary = write_split_record(args.weights, load_split(args.seen_split))
        what = f"the {summary['seen_scenarios']} scenarios of split {summary['seen_split']}"
    if not args.json:
        print(f"wrote {sidecar(args.weights)} (seen: {what})")
    return summary


def _held_out(args) -> dict:
    from cograsp_ms.ce.held_out import write_part_split

    summary = write_part_split(args.data, args.model, args.part, args.out)
    if not args.json:
        print(f"wrote {summary['out']}: split {summary['name']}, {summary['scenarios']} scenarios")
    return summary
