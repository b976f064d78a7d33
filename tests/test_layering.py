"""Import layering: planning stays free of the simulator; registration still works in every
import order a user meets (each case in a fresh interpreter)."""

import subprocess
import sys

import pytest

HEAVY = ("torch", "sapien", "mani_skill")


def _python(code: str) -> str:
    out = subprocess.run([sys.executable, "-W", "error::UserWarning:gymnasium", "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout.strip().splitlines()[-1]


def test_planning_and_labelling_do_not_import_the_simulator():
    code = (
        "import sys; import cograsp_ms.cli as cli;"
        "cli.main(['candidates', '--scene', 'lab', '--object', 'lab_bar', '--json']);"
        "from cograsp_ms.oracle import FeasibilityOracle; from cograsp_ms.planning.trajectory import timed;"
        f"print([m for m in {HEAVY!r} if m in sys.modules])"
    )
    assert _python(code) == "[]"


@pytest.mark.parametrize(
    "first",
    ["import cograsp_ms", "import cograsp_ms; import mani_skill.envs", "import mani_skill.envs; import cograsp_ms", "import cograsp_ms.robots"],
)
def test_agent_and_task_register_in_any_import_order(first):
    code = (
        f"{first}; import gymnasium as gym;"
        "env = gym.make('Empty-v1', robot_uids='dingo_gen3lite', sim_backend='cpu', render_backend='none'); env.reset(seed=0);"
        "uid = env.unwrapped.agent.uid; env.close();"
        "env = gym.make('CoGraspTransport-v1', sim_backend='cpu', render_backend='none'); env.reset(seed=0);"
        "print(uid, env.unwrapped.spec.id); env.close()"
    )
    assert _python(code) == "dingo_gen3lite CoGraspTransport-v1"


def test_lazy_specs_equal_what_maniskill_registers():
    code = (
        "import mani_skill.envs, gymnasium as gym, cograsp_ms; from cograsp_ms import registration as r;"
        "specs = {**r.EPISODE_STEPS, **r.MANISKILL_ENVS};"
        "bad = [u for u, n in specs.items() if any(getattr(gym.registry[u], k) != v for k, v in r.gym_spec_kwargs(u, n).items())];"
        "print(bad)"
    )
    assert _python(code) == "[]"
