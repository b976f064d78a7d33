"""The CE model (paper Fig. 4): a centre and a context embedding network whose unit
embeddings give the affinity matrix A = E_center E_context^T in one pass.

Both networks condition on the scene the same way (`SceneEncoder`: a map head over
ResNet18 features, and MLP heads + Bi-GRU + mean over the elements of V and of G), each
with its own parameters. The ResNet18 backbone is one module shared by the two networks,
each with its own head: frozen, two copies would be identical; trained from scratch,
sharing halves the cost of the most expensive part and gives it the gradients of both.
A frozen backbone keeps its BatchNorm statistics (always in eval mode); a scratch one uses
GroupNorm instead, since a training batch holds the map of a single scenario.

All set computations run in the canonical order of G (inputs.py); `affinity` maps back.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
import torchvision
from torch import nn

from cograsp_ms.ce.config import CEConfig
from cograsp_ms.ce.inputs import G_FEATURES, V_FEATURES, prepare
from cograsp_ms.ce.recurrence import bigrus
from cograsp_ms.errors import InputError

BACKBONE_FEATURES = 512
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers with LayerNorm and ReLU after every hidden one (paper Sec. III-B)."""
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-2], sizes[1:-1]):
        layers += [nn.Linear(a, b), nn.LayerNorm(b), nn.ReLU()]
    layers.append(nn.Linear(sizes[-2], sizes[-1]))
    return nn.Sequential(*layers)


class SetEncoder(nn.Module):
    """MLP head over each element, a Bi-GRU over the sequence, mean over its outputs."""

    def __init__(self, in_dim: int, c: CEConfig):
        super().__init__()
        self.head = mlp([in_dim, c.element_hidden, c.element_dim])
        self.gru = nn.GRU(c.element_dim, c.set_hidden, batch_first=True, bidirectional=True)


def encode_sets(encoders: list[SetEncoder], sets: list[torch.Tensor]) -> list[torch.Tensor]:
    """(B, 2H) codes of each (B, n, features) set by its encoder, the GRUs run together."""
    outputs = bigrus([e.gru for e in encoders], [e.head(x) for e, x in zip(encoders, sets)])
    return [o.mean(1) for o in outputs]


class SceneEncoder(nn.Module):
    """Features of (M, V, G) for one network: map head, V encoder, G encoder, concatenated."""

    def __init__(self, c: CEConfig):
        super().__init__()
        self.map_head = mlp([BACKBONE_FEATURES, c.map_dim, c.map_dim])
        self.vertices = SetEncoder(V_FEATURES, c)
        self.candidates = SetEncoder(G_FEATURES, c)
        self.dim = c.map_dim + 4 * c.set_hidden

    def forward(self, map_features: torch.Tensor, codes: list[torch.Tensor]) -> torch.Tensor:
        """`codes`: this encoder's (V, G) set codes, from `encode_sets` over `set_encoders`."""
        return torch.cat([self.map_head(map_features), *codes], dim=1)

    @property
    def set_encoders(self) -> list[SetEncoder]:
        return [self.vertices, self.candidates]


class CentreNet(nn.Module):
    def __init__(self, c: CEConfig):
        super().__init__()
        self.scene = SceneEncoder(c)
        self.candidate = mlp([G_FEATURES, c.element_hidden, c.candidate_dim])
        self.out = mlp([c.candidate_dim + self.scene.dim] + [c.head_hidden] * c.head_layers + [c.embed_dim])

    def forward(self, map_features, gf, codes) -> torch.Tensor:
        """E_center (m, d) of every candidate of gf (1, m, 10); `codes` as SceneEncoder's."""
        scene = self.scene(map_features, codes)
        h = torch.cat([self.candidate(gf[0]), scene.expand(gf.shape[1], -1)], dim=1)
        return F.normalize(self.out(h), dim=-1)


class ContextNet(nn.Module):
    def __init__(self, c: CEConfig):
        super().__init__()
        self.scene = SceneEncoder(c)
        self.candidate = mlp([G_FEATURES, c.element_hidden, c.candidate_dim])
        self.gru = nn.GRU(c.candidate_dim + self.scene.dim, c.context_hidden, batch_first=True, bidirectional=True)
        self.out = mlp([2 * c.context_hidden] + [c.head_hidden] * c.head_layers + [c.embed_dim])

    def forward(self, map_features, gf, codes, index: torch.Tensor, lengths: torch.Tensor | None = None) -> torch.Tensor:
        """E_context (B, L, d) of the sequences G_context = gf[0][index] (B, L), each of
        `lengths` (padded beyond), in canonical order; `codes` as SceneEncoder's."""
        scene = self.scene(map_features, codes)
        elements = self.candidate(gf[0][index])
        h = torch.cat([elements, scene.expand(*index.shape, -1)], dim=-1)
        return F.normalize(self.out(bigrus([self.gru], [h], [lengths])[0]), dim=-1)


def normalised_map(image: torch.Tensor, size: int) -> torch.Tensor:
    """Maps (3, H, W) or (B, 3, H, W), uint8 or float in [0, 1], as ResNet18 input
    (B, 3, size, size): resized if needed, ImageNet mean and std (what pretrained weights expect)."""
    x = image.float() / 255.0 if image.dtype == torch.uint8 else image.float()
    x = x[None] if x.dim() == 3 else x
    if x.shape[-2:] != (size, size):
        x = F.interpolate(x, size=(size, size), mode="bilinear", antialias=True, align_corners=False)
    return (x - torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1)) / torch.tensor(IMAGENET_STD).view(1, 3, 1, 1)


class ChannelsLastMaxPool(nn.MaxPool2d):
    """ResNet18's stem pooling on a channels-last copy of its input: the same maxima (and
    gradients), but PyTorch's CPU kernel is vectorised over channels there, 7 -> 2 ms at
    224 x 224 on one core, about a tenth of the map encoding."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(x.contiguous(memory_format=torch.channels_last)).contiguous()


def resnet18_backbone(c: CEConfig, load_weights: bool = True) -> nn.Module:
    """torchvision's ResNet18 (weights=None: nothing is downloaded) up to its 512-d pooled
    features; frozen with the weights of `map_encoder_weights` (a ResNet18 state dict) if
    given and `load_weights` (a checkpoint brings its own copy)."""
    frozen = c.map_encoder == "frozen"
    net = torchvision.models.resnet18(weights=None, norm_layer=None if frozen else (lambda ch: nn.GroupNorm(32, ch)))
    if c.map_encoder_weights is not None and load_weights:
        path = c.map_encoder_weights
        try:
            net.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
        except Exception as err:  # torch raises many types for a damaged or foreign file
            raise InputError(
                f"--map-encoder-weights {path}: not a torchvision ResNet18 state dict ({type(err).__name__}: {str(err)[:200]})"
            ) from None
    net.fc = nn.Identity()
    net.maxpool = ChannelsLastMaxPool(net.maxpool.kernel_size, net.maxpool.stride, net.maxpool.padding)
    if frozen:
        net.requires_grad_(False)
    return net


class CEModel(nn.Module):
    def __init__(self, config: CEConfig, load_weights: bool = True):
        super().__init__()
        self.config = config
        self.backbone = resnet18_backbone(config, load_weights)
        self.centre = CentreNet(config)
        self.context = ContextNet(config)
        self.train()

    @property
    def frozen(self) -> bool:
        return self.config.map_encoder == "frozen"

    def train(self, mode: bool = True):
        super().train(mode)
        if self.frozen:
            self.backbone.eval()  # frozen BatchNorm statistics
        return self

    def map_features(self, image: torch.Tensor) -> torch.Tensor:
        """(1, 512) backbone features of a map (3, H, W), float in [0, 1] or uint8."""
        with torch.set_grad_enabled(torch.is_grad_enabled() and not self.frozen):
            return self.backbone(normalised_map(image, self.config.map_size))

    def embeddings(self, features, vf, gf, index: torch.Tensor, lengths: torch.Tensor | None = None):
        """(E_center (m, d) of every candidate, E_context (B, L, d) of the sequences gf[0][index])
        for prepared inputs (inputs.py), in canonical order."""
        encoders = self.centre.scene.set_encoders + self.context.scene.set_encoders
        codes = encode_sets(encoders, [vf, gf, vf, gf])
        e_centre = self.centre(features, gf, codes[:2])
        return e_centre, self.context(features, gf, codes[2:], index, lengths)

    @torch.no_grad()
    def affinity(self, image: torch.Tensor, V: torch.Tensor, G: torch.Tensor, handle: torch.Tensor) -> torch.Tensor:
        """A (m, m) in the given order of G; same-handle pairs (the diagonal included) are -inf."""
        m = len(G)
        if m == 0:
            return torch.empty(0, 0)
        vf, gf, order = prepare(V, G, handle)
        e_centre, e_context = self.embeddings(self.map_features(image), vf, gf, torch.arange(m)[None])
        e_context = e_context[0]
        inverse = torch.argsort(order)
        A = (e_centre @ e_context.T)[inverse][:, inverse]
        return A.masked_fill(handle[:, None] == handle[None, :], float("-inf"))
