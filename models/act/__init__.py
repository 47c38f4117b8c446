"""ACT with an action-validity mask head (paper 003): config, processor (normalisation) and model."""

from models.act.configuration_act import ActConfig, MaskHeadConfig, VisionConfig
from models.act.modeling_act import ActModel, ActPolicy

__all__ = ["ActConfig", "ActModel", "ActPolicy", "MaskHeadConfig", "VisionConfig"]
