"""Named parameter sets and the validated parameter table.

``paper`` is the paper's method literally: raw Euler angles at the source rate,
alpha = beta = 1, d_c so that 1 % of points are neighbours, theta = 0.05, words seen at
least 3 times, lone letters longer than 600 frames at 120 fps (5 s) cut. Given ``cuts=``,
it groups the clips with the kernel cost (``cut_penalty``) like the default.

``default`` is the setting the accuracy benchmark (``bench/accuracy.py``) supports; each
place where it differs from ``paper`` is listed in ``DEFAULT_CHANGES`` with its reason.
Every constant of ``default`` is in seconds or in units of the data's own scale (``d_c``,
the largest density), so it carries across frame rates and skeleton units.

``posture`` is ``default`` for posture and locomotion cuts: the whole body alone.
"""

from __future__ import annotations

import math

from .errors import ParameterError
from .features import ROTATIONS

__all__ = ["PARAMETERS", "PRESETS", "DEFAULT_CHANGES", "resolve_params"]


def _unit(name):
    """The unit a parameter is given in, for error messages (from its name)."""
    for suffix, unit in (("_seconds", " seconds"), ("_fps", " frames per second"), ("_rate", " degrees per second")):
        if name.endswith(suffix):
            return unit
    return ""


def _num(lo=None, hi=None, lo_open=False, hi_open=False, integer=False, none_ok=False):
    def check(name, v):
        if v is None and none_ok:
            return None
        unit = _unit(name)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ParameterError(f"{name} must be a number{unit and ' in' + unit}, got {v!r}")
        try:
            finite = math.isfinite(v)
        except OverflowError:       # an int beyond float range
            finite = False
        if not finite:
            raise ParameterError(f"{name} must be a finite number{unit and ' in' + unit}, got {v}")
        if integer and int(v) != v:
            raise ParameterError(f"{name} must be a whole number, got {v!r}")
        v = int(v) if integer else float(v)
        if lo is not None and (v < lo or (lo_open and v == lo)):
            raise ParameterError(f"{name} must be {'>' if lo_open else '>='} {lo}{unit}, got {v}{unit}")
        if hi is not None and (v > hi or (hi_open and v == hi)):
            raise ParameterError(f"{name} must be {'<' if hi_open else '<='} {hi}{unit}, got {v}{unit}")
        return v
    return check


def _choice(options):
    def check(name, v):
        if v not in options:
            raise ParameterError(f"{name} must be one of {', '.join(map(str, options))}, got {v!r}")
        return v
    return check


def _bones(name, v):
    if v is None:
        return None
    if isinstance(v, str):
        v = [b for b in v.replace(",", " ").split() if b]
    v = list(v)
    if not v or not all(isinstance(b, str) and b for b in v):
        raise ParameterError(f"{name} must be a non-empty list of bone names")
    return v


#: name -> (validator, help)
PARAMETERS = {
    "rotation": (_choice(ROTATIONS), "pose representation: euler (paper, raw angles), unwrap, expmap"),
    "analysis_fps": (_num(1.0, 1000.0, none_ok=True), "analyse at this rate (None: the source rate)"),
    "alpha": (_num(1e-6, 1e6), "weight of the pose distance (Eq. 2)"),
    "beta": (_num(0.0, 1e6), "weight of the speed difference (Eq. 2)"),
    "neighbor_share": (_num(0.0, 0.5, lo_open=True, hi_open=True), "d_c: average share of points within d_c"),
    "min_neighbors": (_num(0.0), "d_c: at least this many neighbours on average, whatever the share (short takes)"),
    "center_rule": (_choice(("gap", "delta")),
                    "centres: gap (paper: before the last gamma gap > theta) or delta (delta >= min_delta * d_c)"),
    "theta": (_num(0.0, 1.0, lo_open=True, hi_open=True), "gap rule: threshold on normalised gamma"),
    "min_delta": (_num(0.0, lo_open=True), "delta rule: a centre is this many d_c from every denser point"),
    "min_density": (_num(0.0, 1.0), "delta rule: a centre's density is at least this share of the largest"),
    "max_centers": (_num(1, 52, integer=True), "at most this many clusters (letters)"),
    "min_cluster_seconds": (_num(0.0, 3600.0), "a cluster holding less time than this loses its centre (0: keep all)"),
    "min_word_count": (_num(1, integer=True), "a word seen fewer times is a transition"),
    "analysis": (_choice(("paper", "kernel")),
                 "how cuts are found: paper (Section IV.B: where a key word's stretch ends) or kernel "
                 "(the least penalised kernel cost of the clips, change_points.py)"),
    "lone_letter_seconds": (_num(0.0), "paper: a lone letter lasting longer is its own behaviour (600 frames at 120 fps)"),
    "min_segment_seconds": (_num(0.0, 3600.0), "kernel: the shortest clip, in seconds (with n_cuts and not set: "
                                               "at most half an even share of the take)"),
    "n_cuts": (_num(0, 10000, integer=True), "kernel: cut the take exactly this many times (0: as many as the "
                                            "penalty pays for)"),
    "cut_penalty": (_num(0.0, 3600.0, lo_open=True),
                    "kernel: the price of a cut, in seconds of the take's own spread (its kernel cost per sample "
                    "within 8 s stretches): a cut is made where the clips it separates are coded more cheaply apart "
                    "than together by more than this many seconds of the take's usual variation; also the price "
                    "that keeps two clips apart as different behaviours"),
    "body_share": (_num(0.0, 1.0), "kernel: the share of the cut criterion given to the whole body (the root's travel "
                                   "over the floor, height and climb rate); the joints' poses share the rest (0: poses "
                                   "only; 1: the body only)"),
    "refine_seconds": (_num(0.0, 60.0), "kernel: each cut is placed at the source rate within this many seconds "
                                        "(0: where the analysis rate puts it)"),
    "cycle_rule": (_choice(("windows", "self_similarity")),
                   "clip cycles: windows (paper: mean matched window of the key word) or self_similarity (periods.py)"),
    "bones": (_bones, "use only these joints (None: all but the root)"),
    "block": (_num(16, integer=True), "rows per distance block (memory ~ 8 * block * n bytes)"),
}

PRESETS = {
    "paper": {
        "rotation": "euler",
        "analysis_fps": None,
        "alpha": 1.0,
        "beta": 1.0,
        "neighbor_share": 0.01,
        "min_neighbors": 0.0,
        "center_rule": "gap",
        "theta": 0.05,
        "min_delta": 2.0,
        "min_density": 0.1,
        "max_centers": 52,
        "min_cluster_seconds": 0.0,
        "min_word_count": 3,
        "analysis": "paper",
        "lone_letter_seconds": 5.0,
        "min_segment_seconds": 3.0,
        "n_cuts": 0,
        "cut_penalty": 1.5,
        "refine_seconds": 0.0,
        "body_share": 0.0,
        "cycle_rule": "windows",
        "bones": None,
        "block": 1024,
    },
}
PRESETS["default"] = dict(
    PRESETS["paper"], rotation="expmap", analysis_fps=15.0, beta=0.0, min_neighbors=20.0, center_rule="delta",
    min_delta=1.0, min_density=0.0, min_cluster_seconds=3.0, analysis="kernel", lone_letter_seconds=3.0,
    min_segment_seconds=1.0, refine_seconds=0.5, body_share=0.5, cycle_rule="self_similarity")

#: Cuts where the whole body's posture or locomotion changes (standing, walking, sitting down,
#: on a chair, standing up, leaning down), not where a gesture of the arms does: ``default``
#: with the body alone. It differs from ``default`` in what it looks at, not in any constant.
PRESETS["posture"] = dict(PRESETS["default"], body_share=1.0)

#: Where ``default`` differs from ``paper``, and why. What each setting scores is printed by
#: ``bench/accuracy.py`` (leave one out over the real takes and the performers first); the values
#: of ``cut_penalty``, ``refine_seconds`` and ``body_share`` are searched on every fold of its
#: take-out, on the CMU takes and the Human3.6M performers together (``bench/take_out.py``);
#: ``min_segment_seconds`` is the shortest behaviour a user would keep, a floor, not a price.
DEFAULT_CHANGES = {
    "rotation": "expmap: rotation vectors have no +-180 degree wrap, do not depend on the Euler order, and keep "
                "distances when a bone's rest frame changes (AMC file vs Blender bones give the same cuts)",
    "analysis_fps": "15 fps: a behaviour's cycle lasts a second or more, so 15 samples a second still see every "
                    "pose it passes through; the cuts are then placed at the source rate (refine_seconds), and "
                    "the distance work is 64 times smaller than at 120 fps",
    "beta": "0: the speed magnitude of Eq. 2 separates a pose passed quickly from the same pose passed "
            "slowly, which splits one behaviour into letters for its fast and slow phases",
    "min_neighbors": "20: on short or low-rate takes 1 % of the points is a handful, too few for a density "
                     "estimate; the share is raised so a point has 20 neighbours on average",
    "center_rule": "delta: every density peak at least d_c (the kernel's reach) from any denser point is a "
                   "centre; the gamma-gap rule keeps only the two or three largest clusters, too few letters to "
                   "tell the behaviours apart",
    "min_cluster_seconds": "3 s: a centre whose cluster holds less than 3 s of frames is a pose the motion only "
                           "passes through; it would be a letter of its own for a fraction of a cycle",
    "analysis": "kernel (change_points.py): one criterion, the kernel cost of the clips plus a price per cut, "
                "minimised exactly; the paper's rule cuts only where a key word's stretch ends, so a behaviour "
                "spelled by one long letter is never cut off, and every short word makes a cut",
    "lone_letter_seconds": "3 s (only the paper's cut rule reads it)",
    "min_segment_seconds": "1 s: the shortest behaviour a user would keep (a sit-down, a jump); a floor only: the "
                           "price of a cut is the take's own (cut_penalty)",
    "cut_penalty": "1.5 s of the take's own spread: the count follows how much the take varies within its "
                   "behaviours, not one constant in kernel units (chosen by the take-out, bench/take_out.py)",
    "refine_seconds": "0.5 s: a cut found at 15 fps is placed at the source frame where the clip before it stops "
                      "looking like itself (a transition goes with the behaviour it leads into)",
    "body_share": "0.5: the pose leaves the root out, but a walk travels where a punch stands, and sitting, "
                  "crouching and standing carry the pelvis at different heights; the root's travel, height and climb "
                  "rate, in the skeleton's own size, say so without saying where or which way (the share is chosen "
                  "by the take-out, bench/take_out.py)",
    "cycle_rule": "self_similarity (periods.py): a clip's cycle is the lag at which its poses come back, measured "
                  "on the clip itself; the key word's windows mix the transition letters into the cycle",
}


def resolve_params(preset="default", **overrides):
    """The full, validated parameter dict of ``preset`` with ``overrides`` applied."""
    if preset not in PRESETS:
        raise ParameterError(f"unknown preset {preset!r}: use one of {', '.join(PRESETS)}")
    unknown = sorted(set(overrides) - set(PARAMETERS))
    if unknown:
        raise ParameterError(f"unknown parameter(s): {', '.join(unknown)}")
    params = dict(PRESETS[preset])
    params.update(overrides)
    out = {k: PARAMETERS[k][0](k, params[k]) for k in PARAMETERS}
    if out["n_cuts"] and out["analysis"] != "kernel":
        raise ParameterError("n_cuts needs analysis='kernel' (the paper's cut rule cannot be told a count)")
    return out
