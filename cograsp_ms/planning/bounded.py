"""A least-recently-used cache bounded by the bytes of what it holds, not by its length.

The planner's masks differ a hundredfold in size (a training lattice's mask is 1.5 MB, a
fallback lattice's mode stack 36 MB), so a count of entries bounds nothing; what a process
may keep is a number of bytes.
"""

from __future__ import annotations

from collections import OrderedDict


class BoundedCache:
    """Entries within `budget` of `size(value)` summed; the least recently used go first
    (the newest always stays, whatever its size)."""

    def __init__(self, budget: int, size=lambda value: value.nbytes):
        self.budget, self.size, self.items, self.used = budget, size, OrderedDict(), 0

    def get(self, key):
        value = self.items.pop(key, None)
        if value is not None:
            self.items[key] = value
        return value

    def put(self, key, value) -> None:
        self.pop(key)
        self.items[key] = value
        self.used += self.size(value)
        while self.used > self.budget and len(self.items) > 1:
            self.used -= self.size(self.items.popitem(last=False)[1])

    def pop(self, key) -> None:
        value = self.items.pop(key, None)
        if value is not None:
            self.used -= self.size(value)
