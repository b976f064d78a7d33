"""CoGrasp-MS: cooperative grasp selection and two-robot transport on ManiSkill3.

Importing the package registers the agent `dingo_gen3lite` and the package's tasks with
ManiSkill and gymnasium, lazily: the simulator is imported only when an env is made or
someone imports ManiSkill's envs (cograsp_ms/registration.py), so planning and labelling
stay free of torch, SAPIEN and ManiSkill.
"""

from cograsp_ms import registration

__version__ = "0.1.0"

registration.install()
