"""Seeded synthetic captures with known cuts, behaviours and cycles.

The skeleton has the CMU layout (29 bones, the root's 6 channels plus 56 joint angles,
the same ``dof`` lists as CMU subject 86). Each behaviour is a periodic motion: a
behaviour-specific mean pose plus, on a behaviour-specific subset of joints, a
fundamental and a second harmonic with cycle ``period_s`` (in degrees, a few tens of
degrees like real limb swings). Consecutive clips blend over ``blend_s`` seconds
(smoothstep), a little Gaussian noise is added, and the root drifts forward. A true cut
is the middle of a blend; its accepted window is the blend widened by half a second on
each side, like the human windows of the CMU ground truth.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .io.asf import Bone, Skeleton, bone_ends
from .motion import Y_UP, Joint, Motion, rest_height

__all__ = ["CMU_DOFS", "SyntheticTruth", "make_synthetic_take", "make_held_pose_take", "make_squat_take",
           "make_pose_steps_take", "make_routine_take", "make_turn_take",
           "cmu_like_motion", "many_joints_take", "acclaim_skeleton_text", "write_acclaim", "write_synthetic_library",
           "synthetic_skeleton", "make_move_take", "make_moves_take", "MOVES", "UNIT_M"]

#: (bone, dofs) of the CMU skeleton, in AMC order.
CMU_DOFS = (
    ("root", "xyzxyz"), ("lfemur", "xyz"), ("ltibia", "x"), ("lfoot", "xz"), ("ltoes", "x"),
    ("rfemur", "xyz"), ("rtibia", "x"), ("rfoot", "xz"), ("rtoes", "x"), ("lowerback", "xyz"),
    ("upperback", "xyz"), ("thorax", "xyz"), ("lowerneck", "xyz"), ("upperneck", "xyz"), ("head", "xyz"),
    ("lclavicle", "yz"), ("lhumerus", "xyz"), ("lradius", "x"), ("lwrist", "y"), ("lhand", "xz"),
    ("lfingers", "x"), ("lthumb", "xz"), ("rclavicle", "yz"), ("rhumerus", "xyz"), ("rradius", "x"),
    ("rwrist", "y"), ("rhand", "xz"), ("rfingers", "x"), ("rthumb", "xz"),
)


@dataclass
class SyntheticTruth:
    """What a synthetic take is known to contain (0-based sample indices).

    ``cuts``: first frame of every clip but the first; ``windows``: accepted (lo, hi)
    per cut; ``behaviors``: behaviour index of each clip; ``names``: names of the
    behaviours; ``periods``: cycle of each behaviour in frames; ``labels``: behaviour
    index per frame (the blend's first half belongs to the clip before the cut).
    """

    cuts: list
    windows: list
    behaviors: list
    names: list
    periods: list
    labels: np.ndarray


def cmu_like_motion(values, fps, frame_start=1, source=None):
    """Wrap ``(n, 62)`` CMU-layout values as a Motion (root first, then joints)."""
    channels, joints, col = [], [], 0
    for bone, dofs in CMU_DOFS:
        if bone == "root":
            channels += ["root.tx", "root.ty", "root.tz", "root.rx", "root.ry", "root.rz"]
            joints.append(Joint("root.position", "translation", (0, 1, 2), is_root=True))
            joints.append(Joint("root", "euler", (3, 4, 5), order="XYZ", is_root=True))
            col = 6
            continue
        channels += [f"{bone}.r{a}" for a in dofs]
        joints.append(Joint(bone, "euler", tuple(range(col, col + len(dofs))), order=dofs.upper()))
        col += len(dofs)
    return Motion(values=values, channels=channels, joints=joints, fps=fps, frame_start=frame_start,
                  source=source, meta={"format": "synthetic", "up": Y_UP,
                                                   "rest_height": rest_height(bone_ends(_ACCLAIM_BONES), Y_UP),
                                                   "metres_per_unit": UNIT_M})


#: The generated root's height over the floor (``root.ty``).
ROOT_HEIGHT = 17.0


def _behaviour(rng, n_ch):
    mean = rng.normal(0.0, 12.0, n_ch)
    active = rng.random(n_ch) < 0.35
    amp1 = np.where(active, rng.uniform(15.0, 40.0, n_ch), rng.uniform(0.0, 2.0, n_ch))
    amp2 = amp1 * rng.uniform(0.1, 0.4, n_ch)
    ph1 = rng.uniform(0, 2 * np.pi, n_ch)
    ph2 = rng.uniform(0, 2 * np.pi, n_ch)
    return mean, amp1, amp2, ph1, ph2


def _slow_sines(rng, t, amplitude, periods_s, n_ch):
    """``amplitude * sin(2 pi t / P + phi)`` per channel, ``P`` uniform in ``periods_s``, random ``phi``."""
    return amplitude * np.sin(2 * np.pi * t[:, None] / rng.uniform(*periods_s, n_ch) + rng.uniform(0.0, 2 * np.pi, n_ch))


def make_synthetic_take(*, seed=0, n_behaviors=3, sequence=None, clip_seconds=(8.0, 12.0),
                        periods_s=None, fps=120.0, blend_s=0.4, noise_deg=0.3, window_s=0.5, drift_deg=0.0,
                        durations_s=None):
    """A synthetic capture and its truth.

    Parameters
    ----------
    seed : int
        Everything is drawn from ``numpy.random.default_rng(seed)``.
    n_behaviors : int
        Number of distinct behaviours.
    sequence : list of int, optional
        Behaviour of each clip (a behaviour may come back); default
        ``[0, 1, ..., n_behaviors - 1, 0]``.
    clip_seconds : (float, float)
        Clip durations are drawn uniformly in this range.
    durations_s : list of float, optional
        The duration of each clip of ``sequence`` instead (nothing drawn for them).
    periods_s : list of float, optional
        Cycle of each behaviour in seconds; default drawn in 1.0..2.5 s.
    fps : float
    blend_s : float
        Length of the transition between clips.
    noise_deg : float
        Standard deviation of the added noise.
    window_s : float
        Half a second, by default, on each side of the blend is an accepted cut.
    drift_deg : float
        Amplitude of a slow drift added to every joint channel (a sine of period 20-40 s
        and random phase per channel, from a generator of its own so that the rest of
        the take does not change): one behaviour that wanders, not a new behaviour.

    Returns
    -------
    (Motion, SyntheticTruth)
    """
    rng = np.random.default_rng(seed)
    if sequence is None:
        sequence = list(range(n_behaviors)) + [0]
    sequence = [int(b) for b in sequence]
    n_beh = max(sequence) + 1
    if periods_s is None:
        periods_s = list(rng.uniform(1.0, 2.5, n_beh))
    n_ch = 56
    behs = [_behaviour(rng, n_ch) for _ in range(n_beh)]
    lengths = [int(round(rng.uniform(*clip_seconds) * fps)) for _ in sequence]
    if durations_s is not None:
        if len(durations_s) != len(sequence):
            raise ValueError(f"durations_s needs one duration per clip ({len(sequence)}), got {len(durations_s)}")
        lengths = [int(round(float(d) * fps)) for d in durations_s]
    n = int(sum(lengths))
    t = np.arange(n) / fps
    poses = np.empty((n_beh, n, n_ch))
    for b, (mean, a1, a2, p1, p2) in enumerate(behs):
        w = 2 * np.pi / periods_s[b]
        poses[b] = mean + a1 * np.sin(w * t[:, None] + p1) + a2 * np.sin(2 * w * t[:, None] + p2)
    weights = np.zeros((n_beh, n))
    bounds = np.concatenate([[0], np.cumsum(lengths)])
    half = int(round(blend_s * fps / 2))
    for k, b in enumerate(sequence):
        weights[b, bounds[k]:bounds[k + 1]] = 1.0
    # smooth the step weights over the blend
    if half > 0:
        x = np.linspace(0, 1, 2 * half + 1)
        ramp = x * x * (3 - 2 * x)
        for k, c in enumerate(bounds[1:-1], start=1):
            a, z = c - half, c + half + 1
            before, after = sequence[k - 1], sequence[k]
            weights[before, a:z] = 1 - ramp
            weights[after, a:z] = ramp
    joints = np.einsum("bn,bnc->nc", weights, poses) + rng.normal(0.0, noise_deg, (n, n_ch))
    if drift_deg:
        joints += _slow_sines(np.random.default_rng([seed, 1]), t, drift_deg, (20.0, 40.0), n_ch)
    root = np.zeros((n, 6))
    root[:, 2] = np.cumsum(np.full(n, 0.05))
    root[:, 1] = ROOT_HEIGHT
    values = np.hstack([root, joints])
    motion = cmu_like_motion(values, fps, frame_start=1, source=f"synthetic-seed{seed}")
    cuts = [int(c) for c in bounds[1:-1]]
    win = int(round(window_s * fps))
    windows = [(c - half - win, c + half + win) for c in cuts]
    labels = np.repeat(np.array(sequence), lengths)
    truth = SyntheticTruth(cuts=cuts, windows=windows, behaviors=sequence,
                           names=[f"behaviour {chr(65 + b)}" for b in range(n_beh)],
                           periods=[p * fps for p in periods_s], labels=labels)
    return motion, truth


def make_held_pose_take(*, seed=0, jitter_deg=0.3, sway_deg=0.0):
    """A cyclic behaviour, a held pose (Gaussian jitter only), the cycle again.

    The held clip is the densest part of the take by far, which is what defeats a
    density-peaks reading whose cutoff or centre rule is dominated by it. ``sway_deg``
    adds a slow sway to the held pose (a sine of period 3-6 s and random phase per
    channel, from a generator of its own): someone standing, not a new behaviour.
    """
    motion, truth = make_synthetic_take(seed=seed, sequence=[0, 1, 0])
    v = motion.values.copy()
    a, b = truth.cuts
    v[a:b, 6:] = v[a, 6:] + np.random.default_rng(seed + 1).normal(0.0, jitter_deg, (b - a, 56))
    if sway_deg:
        t = np.arange(b - a) / motion.fps
        v[a:b, 6:] += _slow_sines(np.random.default_rng([seed, 3]), t, sway_deg, (3.0, 6.0), 56)
    truth.names[1] = "held pose"
    truth.periods[1] = None
    return cmu_like_motion(v, motion.fps, motion.frame_start, f"held-pose-seed{seed}"), truth


def make_squat_take(*, fps=30.0, window_s=0.5):
    """A walk-like swing (1 s cycle, 10 s), a fast squat (every joint along one curve, 2 s
    cycle, 8 s), the swing again (8 s): six joints, the true cuts at 10 s and 18 s.

    The squat passes through most of its poses in a frame or two, which splits a
    density-peaks clustering into one-frame letters unless clusters must hold some time.
    """
    t = np.arange(int(round(26 * fps))) / fps
    n_j = 6
    out = np.zeros((t.size, 3 * n_j))
    phase = np.linspace(0, np.pi, n_j)
    swing = 35 * np.sin(2 * np.pi * t[:, None] / 1.037 + phase)
    k = 0.5 - 0.5 * np.cos(2 * np.pi * t / 2.0)
    squat = -80 * k[:, None] * np.linspace(0.5, 1.0, n_j)
    a, b = int(round(10 * fps)), int(round(18 * fps))
    out[:, 0::3] = swing
    out[a:b, 0::3] = squat[a:b]
    out[:, 1::3] = 0.8 * np.sin(2 * np.pi * 1.37 * t)[:, None]  # tremor
    joints = [Joint(f"j{i}", "euler", (3 * i, 3 * i + 1, 3 * i + 2), order="XYZ") for i in range(n_j)]
    names = [f"j{i}.r{ax}" for i in range(n_j) for ax in "xyz"]
    motion = Motion(out, names, joints, fps, 1, "squat", meta={"format": "synthetic"})
    win = int(round(window_s * fps))
    labels = np.zeros(t.size, dtype=int)
    labels[a:b] = 1
    truth = SyntheticTruth(cuts=[a, b], windows=[(a - win, a + win), (b - win, b + win)], behaviors=[0, 1, 0],
                           names=["swing", "squat"], periods=[1.037 * fps, 2.0 * fps], labels=labels)
    return motion, truth


def make_pose_steps_take(*, seed=0, spread_deg=10.0, steps_seconds=4.5, fps=120.0, noise_deg=0.3, window_s=0.5):
    """Two cyclic behaviours (10 s each), a short behaviour that steps between three held
    poses near the second one's mean pose (0.5 s per pose: held, then a smoothstep to the
    next), and the first behaviour again (10 s).

    The short behaviour is shorter than two 3 s clips and each of its poses holds well
    under 3 s, so a reading that needs 3 s clusters or long lone letters loses it.
    ``spread_deg`` is the spread of its poses around the second behaviour's mean pose.
    """
    rng = np.random.default_rng(seed)
    n_ch = 56
    lengths = [int(round(10 * fps)), int(round(10 * fps)), int(round(steps_seconds * fps)), int(round(10 * fps))]
    n = int(sum(lengths))
    t = np.arange(n) / fps
    means, amps, phases = rng.normal(0, 30, (2, n_ch)), rng.normal(0, 10, (2, n_ch)), rng.uniform(0, 2 * np.pi, (2, n_ch))
    periods_s = (1.3, 1.1)
    cyc = [means[b] + amps[b] * np.sin(2 * np.pi * t[:, None] / periods_s[b] + phases[b]) for b in (0, 1)]
    poses = means[1] + rng.normal(0, spread_deg, (3, n_ch))
    step = (t / 0.5) % 3
    k = np.floor(step).astype(int)
    f = np.clip((step - k - 0.5) / 0.5, 0.0, 1.0)
    f = f * f * (3 - 2 * f)
    steps = poses[k] * (1 - f)[:, None] + poses[(k + 1) % 3] * f[:, None]
    bounds = np.concatenate([[0], np.cumsum(lengths)])
    joints = np.empty((n, n_ch))
    for clip, src in enumerate((cyc[0], cyc[1], steps, cyc[0])):
        joints[bounds[clip]:bounds[clip + 1]] = src[bounds[clip]:bounds[clip + 1]]
    joints += rng.normal(0.0, noise_deg, joints.shape)
    values = np.hstack([np.zeros((n, 6)), joints])
    motion = cmu_like_motion(values, fps, frame_start=1, source=f"pose-steps-seed{seed}")
    cuts = [int(c) for c in bounds[1:-1]]
    win = int(round(window_s * fps))
    labels = np.repeat(np.array([0, 1, 2, 0]), lengths)
    truth = SyntheticTruth(cuts=cuts, windows=[(c - win, c + win) for c in cuts], behaviors=[0, 1, 2, 0],
                           names=["behaviour A", "behaviour B", "pose steps"],
                           periods=[periods_s[0] * fps, periods_s[1] * fps, 1.5 * fps], labels=labels)
    return motion, truth


def make_routine_take(*, seed=0, rest_jitter_deg=0.5, window_s=0.5):
    """An exercise routine: sets of three exercises with rests between them,
    ``A, rest, B, rest, A, rest, C`` (6-10 s each), where the rest is held at the pose
    the first exercise ends in (Gaussian jitter only).

    The rest pose is one of exercise A's own poses, so the take's clusters can give the
    rest and A one shared letter, and A's key word then runs through the rests.
    """
    sequence = [0, 1, 2, 1, 0, 1, 3]
    motion, truth = make_synthetic_take(seed=seed, sequence=sequence, clip_seconds=(6.0, 10.0), window_s=window_s)
    v = motion.values.copy()
    rest = v[truth.cuts[0], 6:].copy()
    bounds = [0] + list(truth.cuts) + [motion.n_frames]
    rng = np.random.default_rng([seed, 2])
    for k, beh in enumerate(sequence):
        if beh == 1:
            v[bounds[k]:bounds[k + 1], 6:] = rest + rng.normal(0.0, rest_jitter_deg, (bounds[k + 1] - bounds[k], 56))
    truth.names[1] = "rest"
    truth.periods[1] = None
    return cmu_like_motion(v, motion.fps, motion.frame_start, f"routine-seed{seed}"), truth


def make_turn_take(*, seed=0, turn_degrees=180.0, turn_s=1.5, approach_s=0.75, lead_s=0.5, speed=10.0,
                   sway_deg=6.0, window_s=0.3, fps=120.0):
    """A walk that turns round before it stops, a behaviour done standing, and the walk again,
    starting with a turn (``A, B, A``, 10 s each, the root facing along its travel).

    The first walk's turn (``turn_degrees`` over ``turn_s``) ends ``approach_s`` before its
    poses change to B's: the true cut is the turn's end (the steps after it lead into B). The
    second walk's turn starts ``lead_s`` before its poses do: the true cut is the turn's
    start. So a cut by the poses alone is ``approach_s`` late at the first and ``lead_s`` late
at the second. The root
    travels at ``speed`` units per second (half of it while turning), stands during B, sways
    its heading by ``sway_deg`` at the walk's cycle, and has Y up, like CMU. Windows are the
    true cuts +- ``window_s``.
    """
    motion, base = make_synthetic_take(seed=seed, sequence=[0, 1, 0], clip_seconds=(10.0, 10.0), fps=fps)
    fps = motion.fps
    n = motion.n_frames
    pose_a, pose_b = base.cuts
    turn = int(round(turn_s * fps))
    end1 = pose_a - int(round(approach_s * fps))  # first frame after the first turn
    start2 = pose_b - int(round(lead_s * fps))  # first frame of the second turn
    rate = np.zeros(n)
    rate[end1 - turn:end1] = turn_degrees / turn
    rate[start2:start2 + turn] = turn_degrees / turn
    walking = np.ones(n, dtype=bool)
    walking[pose_a:start2] = False  # B's poses until the second turn: the root stands
    heading = np.cumsum(rate)
    t = np.arange(n) / fps
    sway = sway_deg * np.sin(2 * np.pi * t / (base.periods[0] / fps))
    step = np.where(walking, speed / fps, 0.0) * np.where(rate > 0, 0.5, 1.0)
    h = np.radians(heading)
    v = motion.values.copy()
    v[:, 0] = np.cumsum(step * np.sin(h))
    v[:, 2] = np.cumsum(step * np.cos(h))
    v[:, 1] = ROOT_HEIGHT
    v[:, 3:6] = 0.0
    v[:, 4] = heading + np.where(walking, sway, 0.0)
    cuts = [end1, start2]
    win = int(round(window_s * fps))
    labels = np.zeros(n, dtype=int)
    labels[end1:start2] = 1
    truth = SyntheticTruth(cuts=cuts, windows=[(c - win, c + win) for c in cuts], behaviors=[0, 1, 0],
                           names=["walk", "standing behaviour"], periods=list(base.periods), labels=labels)
    return cmu_like_motion(v, fps, motion.frame_start, f"turn-seed{seed}"), truth


#: bone -> (parent, direction, length in ASF units) of the skeleton written with generated takes: the
#: CMU bones of :data:`CMU_DOFS` (without the dof-less hip joints), CMU-like directions and lengths.
_ACCLAIM_BONES = {
    "lfemur": ("root", (0.34, -0.94, 0.0), 7.96), "ltibia": ("lfemur", (0.34, -0.94, 0.0), 7.98),
    "lfoot": ("ltibia", (0.0, -0.3, 0.95), 2.37), "ltoes": ("lfoot", (0.0, 0.0, 1.0), 1.19),
    "rfemur": ("root", (-0.34, -0.94, 0.0), 7.96), "rtibia": ("rfemur", (-0.34, -0.94, 0.0), 7.98),
    "rfoot": ("rtibia", (0.0, -0.3, 0.95), 2.37), "rtoes": ("rfoot", (0.0, 0.0, 1.0), 1.19),
    "lowerback": ("root", (0.0, 1.0, 0.0), 2.07), "upperback": ("lowerback", (0.0, 1.0, 0.0), 2.07),
    "thorax": ("upperback", (0.0, 1.0, 0.0), 2.07), "lowerneck": ("thorax", (0.0, 1.0, 0.0), 1.75),
    "upperneck": ("lowerneck", (0.0, 1.0, 0.0), 1.75), "head": ("upperneck", (0.0, 1.0, 0.0), 1.75),
    "lclavicle": ("thorax", (0.95, 0.3, 0.0), 3.58), "lhumerus": ("lclavicle", (1.0, 0.0, 0.0), 5.03),
    "lradius": ("lhumerus", (1.0, 0.0, 0.0), 3.45), "lwrist": ("lradius", (1.0, 0.0, 0.0), 1.72),
    "lhand": ("lwrist", (1.0, 0.0, 0.0), 0.71), "lfingers": ("lhand", (1.0, 0.0, 0.0), 0.57),
    "lthumb": ("lwrist", (0.7, 0.0, 0.7), 0.82),
    "rclavicle": ("thorax", (-0.95, 0.3, 0.0), 3.58), "rhumerus": ("rclavicle", (-1.0, 0.0, 0.0), 5.03),
    "rradius": ("rhumerus", (-1.0, 0.0, 0.0), 3.45), "rwrist": ("rradius", (-1.0, 0.0, 0.0), 1.72),
    "rhand": ("rwrist", (-1.0, 0.0, 0.0), 0.71), "rfingers": ("rhand", (-1.0, 0.0, 0.0), 0.57),
    "rthumb": ("rwrist", (-0.7, 0.0, 0.7), 0.82),
}


def acclaim_skeleton_text():
    """The ASF skeleton of generated takes (CMU layout, ``length 0.45``, degrees)."""
    lines = [":version 1.10", ":name bs_segment_synthetic", ":units", "  mass 1.0", "  length 0.45", "  angle deg",
             ":documentation", "  written by bs_segment.synthetic", ":root", "   order TX TY TZ RX RY RZ",
             "   axis XYZ", "   position 0 0 0", "   orientation 0 0 0", ":bonedata"]
    dofs = dict(CMU_DOFS)
    for i, (bone, (_, direction, length)) in enumerate(_ACCLAIM_BONES.items(), start=1):
        lines += ["  begin", f"     id {i}", f"     name {bone}",
                  "     direction " + " ".join(f"{d:g}" for d in direction), f"     length {length:g}",
                  "     axis 0 0 0 XYZ", "    dof " + " ".join("r" + a for a in dofs[bone]), "  end"]
    children = {}
    for bone, (parent, _, _) in _ACCLAIM_BONES.items():
        children.setdefault(parent, []).append(bone)
    lines += [":hierarchy", "  begin"] + [f"    {p} {' '.join(c)}" for p, c in children.items()] + ["  end"]
    return "\n".join(lines) + "\n"


def write_acclaim(motion, amc_path, *, asf_path=None):
    """Write a CMU-layout motion (:func:`cmu_like_motion`) as an AMC file, and the skeleton
    (:func:`acclaim_skeleton_text`) when ``asf_path`` is given. Frames count from ``frame_start``."""
    amc_path = str(amc_path)
    if asf_path is not None:
        with open(asf_path, "w", encoding="utf-8") as fh:
            fh.write(acclaim_skeleton_text())
    cols = []
    for bone, dofs in CMU_DOFS:
        n = 6 if bone == "root" else len(dofs)
        cols.append(bone + " " + " ".join(["{:.4f}"] * n))
    frame = "{}\n" + "\n".join(cols) + "\n"
    with open(amc_path, "w", encoding="utf-8") as fh:
        fh.write(f"#!OML:ASF {os.path.basename(str(asf_path)) if asf_path else 'skeleton.asf'}\n"
                 ":FULLY-SPECIFIED\n:DEGREES\n")
        for i, row in enumerate(motion.values):
            fh.write(frame.format(motion.frame_start + i, *row.tolist()))
    return amc_path


def write_synthetic_library(folder, *, n_takes=6, seconds=30.0, seed=0, fps=120.0, subject="90"):
    """Write ``n_takes`` generated takes as ``<subject>_NN.amc`` beside ``<subject>.asf`` in ``folder``.

    Take ``k`` (seed ``seed + k``) holds 3 behaviours in clips of 8-12 s, as many as fit in
    ``seconds``. Returns ``[(amc path, SyntheticTruth), ...]``.
    """
    os.makedirs(folder, exist_ok=True)
    asf = os.path.join(folder, f"{subject}.asf")
    with open(asf, "w", encoding="utf-8") as fh:
        fh.write(acclaim_skeleton_text())
    out = []
    for k in range(n_takes):
        clips = max(2, int(round(seconds / 10.0)))
        motion, truth = make_synthetic_take(seed=seed + k, n_behaviors=3, sequence=[c % 3 for c in range(clips)],
                                            fps=fps)
        path = os.path.join(folder, f"{subject}_{k + 1:02d}.amc")
        out.append((write_acclaim(motion, path), truth))
    return out


#: Metres per length unit of the generated skeleton (``:units length 0.45``: 1/0.45 inch).
UNIT_M = 0.0254 / 0.45


def synthetic_skeleton():
    """The generated takes' skeleton (:func:`acclaim_skeleton_text`) as an ASF :class:`~.io.asf.Skeleton`."""
    dofs = dict(CMU_DOFS)
    bones = {"root": Bone("root", dofs=("tx", "ty", "tz", "rx", "ry", "rz"))}
    for i, (name, (parent, direction, length)) in enumerate(_ACCLAIM_BONES.items(), start=1):
        d = np.asarray(direction, dtype=np.float64)
        bones[name] = Bone(name, id=i, direction=d / np.linalg.norm(d), length=length,
                           dofs=tuple("r" + a for a in dofs[name]), parent=parent)
    for name, bone in bones.items():
        if bone.parent is not None:
            bones[bone.parent].children.append(name)
    return Skeleton(name="bs_segment_synthetic", units={"mass": 1.0, "length": 0.45}, angle_unit="deg",
                    root_order=("TX", "TY", "TZ", "RX", "RY", "RZ"), root_axis_order="XYZ",
                    root_position=np.zeros(3), root_orientation=np.zeros(3), bones=bones)


#: What :func:`make_move_take` can generate.
MOVES = ("stand", "walk", "run", "jump", "turn", "sit_down", "stand_up", "sit", "crouch", "bend", "lie", "arms", "legs",
         "glide")


def _column(bone, axis):
    """Column of ``bone``'s rotation about ``axis`` in :func:`cmu_like_motion` values."""
    col = 6
    for name, dofs in CMU_DOFS[1:]:
        if name == bone:
            return col + dofs.index(axis)
        col += len(dofs)
    raise KeyError(bone)


def _with_skeleton(motion):
    """``motion`` with the generated skeleton in its meta (``meta["asf"]``, as the AMC reader keeps
    it): its feet, hands and head can be found."""
    motion.meta["asf"] = synthetic_skeleton()
    return motion


def _flat_feet(joints):
    """``joints`` with each ankle turned against its hip and knee: the soles stay level."""
    out = joints.copy()
    for side in "lr":
        out[:, _column(side + "foot", "x") - 6] = -(out[:, _column(side + "femur", "x") - 6]
                                                    + out[:, _column(side + "tibia", "x") - 6])
    return out


def _gait(t, speed_m_s, cycle_s, knee_deg, duty):
    """Joint angles of a gait (``cycle_s`` per stride, a stance of ``duty`` of it), its flight,
    and which foot is down (0 left, 1 right) in each frame."""
    v = np.zeros((t.size, 56))
    leg_m = (7.96 + 7.98) * 0.94 * UNIT_M
    w = 2 * np.pi / cycle_s
    amp = np.degrees(speed_m_s / (leg_m * w))  # the stance foot stays put: leg * hip rate = speed
    phase = {"l": w * t, "r": w * t + np.pi}
    for side, ph in phase.items():
        v[:, _column(side + "femur", "x") - 6] = amp * np.sin(ph)  # rx < 0 swings the leg forward
        v[:, _column(side + "tibia", "x") - 6] = knee_deg * (1 - np.cos(ph)) / 2
        v[:, _column(side + "humerus", "x") - 6] = -amp * np.sin(ph)  # the arms swing against the legs
    wrapped = {k: np.angle(np.exp(1j * p)) for k, p in phase.items()}
    flight = np.all([np.abs(p) > np.pi * duty for p in wrapped.values()], axis=0)
    down = (np.cos(phase["r"]) > 0).astype(int)  # 0: the left foot is down (its hip opening), 1: the right
    return v, flight, down


def make_move_take(move, *, seconds=6.0, fps=120.0, seed=0, noise_deg=0.3):
    """A take of one known motion (:data:`MOVES`) on the generated skeleton, Y up, feet on the floor.

    ``walk``: 1.4 m/s, 1.1 s strides, a foot always down; ``run``: 3.5 m/s, 0.7 s strides, a
    stance of 0.35 of each foot's stride, so both feet are off the floor between steps; ``jump``:
    in place, every 1.2 s a 0.4 s dip and a 0.4 s flight of both feet (the pelvis rising 0.2 m);
    ``sit_down``: standing ``seconds / 3``, sitting down over 1.5 s (hips and knees to 90 degrees,
    the feet where they stand), seated for the rest; ``sit``: seated throughout; ``arms``: standing,
    both arms waving up and down at 1 Hz; ``stand``: still; ``stand_up``: ``sit_down`` played
    backwards; ``turn``: standing, turning on the spot at 60 degrees per second;
    ``crouch``: hips and knees bent deep, the trunk leaning over the feet, held; ``bend``: standing, the
    trunk bent 70 degrees forward within the first second; ``lie``: the body flat on its back;
    ``legs``: standing on the left foot, the right leg kicking forward every 1.5 s; ``glide``: the
    still pose carried at 1.4 m/s (no step: fits no kind). The skeleton is in ``meta["asf"]``.
    Returns ``(Motion, cuts)``: the true cuts (``sit_down``, ``stand_up``: where the descent or
    the rise starts and ends; else none).
    """
    if move not in MOVES:
        raise ValueError(f"move must be one of {', '.join(MOVES)}, got {move!r}")
    if move == "stand_up":
        motion, (a, b) = make_move_take("sit_down", seconds=seconds, fps=fps, seed=seed, noise_deg=noise_deg)
        motion.values = motion.values[::-1].copy()
        motion.source = f"stand_up-seed{seed}"
        return motion, [motion.n_frames - b, motion.n_frames - a]
    rng = np.random.default_rng(seed)
    n = int(round(seconds * fps))
    ramp = np.clip(np.arange(n) / fps, 0.0, 1.0)
    ramp = ramp * ramp * (3 - 2 * ramp)
    root_rot = np.zeros((n, 3))
    t = np.arange(n) / fps
    joints, flight_m, cuts, down = np.zeros((n, 56)), np.zeros(n), [], None
    if move in ("walk", "run"):
        speed, cycle, knee, duty = (1.4, 1.1, 60.0, 0.6) if move == "walk" else (3.5, 0.7, 90.0, 0.35)
        aim = speed
        for _ in range(3):  # the stride that carries the body at the speed asked
            joints, flying, down = _gait(t, aim, cycle, knee, duty)
            joints = _flat_feet(joints)
            trial = _with_skeleton(cmu_like_motion(np.hstack([np.zeros((n, 6)), joints]), fps))
            aim *= speed / (_stand_on_floor(trial, np.where(flying, 0.02 / UNIT_M, 0.0), down=down) * UNIT_M)
        flight_m = np.where(flying, 0.02, 0.0)
    elif move == "jump":
        ph = t % 1.2
        dip = np.where(ph < 0.4, np.sin(np.pi * ph / 0.4), 0.0) + np.where(ph >= 0.8, np.sin(np.pi * (ph - 0.8) / 0.4), 0)
        for side in "lr":
            joints[:, _column(side + "femur", "x") - 6] = -40 * dip
            joints[:, _column(side + "tibia", "x") - 6] = 70 * dip
        tau = ph - 0.4
        flight_m = np.where((tau >= 0) & (tau < 0.4), 9.81 / 2 * tau * (0.4 - tau), 0.0)
    elif move in ("sit_down", "sit"):
        a, b = (int(round(seconds / 3 * fps)), int(round((seconds / 3 + 1.5) * fps))) if move == "sit_down" else (0, 0)
        x = np.clip((np.arange(n) - a) / max(b - a, 1), 0.0, 1.0)
        k = x * x * (3 - 2 * x)
        for side in "lr":
            joints[:, _column(side + "femur", "x") - 6] = -90 * k
            joints[:, _column(side + "tibia", "x") - 6] = 90 * k
        cuts = [a, b] if move == "sit_down" else []
    elif move == "turn":
        root_rot[:, 1] = 60.0 * t
    elif move == "crouch":
        for side in "lr":
            joints[:, _column(side + "femur", "x") - 6] = -100
            joints[:, _column(side + "tibia", "x") - 6] = 110
        for bone, deg in (("lowerback", 30), ("upperback", 25), ("thorax", 15)):
            joints[:, _column(bone, "x") - 6] = deg
    elif move == "bend":
        for bone, deg in (("lowerback", 30), ("upperback", 25), ("thorax", 15)):
            joints[:, _column(bone, "x") - 6] = deg * ramp
    elif move == "lie":
        root_rot[:, 0] = -90.0
    elif move == "legs":
        joints[:, _column("rfemur", "x") - 6] = -70 * np.maximum(0.0, np.sin(2 * np.pi * t / 1.5)) ** 2
    elif move == "arms":
        for side, sign in (("l", 1), ("r", -1)):
            joints[:, _column(side + "humerus", "z") - 6] = sign * 60 * np.sin(2 * np.pi * t)
            joints[:, _column(side + "radius", "x") - 6] = 30 + 30 * np.sin(2 * np.pi * t)
    joints = _flat_feet(joints) + rng.normal(0.0, noise_deg, joints.shape)
    values = np.hstack([np.zeros((n, 3)), root_rot, joints])
    motion = _with_skeleton(cmu_like_motion(values, fps, frame_start=1, source=f"{move}-seed{seed}"))
    _stand_on_floor(motion, flight_m / UNIT_M, glide=1.4 / UNIT_M if move == "glide" else None, down=down,
                    lying=move == "lie")
    return motion, cuts


def _stand_on_floor(motion, lift, glide=None, down=None, lying=False):
    """Root height so that the lowest foot touches the floor (y = 0) plus ``lift`` (file units);
    along +z the root moves so that the foot down stays where it is (at the mean pace in the
    air), or at ``glide`` units per second, feet and all. ``down``: which foot (0 left, 1 right)
    is down in each frame, by default the lower; ``lying``: the lowest of all the bones touches
    the floor, the root stays where it is. Returns the mean speed (units/s)."""
    from .kinematics import joint_positions

    pos = joint_positions(motion.meta["asf"], motion, scale=1.0)
    names = (("lfoot", "ltoes", "ltibia"), ("rfoot", "rtoes", "rtibia"))
    low = np.stack([np.min([pos[b][:, 1] for b in foot], axis=0) for foot in names], axis=1)
    ahead = np.stack([np.mean([pos[b][:, 2] for b in foot], axis=0) for foot in names], axis=1)
    v = motion.values
    if lying:
        v[:, 1] = -np.min([p[:, 1] for p in pos.values()], axis=0)
        return 0.0
    down = np.argmin(low, axis=1) if down is None else np.asarray(down)
    v[:, 1] = -low[np.arange(motion.n_frames), down] + lift
    if glide is not None:
        v[:, 2] = np.arange(motion.n_frames) * glide / motion.fps
        return glide
    step = -np.diff(ahead[np.arange(motion.n_frames), down])
    same = down[1:] == down[:-1]
    step = np.where(same & (lift[1:] == 0), step, np.nan)
    pace = np.nanmean(step) if np.any(np.isfinite(step)) else 0.0
    v[:, 2] = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(step), step, pace))])
    return float(v[-1, 2] - v[0, 2]) * motion.fps / max(motion.n_frames - 1, 1)


def make_moves_take(parts, *, fps=120.0):
    """Takes of :func:`make_move_take` one after the other, ``parts`` ``[(move, seconds), ...]``
    (seeds 0, 1, ...), the root going on from where it was. Returns ``(Motion, cuts)``: the
    first frame of every part but the first."""
    motions = [make_move_take(move, seconds=s, seed=k, fps=fps)[0] for k, (move, s) in enumerate(parts)]
    cuts = [int(c) for c in np.cumsum([m.n_frames for m in motions])[:-1]]
    values = [motions[0].values]
    for m in motions[1:]:
        v = m.values.copy()
        v[:, [0, 2]] += values[-1][-1, [0, 2]] - v[0, [0, 2]]
        values.append(v)
    out = motions[0]
    out.values = np.vstack(values)
    out.source = "+".join(move for move, _ in parts)
    return out, cuts


def many_joints_take(n_joints, seed=0, clip_seconds=(4.0, 4.0)):
    """A generated 3-behaviour take (30 fps) whose root carries ``n_joints`` noisy copies of its
    joints (every width the CMU layout has): a rig of thousands of bones, for the cost in joints."""
    motion, _truth = make_synthetic_take(seed=seed, sequence=[0, 1, 2], fps=30.0, clip_seconds=clip_seconds)
    rng = np.random.default_rng(seed)
    src = [j for j in motion.joints if j.kind == "euler" and not j.is_root]
    cols, joints = [motion.values[:, :6]], [j for j in motion.joints if j.is_root]
    channels, at = list(motion.channels[:6]), 6
    for k in range(n_joints):
        j = src[k % len(src)]
        block = motion.values[:, list(j.channels)] + rng.normal(0, 0.5, (motion.n_frames, len(j.channels)))
        cols.append(block)
        joints.append(Joint(f"j{k}", "euler", tuple(range(at, at + block.shape[1])), order=j.order))
        channels += [f"j{k}.r{a.lower()}" for a in j.order]
        at += block.shape[1]
    return Motion(values=np.hstack(cols), channels=channels, joints=joints, fps=30.0, frame_start=1,
                  source=f"{n_joints} joints")
