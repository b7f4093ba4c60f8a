"""Behavior String core: segment motion capture into behaviours (numpy only, no Blender).

Implements the "Behavior String" method of Wei, Liu and Xing: density-peaks clustering of frames,
a run-length letter string, key words, cut points and cycles. See docs/core-api.md.

>>> import bs_segment as bs
>>> motion, truth = bs.make_synthetic_take(seed=0)
>>> result = bs.segment(motion)
"""

from .errors import BSSegmentError, MotionError, MotionFileError, ParameterError
from .io import read_amc, read_asf, read_bvh, read_motion
from .motion import Joint, Motion
from .pipeline import Segmentation, segment
from .presets import PARAMETERS, PRESETS
from .report import SCHEMA, to_report
from .synthetic import SyntheticTruth, make_synthetic_take

__version__ = "0.1.0"

__all__ = [
    "BSSegmentError", "MotionError", "MotionFileError", "ParameterError",
    "read_motion", "read_amc", "read_asf", "read_bvh",
    "Joint", "Motion", "Segmentation", "segment", "PARAMETERS", "PRESETS",
    "SCHEMA", "to_report", "SyntheticTruth", "make_synthetic_take", "__version__",
]
