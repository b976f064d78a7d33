"""What the networks read: per-element features of V and G, and the canonical order of G.

Frame. The dataset stores V and G in the model frame (dataset/record.py): the map
camera's square scaled to [-1, 1], so a coordinate points at the pixel the ResNet sees.
Each element also carries an object-centred copy, (p - c) / r with c the mean vertex and
r the largest vertex distance from it: this copy is translation- and scale-invariant, so
the geometry of a grasp relative to the object (which handle, from which side) looks the
same wherever the object stands; where it stands relative to walls is left to the
map-frame copy and the image.

Order. The Bi-GRUs over G are order-dependent, so G is fed in a canonical order, sorted
by (handle, angle of the base around its grasp point, x_r, y_r), and outputs are mapped
back: permuting G (with its handles) then permutes the affinity matrix the same way.
Only exact duplicate candidates tie; they have identical inputs, and their rows may swap.
"""

from __future__ import annotations

import torch

V_FEATURES = 4
G_FEATURES = 10


def object_frame(V: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(centre (2,), radius ()) of the object outline V (n, 2)."""
    centre = V.mean(0)
    return centre, (V - centre).norm(dim=1).max().clamp(min=1e-6)


def vertex_features(V: torch.Tensor) -> torch.Tensor:
    """(n, 4): map-frame vertex and its object-centred copy."""
    centre, radius = object_frame(V)
    return torch.cat([V, (V - centre) / radius], dim=1)


def candidate_features(G: torch.Tensor, V: torch.Tensor) -> torch.Tensor:
    """(m, 10): G's six map-frame fields (x_r, y_r, x_g, y_g, cos, sin of the base yaw) and
    object-centred copies of the base and grasp positions."""
    centre, radius = object_frame(V)
    return torch.cat([G, (G[:, 0:2] - centre) / radius, (G[:, 2:4] - centre) / radius], dim=1)


def canonical_order(G: torch.Tensor, handle: torch.Tensor) -> torch.Tensor:
    """Indices that sort the candidates by (handle, base angle about the grasp point, x_r, y_r)."""
    angle = torch.atan2(G[:, 1] - G[:, 3], G[:, 0] - G[:, 2])
    order = torch.arange(len(G))
    for key in (G[:, 1], G[:, 0], angle, handle.to(G.dtype)):  # least significant first, stable sorts
        order = order[torch.argsort(key[order], stable=True)]
    return order


def prepare(V: torch.Tensor, G: torch.Tensor, handle: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(vertex features (1, n, 4), candidate features in canonical order (1, m, 10), order (m,))."""
    V, G = V.float(), G.float()
    order = canonical_order(G, handle)
    return vertex_features(V)[None], candidate_features(G, V)[order][None], order
