"""Hyperparameters of the CE model, its training and the map-encoder pretraining.

Defaults are the paper's Table I (Bayesian-optimised there) and its 70 / 20 / 10 split,
cut under the `twin-free` protocol (protocols.py) rather than the paper's plain permutation;
layer widths, which the paper does not give, are ours. A configuration is stored in every
checkpoint as a plain dict; reading one back is strict (unknown or missing fields are an
error), so a checkpoint never silently runs with defaults it was not trained with.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from cograsp_ms.ce.protocols import PROTOCOLS
from cograsp_ms.errors import InputError

MAP_ENCODERS = ("frozen", "scratch")
WIDTHS = ("embed_dim", "element_hidden", "element_dim", "set_hidden", "map_dim", "candidate_dim", "context_hidden", "head_hidden", "map_size")
"""The networks' sizes, each a positive integer."""
ARCHITECTURE = (*WIDTHS, "head_layers", "map_encoder")
"""The fields that shape the networks: a run started from a checkpoint (`init`) shares them."""
CONTEXT_SETS = ("all", "sampled")


class ConfigError(InputError):
    """A configuration dict or value that the code cannot use."""


class _Strict:
    """to_dict / from_dict shared by the configuration dataclasses."""

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict):
        if not isinstance(data, dict):
            raise ConfigError(f"{cls.__name__}: expected a dict, got {type(data).__name__}")
        names = {f.name for f in fields(cls)}
        unknown, missing = sorted(set(data) - names), sorted(names - set(data))
        if unknown or missing:
            raise ConfigError(f"{cls.__name__}: unknown fields {unknown}, missing fields {missing}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})


@dataclass(frozen=True)
class CEConfig(_Strict):
    # Table I
    embed_dim: int = 44
    tau: float = 0.0615
    alpha: float = 1.10
    lr: float = 2.61e-4
    weight_decay: float = 1e-4
    batch_size: int = 37
    epochs: int = 83
    lr_factor: float = 0.3741
    lr_patience: int = 3
    # split (protocols.py), seeds, threads (torch's thread count changes float sums, so it
    # is part of what makes a run reproducible)
    split_fractions: tuple = (0.7, 0.2, 0.1)
    split_seed: int = 0
    protocol: str = "twin-free"
    seed: int = 0
    threads: int = 1
    # widths (ours)
    element_hidden: int = 64
    """Hidden width of the MLP heads over the elements of V and G."""
    element_dim: int = 64
    set_hidden: int = 64
    """Bi-GRU hidden size (per direction) of the V and G set encoders."""
    map_dim: int = 128
    candidate_dim: int = 64
    """Output of the MLP over G_center (centre network) and the shared MLP over each G_context element."""
    context_hidden: int = 128
    """Bi-GRU hidden size (per direction) over the G_context sequence."""
    head_hidden: int = 256
    head_layers: int = 2
    """Hidden layers of the final MLPs that produce the embeddings."""
    # map encoder
    map_size: int = 224
    """Input resolution of the ResNet18; stored maps of another size are resized."""
    map_encoder: str = "frozen"
    """"frozen": ResNet18 conv blocks frozen (paper), weights from `map_encoder_weights` or
    random if None; "scratch": trained end to end."""
    map_encoder_weights: str | None = None
    init: str | None = None
    """A CE checkpoint to start from (fine-tuning): its weights, map encoder included, replace
    the initialisation; its ARCHITECTURE fields must be this config's. What it learnt from
    counts as seen by this run (seen.py)."""
    context_set: str = "all"
    """G_context in training: "all" runs the context network over the whole G (as inference
    does) and scores the sampled DC and N rows; "sampled" runs it over each centre's DC and N."""

    def __post_init__(self):
        for name in ("batch_size", "epochs", "threads", *WIDTHS):
            _positive_int(self, name)
        _positive_int(self, "lr_patience", minimum=0)
        _positive_int(self, "head_layers", minimum=0)
        for name in ("tau", "lr", "lr_factor"):
            if not isinstance(getattr(self, name), (int, float)) or not getattr(self, name) > 0:
                raise ConfigError(f"{name}: expected a positive number, got {getattr(self, name)!r}")
        if not self.alpha >= 1:
            raise ConfigError(f"alpha: expected >= 1 (|DC u N| = alpha * max |DC|), got {self.alpha!r}")
        _check_split(self)
        if self.map_encoder not in MAP_ENCODERS:
            raise ConfigError(f"map_encoder: expected one of {MAP_ENCODERS}, got {self.map_encoder!r}")
        if self.map_encoder == "scratch" and self.map_encoder_weights is not None:
            raise ConfigError("map_encoder_weights: only a frozen map encoder loads weights")
        if self.init is not None and self.map_encoder_weights is not None:
            raise ConfigError("map_encoder_weights: a run with init takes its map encoder from that checkpoint; leave it unset")
        if self.context_set not in CONTEXT_SETS:
            raise ConfigError(f"context_set: expected one of {CONTEXT_SETS}, got {self.context_set!r}")


@dataclass(frozen=True)
class PretrainConfig(_Strict):
    """The self-made map-encoder pretraining (pretrain.py): occupancy rasters from maps."""

    epochs: int = 6
    batch_size: int = 16
    lr: float = 1e-3
    map_size: int = 224
    raster_size: int = 56
    split_fractions: tuple = (0.7, 0.2, 0.1)
    split_seed: int = 0
    protocol: str = "twin-free"
    """Only the training scenarios of this split are used, so validation and test maps stay
    unseen; the CE run that loads the encoder checks that (seen.check_unseen)."""
    seed: int = 0
    threads: int = 1

    def __post_init__(self):
        for name in ("epochs", "batch_size", "map_size", "raster_size", "threads"):
            _positive_int(self, name)
        _check_split(self)


def _check_split(config) -> None:
    fractions = config.split_fractions
    if len(fractions) != 3 or abs(sum(fractions) - 1) > 1e-9 or min(fractions) < 0:
        raise ConfigError(f"split_fractions: expected three non-negative fractions summing to 1, got {fractions!r}")
    if config.protocol not in PROTOCOLS:
        raise ConfigError(f"protocol: expected one of {PROTOCOLS}, got {config.protocol!r}")


def _positive_int(config, name: str, minimum: int = 1) -> None:
    value = getattr(config, name)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"{name}: expected an integer >= {minimum}, got {value!r}")
