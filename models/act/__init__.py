"""ACT with an action-validity mask head (paper 003): config and model (normalisation: models/common/normalize.py)."""

from models.act.configuration_act import ActConfig, MaskHeadConfig, VisionConfig
from models.act.modeling_act import ActModel, ActPolicy

__all__ = ["ActConfig", "ActModel", "ActPolicy", "MaskHeadConfig", "VisionConfig"]
