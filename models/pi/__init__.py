"""π-style flow-matching policy with an action-validity mask head: config, prefix, action expert, flow, policy."""

from models.pi.configuration_pi import (
    ExpertConfig,
    FlowConfig,
    LanguageModelConfig,
    PiConfig,
    VisionTowerConfig,
)
from models.pi.modeling_pi import PiModel, PiPolicy

__all__ = ["ExpertConfig", "FlowConfig", "LanguageModelConfig", "PiConfig", "PiModel", "PiPolicy", "VisionTowerConfig"]
