"""Behavior String core: segment motion capture into behaviours (numpy only, no Blender).

Implements the "Behavior String" method of Wei, Liu and Xing: density-peaks clustering of frames,
a run-length letter string, key words, cut points and cycles. See docs/core-api.md.

>>> import bs_segment as bs
>>> motion, truth = bs.make_synthetic_take(seed=0)
>>> result = bs.segment(motion)
"""

import importlib
import importlib.util

from .errors import BSSegmentError, MotionError, MotionFileError, ParameterError

__version__ = "0.1.0"

#: The public names and their modules, imported when first used (PEP 562): ``import bs_segment``
#: and the command line's start import no numpy, so a Ctrl-C while the modules load is the
#: command's own clean ``error: interrupted``.
_LAZY = {
    "read_motion": ".io", "read_amc": ".io", "read_asf": ".io", "read_bvh": ".io",
    "Joint": ".motion", "Motion": ".motion", "Segmentation": ".pipeline", "segment": ".pipeline",
    "PARAMETERS": ".presets", "PRESETS": ".presets", "SCHEMA": ".report", "to_report": ".report",
    "SyntheticTruth": ".synthetic", "make_synthetic_take": ".synthetic",
}


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        # a submodule (``bs.features``, ``bs.synthetic``), as an eager import made them attributes
        if not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
            return importlib.import_module(f".{name}", __name__)
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "BSSegmentError", "MotionError", "MotionFileError", "ParameterError",
    "read_motion", "read_amc", "read_asf", "read_bvh",
    "Joint", "Motion", "Segmentation", "segment", "PARAMETERS", "PRESETS",
    "SCHEMA", "to_report", "SyntheticTruth", "make_synthetic_take", "__version__",
]
