"""Registration with gymnasium and ManiSkill, without importing the simulator up front.

`import cograsp_ms` must make `gym.make("CoGraspTransport-v1")` and
`gym.make("Empty-v1", robot_uids="dingo_gen3lite")` work, yet planning, candidate and
labelling processes must not pay for torch, SAPIEN and ManiSkill (about 3 s and 650 MB
per process; dataset workers are many). So, unless ManiSkill's envs are imported already
(then everything registers at once):

- gymnasium gets a spec for each of our task ids, and for ManiSkill's `Empty-v1`, equal
  to the one ManiSkill's `register_env` writes but with a lazy entry point that imports
  the simulator, registers, and makes the env;
- an import hook registers the agent and the tasks right after anyone imports
  `mani_skill.envs` (ManiSkill's own scripts, a user's `import mani_skill.envs`).
"""

from __future__ import annotations

import importlib
import importlib.abc
import sys

import gymnasium as gym
from gymnasium.envs.registration import WrapperSpec

EPISODE_STEPS = {"CoGraspTransport-v1": 2000, "HandleLift-v1": 400}
"""Our tasks and their episode limits (read by the tasks' registration too)."""
MANISKILL_ENVS = {"Empty-v1": 200000}
"""ManiSkill envs users make with our robot, with ManiSkill's own limits (a test checks
they match what ManiSkill registers)."""
_OURS = ("cograsp_ms.robots", "cograsp_ms.tasks")


def gym_spec_kwargs(uid: str, max_episode_steps: int) -> dict:
    """What ManiSkill's `register_env` hands `gym.register`, less the entry points."""
    time_limit = WrapperSpec("MSTimeLimit", "mani_skill.utils.registration:TimeLimitWrapper", dict(max_episode_steps=max_episode_steps))
    return dict(id=uid, max_episode_steps=max_episode_steps, disable_env_checker=True, kwargs={}, additional_wrappers=[time_limit])


def register_task(uid: str):
    """`register_env` for our tasks: the lazy spec gives way to ManiSkill's real one."""
    from mani_skill.utils.registration import register_env

    def decorate(cls):
        if _is_lazy(uid):
            gym.registry.pop(uid)
        return register_env(uid, max_episode_steps=EPISODE_STEPS[uid])(cls)

    return decorate


def install() -> None:
    if "mani_skill.envs" in sys.modules:
        _import_ours()
        return
    for uid, steps in {**EPISODE_STEPS, **MANISKILL_ENVS}.items():
        if uid not in gym.registry:
            gym.register(entry_point=_LazyEntryPoint(uid), **gym_spec_kwargs(uid, steps))
    if not any(isinstance(f, _AfterManiSkillEnvs) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterManiSkillEnvs())


def _is_lazy(uid: str) -> bool:
    spec = gym.registry.get(uid)
    return spec is not None and isinstance(spec.entry_point, _LazyEntryPoint)


def _import_ours() -> None:
    """Import (so register) the agent and the tasks, unless one of them is being imported
    right now: that import finishes the registration itself."""
    if any(name in sys.modules for name in _OURS):
        return
    for name in _OURS:
        importlib.import_module(name)


class _LazyEntryPoint:
    """Imports the simulator and our registrations on first use, then makes the env."""

    def __init__(self, uid: str):
        self.uid = uid

    def __call__(self, **kwargs):
        importlib.import_module("mani_skill.envs")
        for name in _OURS:
            importlib.import_module(name)
        from mani_skill.utils.registration import make

        return make(self.uid, **kwargs)

    def __repr__(self) -> str:
        return f"cograsp_ms lazy entry point of {self.uid}"


class _AfterManiSkillEnvs(importlib.abc.MetaPathFinder):
    """Wraps the loader of `mani_skill.envs`: before it runs, our lazy ManiSkill specs
    step aside (ManiSkill registers the real ones); after, our agent and tasks register."""

    def find_spec(self, fullname, path, target=None):
        if fullname != "mani_skill.envs":
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(fullname, path, target)
            if spec is not None:
                spec.loader = _RegisteringLoader(spec.loader)
                return spec
        return None


class _RegisteringLoader(importlib.abc.Loader):
    def __init__(self, loader):
        self.loader = loader

    def __getattr__(self, name):  # resource readers and the like stay the real loader's
        return getattr(self.loader, name)

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        for uid in MANISKILL_ENVS:
            if _is_lazy(uid):
                gym.registry.pop(uid)
        self.loader.exec_module(module)
        _import_ours()
