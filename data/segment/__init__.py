"""`stage=segment`: object-anchored sub-tasks, instance masks and quality flags (layout in layout.py)."""

from data.segment.config import SamConfig, SegmentConfig, SegmentConfigError, validate_segment
from data.segment.stage import segment_dataset

__all__ = ["SamConfig", "SegmentConfig", "SegmentConfigError", "segment_dataset", "validate_segment"]
