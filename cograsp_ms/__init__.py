"""CoGrasp-MS: cooperative grasp selection and two-robot transport on ManiSkill3.

Importing the package registers the agent `dingo_gen3lite` and the package's tasks.
"""

from cograsp_ms import robots, tasks  # noqa: F401  (registration side effects)

__version__ = "0.1.0"
