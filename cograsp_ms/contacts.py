"""Contact forces of several body pairs from one read of the scene's contacts.

ManiSkill's `scene.get_pairwise_contact_forces` on the CPU backend reads every contact of
the scene for each pair it is asked about; the task asks about nine pairs per control step
(each pad against the object, the object and each base against walls and tables), a tenth
of a carry's time. `pairwise_forces` reads the contacts once and sums each pair's impulses
as ManiSkill does (same order, same precision), so every force is the same number. On the
GPU backend it asks ManiSkill's batched queries.
"""

from __future__ import annotations

import numpy as np
import torch
from mani_skill.utils import common


def pairwise_forces(scene, pairs) -> list[torch.Tensor]:
    """Per (a, b) pair of actors or links: the contact force on a from b, (num_envs, 3)."""
    if scene.gpu_sim_enabled:
        return [scene.get_pairwise_contact_forces(a, b) for a, b in pairs]
    wanted: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for k, (a, b) in enumerate(pairs):
        first, second = a._bodies[0].entity.global_id, b._bodies[0].entity.global_id
        wanted.setdefault((first, second), []).append((k, 1))
        wanted.setdefault((second, first), []).append((k, -1))
    totals = [np.zeros(3) for _ in pairs]
    for contact in scene.px.get_contacts():
        hits = wanted.get((contact.bodies[0].entity.global_id, contact.bodies[1].entity.global_id))
        if hits:
            impulse = np.sum([point.impulse for point in contact.points], axis=0)
            for k, sign in hits:
                totals[k] += impulse * sign
    return [common.to_tensor(total)[None, :] / scene.px.timestep for total in totals]
