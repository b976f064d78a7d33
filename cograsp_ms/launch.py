"""Run any Python module with CoGrasp-MS registered first, so ManiSkill's own scripts see
our agent and tasks:

    python -m cograsp_ms.launch mani_skill.examples.demo_random_action -e HandleLift-v1 -b cpu -rb cpu
"""

import runpy
import sys

import cograsp_ms  # noqa: F401  (registers the agent and tasks)


def main() -> None:
    if len(sys.argv) < 2:
        print("usage: python -m cograsp_ms.launch MODULE [ARGS...]", file=sys.stderr)
        sys.exit(2)
    module = sys.argv[1]
    sys.argv = [module, *sys.argv[2:]]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
