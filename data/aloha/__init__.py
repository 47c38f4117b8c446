"""gym-aloha's bimanual transfer-cube world (issue 27: a world no one here wrote), as the pipeline's second env.

`pip install -e .[aloha]` installs gym-aloha and dm_control. What the project adds: a scripted end-effector expert
(expert.py), a recorder that writes its demonstrations as a LeRobotDataset v3 with the cube's MuJoCo segmentation
masks (record.py), and an adapter env (env.py) that runs gym-aloha's own task (its physics, reset rule and reward)
but renders only the policy's cameras at the policy's size and speaks the pipeline's observation keys.
Everything loads lazily: importing this package never imports MuJoCo or gym-aloha.
"""

from __future__ import annotations

from data.errors import PipelineError

INSTALL_HINT = "pip install -e .[aloha] (gym-aloha and dm_control)"


class AlohaUnavailableError(PipelineError, ImportError):
    """gym-aloha (or dm_control) is not installed."""


def require_aloha() -> None:
    """Raise AlohaUnavailableError in one line when the optional extra is missing."""
    try:
        import dm_control  # noqa: F401
        import gym_aloha  # noqa: F401
    except ImportError as err:
        raise AlohaUnavailableError(f"the aloha world needs gym-aloha: {INSTALL_HINT} ({err})") from None
