"""A turn belongs to the travelling behaviour beside it (``turn_rate``).

The pose leaves the root out (the paper's choice: where the performer stands and faces says
nothing about what they do), so the clusters cannot see a performer turn round. People who
cut a take by eye do see it, and they give the turn to the locomotion: a walk that ends by
turning to face the next task ends when the turn ends, and a walk that starts by turning
away starts when the turn starts. The steps that follow a closing turn lead into the next
behaviour; their poses still look like walking, so every pose rule keeps them in the walk.

This module reads the root's own channels, which the pose leaves out:

- *up* is the axis along which the root translation spreads least over the take (a floor
  is a plane: a travelling performer spreads metres across it and centimetres above it).
  A take whose root does not spread over a plane (the second spread below twice the
  smallest, as standard deviations) has no turns to tell: nothing moves.
- *yaw rate* is the root's rotation from frame to frame about *up* (degrees per second,
  averaged over ``SMOOTH_SECONDS``); a *turn* is a run of frames turning one way faster
  than ``turn_rate`` that adds up to at least ``MIN_TURN_DEGREES``.
- *travel speed* of a clip is the median speed of the root across the floor over the
  clip's frames outside turns; its *straightness* is the median, over the one-second
  windows inside the clip, of how far the root gets across the floor in the window over
  the length of the path it takes there (1 going straight on; a root that sways or steps
  about in place comes back towards where it was). A clip *travels* when its straightness
  is at least ``STRAIGHT`` and *stands beside* a travelling clip when it is less straight
  than that and slower than ``STAND_SHARE`` of that clip's speed. Both are ratios of the
  root's own motion: no skeleton size or unit enters.

At a cut between a clip that travels and one that stands beside it, a turn that begins in
the travelling clip (for a clip before the cut) or ends in it (for a clip after the cut)
and reaches within half that clip's cycle of the cut moves the cut to the turn's end (or
start). The cut moves at most
half a cycle, and each clip keeps ``min_keep_frames``. A travelling clip with no cycle
moves no cut.

Measured (``bench/accuracy.py``, ``turn_rate`` 30): on CMU 86_01 and 86_09 each of the four
walks that end beside another behaviour turns round there (by 170-185 degrees in 86_01, 47 in
86_09), and one of the three walks that start after one turns first; the human cut lies in
the last (or first) quarter of the turn in all five. The rule
moves 86_01 walk -> kick 3303 -> 3217 (window 3150-3250): CMU 9 -> 10 of 10 (ARI 0.87 ->
0.90), the same with the takes resampled to 60 and 30 fps. Two more cuts move and come nearer
the human's: 86_01 walk -> punch 1958 -> 1996 (human 1980) and 86_09 walk -> look around 999
-> 1030 (1020). The generated groups have no turns (their root faces one way) and are
unchanged; ``turn`` takes (``synthetic.make_turn_take``, ``--trials turns``) pin the rule. CMU
and the turn takes give the same for ``turn_rate`` from 15 to 45 (at 60 CMU 9 of 10, turns 19
of 20), ``MIN_TURN_DEGREES`` from 30 to 90, ``SMOOTH_SECONDS`` from 0.1 to 0.5, ``STRAIGHT``
from 0.75 to 0.97 and ``STAND_SHARE`` from 0.5 to 1 (CMU 9 at 0.3: 86_01's kicks step about,
at 0.36 of the walk's speed).
Straightness on CMU: walks 0.98-1.00 and 86_01's jumps 0.99 (they hop forward: the walk ->
jump and jump -> walk cuts stay where the poses put them, 509 and 1189, human 550 and 1150), every
behaviour done standing 0.28-0.70 (look around 0.70, the kicks 0.62). Without the
straightness test CMU is the same, but two clips done standing, one a little faster, would
pass the speed test alone.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .behavior_string import run_bounds
from .features import joint_quat
from .rotations import continuous_quat, quat_multiply, rotvec_from_quat

__all__ = ["RootTravel", "root_travel", "find_turns", "give_turns_to_travel",
           "SMOOTH_SECONDS", "MIN_TURN_DEGREES", "STAND_SHARE", "STRAIGHT", "STRAIGHT_SECONDS"]

#: Averaging window of the yaw rate and the travel speed: a quarter of a second smooths a
#: step's sway of the pelvis but not a turn (CMU turns take 0.8-2 s).
SMOOTH_SECONDS = 0.25
#: A turn adds up to at least this many degrees: a walk's pelvis sways by 5-10 degrees.
MIN_TURN_DEGREES = 45.0
#: A clip that travels less than this share of its neighbour's speed stands beside it.
STAND_SHARE = 0.5
#: A clip travels when its straightness is at least this (CMU: walks 0.98-1.00, clips done
#: standing 0.28-0.70; walking round a circle of 1 m radius at 1.2 m/s gives 0.94).
STRAIGHT = 0.9
#: Straightness is measured over windows this long.
STRAIGHT_SECONDS = 1.0
#: The floor must spread this many times further than the root moves above it (std ratio).
MIN_FLOOR_SPREAD = 2.0


@dataclass(frozen=True)
class RootTravel:
    """The root's motion over the floor, per source frame."""

    up: np.ndarray            # unit vector
    speed: np.ndarray         # (n,) across the floor, translation units per second
    yaw_rate: np.ndarray      # (n,) degrees per second about ``up``
    straightness: np.ndarray  # (n,) over the window starting at each frame (nan past the end)
    window: int               # frames per straightness window


def _smooth(x, width):
    if width <= 1 or x.size < width:
        return x
    pad = np.pad(x, (width // 2, width - 1 - width // 2), mode="edge")
    return np.convolve(pad, np.ones(width) / width, mode="valid")


def root_travel(motion):
    """The root's travel over the floor, or None when the motion cannot tell it.

    None when the motion has no root translation or rotation channels (a plain array), fewer
    than 3 frames, or a root that does not spread over a plane (see the module docstring).
    """
    if motion.n_frames < 3:
        return None
    trans = next((j for j in motion.joints if j.is_root and j.kind == "translation" and len(j.channels) == 3), None)
    rot = next((j for j in motion.joints if j.is_root and j.kind in ("euler", "quaternion", "axis_angle")), None)
    if trans is None or rot is None:
        return None
    P = motion.values[:, list(trans.channels)]
    if not np.all(np.isfinite(P)):
        return None
    spread, axes = np.linalg.eigh(np.cov(P, rowvar=False))  # ascending
    if spread[1] <= 0.0 or spread[1] < MIN_FLOOR_SPREAD ** 2 * max(spread[0], 0.0):
        return None
    up = axes[:, 0]
    width = max(1, int(round(SMOOTH_SECONDS * motion.fps)))
    step = np.diff(P, axis=0)
    across = step - np.outer(step @ up, up)
    speed = np.linalg.norm(across, axis=1) * motion.fps
    q = continuous_quat(joint_quat(motion, rot))
    conj = q[:-1] * np.array([1.0, -1.0, -1.0, -1.0])
    turn = rotvec_from_quat(quat_multiply(q[1:], conj)) @ up  # world-frame increments about up
    yaw = np.degrees(turn) * motion.fps
    if not np.all(np.isfinite(yaw)):
        return None
    per_frame = lambda v: _smooth(np.concatenate([v[:1], v]), width)  # noqa: E731  (frame i: step i-1 -> i)
    window = max(1, int(round(STRAIGHT_SECONDS * motion.fps)))
    return RootTravel(up=up, speed=per_frame(speed), yaw_rate=per_frame(yaw),
                      straightness=_straightness(P - np.outer(P @ up, up), window), window=window)


def _straightness(H, w):
    """Per frame ``t``: ``|H[t + w] - H[t]|`` over the path length from ``t`` to ``t + w``."""
    out = np.full(H.shape[0], np.nan)
    if H.shape[0] <= w:
        return out
    path = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(H, axis=0), axis=1))])
    length = path[w:] - path[:-w]
    reach = np.linalg.norm(H[w:] - H[:-w], axis=1)
    out[:-w] = np.where(length > 0, reach / np.where(length > 0, length, 1.0), 0.0)
    return out


def find_turns(yaw_rate, fps, *, min_rate, min_degrees=MIN_TURN_DEGREES):
    """Turns as ``(start, end, degrees)`` (inclusive frames): runs turning one way faster than
    ``min_rate`` degrees per second that add up to ``min_degrees``."""
    rate = np.asarray(yaw_rate, dtype=float)
    sign = np.where(rate > min_rate, 1, np.where(rate < -min_rate, -1, 0))
    if rate.size == 0:
        return []
    turns = []
    for a, length in zip(*run_bounds(sign)):
        b = a + length - 1
        total = abs(float(rate[a:b + 1].sum())) / fps
        if sign[a] != 0 and total >= min_degrees:
            turns.append((int(a), int(b), total))
    return turns


def _travel(travel, sg, turning):
    """(travel speed, straightness) of clip ``sg``: straightness over the windows inside it."""
    own = ~turning[sg.start:sg.end + 1]
    s = travel.speed[sg.start:sg.end + 1]
    straight = travel.straightness[sg.start:sg.end + 2 - travel.window]
    straight = straight[np.isfinite(straight)]
    return float(np.median(s[own] if own.any() else s)), float(np.median(straight)) if straight.size else 0.0


def give_turns_to_travel(motion, segments, *, min_rate, min_keep_frames, cycles):
    """``segments`` with each cut beside a turn moved to the travelling clip's turn end or start.

    Parameters
    ----------
    motion : Motion
        The take (its root channels; see ``root_travel``).
    segments : list of Segment
    min_rate : float
        Turning faster than this many degrees per second is a turn; 0 leaves the segments.
    min_keep_frames : int
        Each clip keeps at least this many frames.
    cycles : callable
        ``cycles(segment)``: the clip's cycle in frames, or None.

    Returns the input list when nothing moves.
    """
    if min_rate <= 0 or len(segments) < 2:
        return segments
    travel = root_travel(motion)
    if travel is None:
        return segments
    turns = find_turns(travel.yaw_rate, motion.fps, min_rate=min_rate)
    if not turns:
        return segments
    turning = np.zeros(motion.n_frames, dtype=bool)
    for a, b, _ in turns:
        turning[a:b + 1] = True
    out = list(segments)
    moved = False
    for i in range(len(out) - 1):
        A, B = out[i], out[i + 1]
        (sa, ga), (sb, gb) = _travel(travel, A, turning), _travel(travel, B, turning)
        cut = B.start
        if ga >= STRAIGHT and gb < STRAIGHT and sb < STAND_SHARE * sa:  # A travels: its turn's end
            reach = 0.5 * (cycles(A) or 0.0)
            ends = [b + 1 for a, b, _ in turns if A.start <= a < cut and abs(b + 1 - cut) <= reach]
            new = max(ends) if ends else None
        elif gb >= STRAIGHT and ga < STRAIGHT and sa < STAND_SHARE * sb:  # B travels: its turn's start
            reach = 0.5 * (cycles(B) or 0.0)
            starts = [a for a, b, _ in turns if cut <= b <= B.end and abs(a - cut) <= reach]
            new = min(starts) if starts else None
        else:
            continue
        if new is None or new == cut:
            continue
        if new - A.start < min_keep_frames or B.end + 1 - new < min_keep_frames:
            continue
        out[i] = replace(A, end=new - 1)
        out[i + 1] = replace(B, start=new)
        moved = True
    return out if moved else segments
