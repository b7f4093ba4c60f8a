"""Named parameter sets and the validated parameter table.

``paper`` is the paper's method literally: raw Euler angles at the source rate,
alpha = beta = 1, d_c so that 1 % of points are neighbours, theta = 0.05, words seen at
least 3 times, lone letters longer than 600 frames at 120 fps (5 s) cut.

``default`` is the setting the accuracy benchmark (``bench/accuracy.py``) supports; each
place where it differs from ``paper`` is listed in ``DEFAULT_CHANGES`` with its reason.
Every constant of ``default`` is in seconds or in units of the data's own scale (``d_c``,
the largest density), so it carries across frame rates and skeleton units.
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


def _bool(name, v):
    if not isinstance(v, bool):
        raise ParameterError(f"{name} must be true or false, got {v!r}")
    return v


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
    "alpha": (_num(0.0, 1e6, lo_open=True), "weight of the pose distance (Eq. 2)"),
    "beta": (_num(0.0, 1e6), "weight of the speed difference (Eq. 2)"),
    "neighbor_share": (_num(0.0, 0.5, lo_open=True, hi_open=True), "d_c: average share of points within d_c"),
    "min_neighbors": (_num(0.0), "d_c: at least this many neighbours on average, whatever the share (short takes)"),
    "center_rule": (_choice(("gap", "delta")),
                    "centres: gap (paper: before the last gamma gap > theta) or delta (delta >= min_delta * d_c)"),
    "theta": (_num(0.0, 1.0, lo_open=True, hi_open=True), "gap rule: threshold on normalised gamma"),
    "min_delta": (_num(0.0, lo_open=True), "delta rule: a centre is this many d_c from every denser point"),
    "min_density": (_num(0.0, 1.0), "delta rule: a centre's density is at least this share of the largest"),
    "max_centers": (_num(1, 52, integer=True), "at most this many clusters (letters)"),
    "min_cluster_seconds": (_num(0.0), "a cluster holding less time than this loses its centre (0: keep all)"),
    "min_word_count": (_num(1, integer=True), "a word seen fewer times is a transition"),
    "analysis": (_choice(("paper", "units")), "string analysis: paper (Section IV.B cut rule) or units (units.py)"),
    "lone_letter_seconds": (_num(0.0), "a lone letter lasting longer is its own behaviour (paper: 600 frames at 120 fps)"),
    "min_segment_seconds": (_num(0.0), "units: a clip shorter than this joins the neighbour sharing more of its letters "
                                       "(a tie: the nearer by poses); short pieces in a row are read together"),
    "split_clips": (_bool, "read every clip of at least 2 x min_segment_seconds again on its own (second_look.py)"),
    "join_clips": (_bool, "join neighbouring clips that differ no more than they change inside, and behaviours "
                          "whose frames are not apart and never neighbours (second_look.py)"),
    "behavior_apart": (_num(0.0, lo_open=True),
                       "second look: frames this many d_c apart (median nearest-frame distance) are different behaviours"),
    "transition_ratio": (_num(0.0), "a clip's last frames that repeat its cycle this many times worse than its median "
                                    "go to the next clip (transitions.py; 0: off)"),
    "turn_rate": (_num(0.0), "a root turning faster than this many degrees per second beside a cut goes with the "
                             "travelling clip (turns.py; 0: off)"),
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
        "min_segment_seconds": 0.0,
        "split_clips": False,
        "join_clips": False,
        "behavior_apart": 3.0,
        "transition_ratio": 0.0,
        "turn_rate": 0.0,
        "cycle_rule": "windows",
        "bones": None,
        "block": 1024,
    },
}
PRESETS["default"] = dict(
    PRESETS["paper"], rotation="expmap", analysis_fps=120.0, beta=0.0, min_neighbors=20.0, center_rule="delta",
    min_delta=1.0,
    min_density=0.0, min_cluster_seconds=3.0, analysis="units", lone_letter_seconds=3.0, min_segment_seconds=3.0,
    split_clips=True, join_clips=True, transition_ratio=2.5, turn_rate=30.0,
    cycle_rule="self_similarity")

#: Where ``default`` differs from ``paper``, and why. Figures: micro precision/recall or cuts
#: correct of reported on CMU 86_01 + 86_09 (``python bench/accuracy.py``; the paper preset gets
#: 0.50/0.20) and on the generated groups of the same script (``--trials hard``: 19 takes, 59
#: cuts; ``unseen``: 65 further seeds, 195 cuts; ``brief``: 20 takes of 3.5-4.5 s behaviours,
#: 60 cuts; ``turns``: 10 walks turning round beside a behaviour done standing, 20 cuts). The
#: default scores CMU 1.00/1.00 (10 of 10, ARI 0.90; the same with the takes resampled to 60 and
#: 30 fps), hard 59 of 59, unseen 193 of 195, brief 60 of 60, turns 20 of 20. A
#: string-analysis setting that won on CMU alone (0.80/0.80 before the second look) found 0 of 8
#: cuts around held poses and 2 of 8 on the squat rigs of ``tests/binary``: not kept.
DEFAULT_CHANGES = {
    "rotation": "expmap: rotation vectors have no +-180 degree wrap, do not depend on the Euler order, and keep "
                "distances when a bone's rest frame changes (AMC file vs Blender bones give the same cuts); "
                "on CMU raw Euler angles score the same",
    "analysis_fps": "at most 120 fps (CMU's rate; slower sources are analysed at their own rate): 30 fps is 16x "
                    "cheaper (use it for hour-long takes) and finds 10 of 10 on CMU and 59 of 59 hard generated "
                    "cuts too, but 191 of 199 reported on the unseen takes (120 fps: 193 of 195); 60 fps: CMU "
                    "10 of 10, hard 59 of 59",
    "beta": "0: the speed term of Eq. 2 lowered CMU P/R wherever it was tried (e.g. 0.80/0.80 -> 0.67/0.60)",
    "min_neighbors": "20: on short or low-rate takes 1 % of the points is a handful, too few for a density "
                     "estimate; the share is raised so a point has 20 neighbours on average. CMU at 120 and 60 "
                     "fps is the same for any floor from 0 to 30; CMU resampled to 30 fps (bench --trials "
                     "cmu-rates) finds 10 of 10 at 20, 9 of 10 at 25 and 30 (before the turn rule 9 and 7; before "
                     "the transition rule: 8 of 10 "
                     "at 15 and 20, 7 of 11 at 0 and 10, 6 of 10 at 25 and 30); hard and unseen takes are the "
                     "same from 0 to 30 (42 generated takes resampled to 30 fps: 136 of 138 at 20 and at 30). "
                     "The cost, before the one-behaviour split of the second look: brief takes (--trials "
                     "brief, 3.5-4.5 s behaviours at 120 fps, where 1 % is 24 neighbours) found 56 of 60 at 20, "
                     "57 at 25, 59 at 30 (with it: 60 at 20). Real captures at 30 fps were preferred to clean "
                     "generated ones. An earlier default needed 30 on short 30 fps takes "
                     "(13/15 -> 18/18 cuts found/reported); the second look made that moot",
    "center_rule": "delta: every density peak at least d_c (the kernel's reach) from any denser point is a "
                   "centre; the gamma-gap rule finds 2-3 clusters on CMU, too few to tell walking from the "
                   "behaviours between walks (0.33/0.10 with it)",
    "min_cluster_seconds": "3 s: a centre whose cluster holds less than 3 s of frames is a point the motion only "
                           "passes through (fast squats split into a dozen one-frame letters); without it the "
                           "squat rigs lose most cuts (8/8 -> 2/7 cuts found/reported)",
    "analysis": "units (units.py): cuts at both ends of every behaviour, clips of 3 s at least (none: 99 cuts "
                "reported for 48 on the generated takes); the paper's end-only cut rule misses every behaviour "
                "that is one long letter and over-cuts the rest. A letter held for two cycles inside a key word's "
                "stretch is a unit of its own, its boundary placed by the poses (hard bench takes 56 of 60 -> 59 "
                "of 59 with the steady-neighbour join; CMU the same, 86_01's kick is such a letter)",
    "lone_letter_seconds": "3 s, the shortest clip: a lone letter that long is a behaviour. 2 s gives CMU 8 of 11 "
                           "(a 3 s pause inside 86_09's look-around is cut), 5 s (the paper's) 8 of 10 but loses "
                           "cuts around short behaviours (held-pose steps: 139 vs 141 of 144); 3 and 4 s: 8 of 10 "
                           "and 141",
    "split_clips": "on (second_look.py): clips of 6 s or more are read again on their own and split where the "
                   "pieces are 3 d_c apart; without it CMU 0.78/0.70 (7 of 9), with it 0.80/0.80 (86_01 kick -> punch "
                   "found); takes whose clusters are forced to merge behaviours 4 -> 36 of 36; exercise routines "
                   "whose rests hold an exercise pose (8 takes, 48 cuts) 29 of 31 reported -> 46 of 48; no other "
                   "generated take changes (12 local cuts inside long, drifting behaviours rejected). A clip "
                   "the local string reads as one behaviour is split at its best letter-share split when the "
                   "pieces are apart and 15x further apart than their own change: brief takes 56 -> 60 of 60, "
                   "unseen 194 -> 193 of 195, CMU the same",
    "join_clips": "on (second_look.py): behaviours whose frames are less than 3 d_c apart and never neighbours "
                  "are one; CMU ARI 0.76 -> 0.86 (the three walks of 86_01 get one id), generated takes unchanged; "
                  "neighbouring clips apart by less than 1.5 x the smaller of their own changes are one clip "
                  "(held poses that sway: 12 false cuts fewer on 65 seeded takes, none lost)",
    "transition_ratio": "2.5 (transitions.py): a clip's trailing frames whose poses do not come back one cycle "
                        "earlier (2.5x the clip's median mismatch) go to the next clip; CMU 8 -> 9 of 10 (86_09 "
                        "clap -> stand-and-clap), unseen 193 -> 194 of 195, brief 55 -> 56 of 56; CMU needs 2 to 3, "
                        "the generated takes are the same from 1.5 to 5",
    "turn_rate": "30 degrees per second (turns.py): a turn of the root beside a cut between a clip that travels "
                 "(goes straight over the floor) and one that stands goes with the travelling clip (within half "
                 "its cycle); CMU 9 -> 10 of 10 (86_01 walk -> kick 3303 -> 3217; each walk of both takes that "
                 "ends beside another behaviour turns round there), the same at 60 and 30 fps and for rates "
                 "from 15 to 45; the generated groups have no turns and are unchanged, turn takes 0 -> 20 of 20",
    "cycle_rule": "self_similarity (periods.py): a clip's cycle is the lag at which its poses come back; "
                  "generated takes within 1 % of the true period (windows: within 3 %, one behaviour none); "
                  "86_01 walking 206, jumping 270, kicking 294 frames (windows: 255, 282, 968)",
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
    return {k: PARAMETERS[k][0](k, params[k]) for k in PARAMETERS}
