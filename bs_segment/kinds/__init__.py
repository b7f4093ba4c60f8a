"""What the body does in each behaviour: a kind out of :data:`KINDS`, or none, from physical
measures of its clips in the skeleton's own size (numpy only).

Every length is in legs ``L``: the rest height every reader sets (``Motion.meta["rest_height"]``,
the root over the lowest rest-pose joint). The pelvis is the root; the feet, hands, head and
chest come from forward kinematics of the skeleton the reader kept (``body.py``). The floor is
the level the feet stand at when still (the median height of a still foot's lowest point;
without a skeleton, the pelvis's 90th percentile height less ``L``: the body stands up at some
time). A foot is *in contact* when its lowest point is within an ankle height of the floor and
it moves less than ``L`` per second; the body is *in the air* when no foot is in contact and the
pelvis is up (at :data:`LOW_HEIGHT` or more: a seat does not carry it). The *rise* of a clip is
how much the middle of the trunk (half-way from pelvis to head, near the centre of mass) ends
higher than it starts.

The kinds, tried in this order (the first that fits names the clip):

``none``
    no up, rest height or root translation; or the pelvis higher than :data:`FLOAT_HEIGHT` of
    standing, not in the air (no standing body is that tall).
``jump``
    flights that took off from both feet (both were down together since the flight before: a
    run never has both feet down) with the pelvis rising as a thrown body does (at least half of
    ``g T^2 / 8`` for a flight of ``T``): most of the flights.
``run``
    travelling (below), with :data:`RUN_FLIGHTS` flights or more, and in at least a quarter of
    its steps (:data:`RUN_STEP_SHARE`; a walk never leaves the floor, one foot is always down), or at a Froude number ``Fr = v^2 / (g L)`` past the walk-run
    transition :data:`FR_RUN` = 0.5 (Alexander 1989).
``walk``
    travelling: the root faster than a walk's slowest speed (:data:`FR_WALK`), or steps that
    carry it a foot length (:data:`FOOT_SHARE`) each or more; and a foot lifts off (the root
    travelling with no foot lifting off is carried or leaning: not a walk, and when nothing
    below fits either, no kind).
``sit_down`` / ``stand_up``
    the trunk's middle ends :data:`DROP` of ``L`` lower, the pelvis carrying at least half of the
    fall (a seat takes it) / the trunk's middle or the head ends :data:`DROP` higher, upright
    (leaning less than :data:`BEND_LEAN` at the end: up from a seat or a bend).
``lie``
    the trunk (pelvis to head) leans more than :data:`LIE_LEAN` degrees from up with the
    pelvis down at :data:`FLOOR_HEIGHT`.
``sit`` / ``crouch``
    the pelvis below :data:`LOW_HEIGHT` of standing and holding (not moving by ``DROP /
    MARGIN``, else no kind: a sit-down as much as a sit): ``sit`` where the trunk is not over the
    feet (farther than a foot length :data:`FOOT_SHARE` from them: it is carried by a seat) or
    the pelvis is down at :data:`FLOOR_HEIGHT`; ``crouch`` where it balances over the feet.
``bend``
    the pelvis up, the trunk leaning more than :data:`BEND_LEAN` degrees, or the head going
    down by ``DROP`` into such a lean.
``turn``
    in place, turning through at least :data:`TURN_DEGREES` at :data:`TURN_RATE` or more.
``arms`` / ``legs``
    in place, a hand moving about the chest / a foot moving faster than :data:`ACTIVE_SPEED`,
    the arms / legs more by :data:`MARGIN` (else no kind).
``stand``
    in place, upright, nothing of the above.

In place, a clip rising or falling by ``DROP / MARGIN`` or more (nearly a sit-down or
stand-up), or travelling without a step, has no kind; so has one without a skeleton (no limbs:
standing still and a gesture look the same).

Constants and where they come from:

* ``g = 9.81 m/s^2``; the Froude number ``Fr = v^2 / (g L)`` compares gaits of legs of any
  length (dynamic similarity); humans change from walking to running near ``Fr = 0.5``
  (R. McN. Alexander, "Optimization and gaits in the locomotion of vertebrates", Physiological
  Reviews 69(4), 1989).
* The slowest walk: 0.4 m/s, below which walking is only "household ambulation" (S. Fritz and
  M. Lusardi, "Walking speed: the sixth vital sign", J. Geriatric Physical Therapy 32(2), 2009);
  for a 0.9 m leg ``Fr = 0.018``: :data:`FR_WALK`.
* Body proportions from D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed.
  2009, Table 4.1 (fractions of the stature H): hip 0.530 H, ankle 0.039 H, foot length 0.152 H.
  So an ankle height is 0.074 L (:data:`body.ANKLE_SHARE`), a foot 0.29 L (:data:`FOOT_SHARE`), a
  body height 1.89 L (speeds in body heights per second where the file's unit is unknown); a file
  without a unit is taken for a human of leg ``0.9 m`` (:data:`ASSUMED_LEG_M`; 0.530 of 1.70 m) to
  reach ``Fr``.
* Balance: a body that stands, crouches or bends keeps its centre of mass over its base of
  support, the feet; a trunk farther than a foot length from them is carried by something
  else (a seat, the floor).
* A chair seat is about half a leg high (seat heights 0.40-0.50 m, ISO 5970 / EN 1729 for
  adults), so sitting lowers the pelvis by about half a leg: a clip whose pelvis goes down or up
  by half that, :data:`DROP` = 0.25 L, sits down or stands up. The pelvis below 0.8 L needs
  the knees bent by about 75 degrees (a two-segment leg: ``h = L cos(theta / 2)``), past the
  deepest knee bend of walking (about 60 degrees in swing, J. Perry, *Gait Analysis*, 1992):
  :data:`LOW_HEIGHT`. On the floor the pelvis is within a thigh (half a leg, Winter: thigh
  0.245 H) of it: :data:`FLOOR_HEIGHT` is a third of a leg.
* A walk has no flight (one foot is always down) and a double support in every step; a run
  has a flight in every step and never a double support; a jump leaves from a double support
  (Alexander 1989; T. F. Novacheck, "The biomechanics of running", Gait and Posture 7, 1998).
  Two flights (:data:`RUN_FLIGHTS`, of two samples or more each) while travelling, and after
  at least a quarter of the lift-offs (a run's flights are short and the sampled feet miss some;
  a definition), are a run, not a stumble. A body in the air for ``T`` seconds rises ``g T^2 / 8``.
* Speeds are read over a second (:data:`WINDOW_SECONDS`, a gait cycle), limb and foot speeds
  over a tenth (:data:`RATE_SECONDS`: human movement lies below about 6 Hz, Winter 2009, ch. 3).
* Definitions, not measurements: the pelvis is *floating* past 1.15 L (a standing leg is at
  most ``L`` long; 0.15 L for tiptoe and the skeleton's rest pose); a trunk *bends* past 45
  degrees (half-way to horizontal) and *lies* past 60 degrees; a limb is *active* when its end
  moves by more than a quarter of a leg per second; a *turn* goes through a quarter turn (90
  degrees) at 30 degrees per second or more; two readings *fit about equally* within a factor
  :data:`MARGIN` = 1.25 of each other or of a threshold, and then the clip has no kind.

None of these numbers was fitted on labelled takes; the rules were written while looking at
where the CMU and Human3.6M clips went wrong (``bench/naming.py``), so its figures are not
those of unseen data.

A behaviour's kind is the kind of most of its clips' frames (more than half), or none.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .body import ANKLE_SHARE, body_signals

__all__ = ["KINDS", "kind_title", "behavior_titles", "measures_text", "clip_measures", "clip_kind", "with_kinds", "kind_reader", "body_signals"]

#: The vocabulary of kinds.
KINDS = ("stand", "walk", "run", "jump", "turn", "sit", "sit_down", "stand_up", "crouch", "bend", "lie", "arms",
         "legs")

G = 9.81
FR_RUN = 0.5
FR_WALK = 0.4 ** 2 / (G * 0.9)
ASSUMED_LEG_M = 0.9
HEIGHT_OF_LEG = 1.0 / 0.530
FOOT_SHARE = 0.152 / 0.530
DROP = 0.25
LOW_HEIGHT = 0.8
FLOOR_HEIGHT = 1.0 / 3.0
FLOAT_HEIGHT = 1.15
LIE_LEAN = 60.0
BEND_LEAN = 45.0
TURN_DEGREES = 90.0
TURN_RATE = 30.0
ACTIVE_SPEED = 0.25
RUN_FLIGHTS = 2
RUN_STEP_SHARE = 0.25
CONTACT_SPEED = 1.0
MARGIN = 1.25
#: Limb and foot speeds are read over this long: human movement lies below about 6 Hz (Winter
#: 2009, ch. 3), so differences over a tenth of a second keep it and average the sensors' noise.
RATE_SECONDS = 0.1
#: A clip's start and end heights are the means over this long.
EDGE_SECONDS = 0.2
#: Speeds and turn rates are read over this long (a gait cycle: a step's sway averages out).
WINDOW_SECONDS = 1.0


def kind_title(kind):
    """``"sit_down"`` -> ``"Sit Down"``."""
    return " ".join(w.capitalize() for w in str(kind).split("_"))


def measures_text(measures):
    """A behaviour's or clip's measures in a few words (``"1.3 m/s, cycle 1.1 s"``), or ``""``."""
    if not measures:
        return ""
    parts = []
    if measures.get("speed") is not None:
        parts.append(f"{measures['speed']:.2g} {measures.get('speed_unit', '')}".strip())
    if measures.get("cycle_s"):
        parts.append(f"cycle {measures['cycle_s']:.2g} s")
    if measures.get("turn_rate_deg_s") is not None and measures["turn_rate_deg_s"] >= TURN_RATE:
        parts.append(f"turning {measures['turn_rate_deg_s']:.0f} deg/s")
    if measures.get("pelvis_height") is not None and measures["pelvis_height"] < LOW_HEIGHT:
        parts.append(f"pelvis at {measures['pelvis_height']:.0%} of standing")
    if (measures.get("flight_share") or 0) >= 0.05:
        parts.append(f"{measures['flight_share']:.0%} in the air")
    if measures.get("limbs"):
        parts.append(" and ".join(measures["limbs"]))
    return ", ".join(parts)


def behavior_titles(kinds):
    """Display names of behaviours of ``kinds`` (one per behaviour id, None for no kind):
    ``"Walk"``, ``"Walk 2"`` for the second walking behaviour, ``"Behaviour N"`` unnamed."""
    seen, out = {}, []
    for i, k in enumerate(kinds):
        if k is None:
            out.append(f"Behaviour {i + 1}")
            continue
        seen[k] = seen.get(k, 0) + 1
        out.append(kind_title(k) + ("" if seen[k] == 1 else f" {seen[k]}"))
    return out


class _Take:
    """A take's body signals and what is measured once for all its clips."""

    def __init__(self, body):
        self.body = b = body
        L = b.leg
        self.leg_m = b.metres * L if b.metres else ASSUMED_LEG_M
        self.h_root = b.height(b.root)
        self.flat = b.root - np.outer(self.h_root, b.up)
        if b.feet:
            low = np.stack([b.height(f).min(axis=1) for f in b.feet], axis=1)  # (n, legs)
            centre = np.stack([f.mean(axis=1) for f in b.feet], axis=1)
            vel = _rate(centre, b.fps)
            vel -= np.einsum("nlk,k->nl", vel, b.up)[..., None] * b.up
            still = np.linalg.norm(vel, axis=2) < CONTACT_SPEED * L
            # a still foot carries weight: the floor is where the feet are when still
            self.floor = float(np.median(low[still])) if still.any() else float(np.percentile(low, 1))
            self.contact = (low - self.floor < ANKLE_SHARE * L) & still
            self.feet_at = centre.mean(axis=1)
        else:
            self.floor = float(np.percentile(self.h_root, 90)) - L
            self.contact = None
        self.pelvis = (self.h_root - self.floor) / L
        # in the air: no foot down, and not carried by a seat (the pelvis is up)
        self.airborne = None if self.contact is None else ~self.contact.any(axis=1) & (self.pelvis >= LOW_HEIGHT)
        # an arm's own motion is its hand's about the chest; a leg's, its foot's over the floor
        chest = b.chest if b.chest is not None else b.root
        self.rel = {k: np.linalg.norm(_rate(p - chest if k.endswith("arm") else p, b.fps), axis=-1) / L
                    for k, p in b.limbs.items()}
        self.head = (b.height(b.head) - self.floor) / L if b.head is not None else None


def _rate(x, fps):
    """Rate of change of ``x`` (n, ...) per second over :data:`RATE_SECONDS` (centred, ends one-sided)."""
    h = max(1, int(round(RATE_SECONDS * fps / 2)))
    if x.shape[0] <= 2 * h:
        return np.gradient(x, axis=0) * fps
    out = np.empty_like(x)
    out[h:-h] = (x[2 * h:] - x[:-2 * h]) / (2 * h)
    out[:h] = (x[h:2 * h] - x[:h]) / h
    out[-h:] = (x[-h:] - x[-2 * h:-h]) / h
    return out * fps


def _windowed(x, a, z, half):
    """``(x[hi] - x[lo], hi - lo)`` for every sample of ``a..z-1`` over a window clipped to the clip."""
    i = np.arange(a, z)
    lo, hi = np.maximum(a, i - half), np.minimum(z - 1, i + half)
    return x[hi] - x[lo], np.maximum(hi - lo, 1)


def clip_measures(take, start, end, cycle_seconds=None):
    """Measures of source rows ``start..end`` (inclusive) of a take (``_Take``): a dict."""
    b = take.body
    L, fps = b.leg, b.fps
    size = take.pelvis.size
    a = min(start // b.step, size - 1)
    z = min(max(a + 2, min(end // b.step + 1, size)), size)   # two samples at least, inside the take
    a = max(0, min(a, z - 2))
    half = max(1, int(round(WINDOW_SECONDS * fps / 2)))
    d, dt = _windowed(take.flat, a, z, half)
    v = float(np.median(np.linalg.norm(d, axis=1) / (dt / fps))) / L  # legs per second
    m = {"speed_legs": v, "froude": v * v * take.leg_m / G, "distance": float(np.linalg.norm(take.flat[z - 1] - take.flat[a])) / L}
    if b.heading is not None:
        dh, dth = _windowed(b.heading, a, z, half)
        m["turn_rate"] = float(np.degrees(np.median(np.abs(dh) / (dth / fps))))
        m["turn"] = float(np.degrees(abs(b.heading[z - 1] - b.heading[a])))
    else:
        m["turn_rate"], m["turn"] = None, None
    p = take.pelvis[a:z]
    m["pelvis"] = float(np.median(p))
    m["pelvis_change"] = _change(p, fps)
    if take.head is not None:
        m["head_change"] = _change(take.head[a:z], fps)
        m["rise"] = _change((take.head[a:z] + p) / 2, fps)  # the trunk's middle: near the centre of mass
    else:
        m["head_change"] = m["rise"] = m["pelvis_change"]
    if b.head is not None:
        trunk = b.head[a:z] - b.root[a:z]
        cos = (trunk @ b.up) / np.maximum(np.linalg.norm(trunk, axis=1), 1e-12)
        lean = np.degrees(np.arccos(np.clip(cos, -1, 1)))
        m["lean"] = float(np.median(lean))
        m["end_lean"] = float(lean[-_edge(lean.size, fps):].mean())
    else:
        m["lean"] = m["end_lean"] = None
    if take.contact is not None:
        c = take.contact[a:z]
        flight = take.airborne[a:z]
        m["flight_share"] = float(flight.mean())
        m["lift_offs"] = int(((c[:-1] & ~c[1:]).sum()))
        m["contact_share"] = float(c.any(axis=1).mean())
        m.update(_flights(take, a, z, flight))
        centre = (b.root[a:z] + (b.head[a:z] if b.head is not None else b.root[a:z])) / 2 - take.feet_at[a:z]
        centre -= np.outer(centre @ b.up, b.up)
        m["over_feet"] = float(np.median(np.linalg.norm(centre, axis=1))) / L
    else:
        m.update(flight_share=None, lift_offs=None, contact_share=None, flights=0, two_footed=0, over_feet=None)
    m["activity"] = {k: float(r[a:z].mean()) for k, r in take.rel.items()}
    m["cycle_s"] = cycle_seconds
    m["seconds"] = (z - a) / fps
    return m


def _change(x, fps):
    """How much ``x`` ends higher than it starts: the means of its first and last
    :data:`EDGE_SECONDS` (a third of the clip at most)."""
    k = _edge(x.size, fps)
    return float(x[-k:].mean() - x[:k].mean())


def _edge(n, fps):
    return max(1, min(int(round(EDGE_SECONDS * fps)), n // 3))


def _flights(take, a, z, flight):
    """How many flights of ``a..z-1`` (two samples at least) and how many took off two-footed
    with the pelvis rising: both feet down together since the flight before (a run never has
    both feet down, a jump takes off from both)."""
    c = take.contact
    n, two, since = 0, 0, a
    f = np.concatenate([flight, [False]])
    i = 0
    while i < z - a:
        if not f[i]:
            i += 1
            continue
        j = i
        while f[j + 1]:
            j += 1
        if j > i:
            n += 1
            s = a + i
            both = c[since:s].all(axis=1).any() if s > since else False
            # ballistic: a body in the air for T rises g T^2 / 8 (the pelvis at least half of that)
            t_air = (j - i + 1) / take.body.fps
            rise = (take.pelvis[s:a + j + 1].max() - take.pelvis[max(s - 1, 0)]) * take.leg_m
            two += bool(both and rise >= 0.5 * G * t_air ** 2 / 8)
            since = a + j + 1
        i = j + 1
    return {"flights": n, "two_footed": two}


def clip_kind(m):
    """The kind of a clip of measures ``m`` (:func:`clip_measures`), or None."""
    feet = m["flight_share"] is not None
    flying = feet and m["flights"] > 0
    if m["pelvis"] > FLOAT_HEIGHT and not flying:
        return None
    if flying and m["two_footed"] * 2 > m["flights"]:
        return "jump"
    travel = m["froude"] >= FR_WALK
    if feet and not travel and m["lift_offs"] >= 2:  # steps shorter than a foot shuffle in place
        travel = m["distance"] / m["lift_offs"] >= FOOT_SHARE
    # the root travels but no foot lifts off: carried or leaning, not walking
    glide = travel and feet and m["lift_offs"] == 0
    if travel and not glide:
        flights = feet and m["flights"] >= max(RUN_FLIGHTS, RUN_STEP_SHARE * m["lift_offs"])
        return "run" if m["froude"] >= FR_RUN or flights else "walk"
    lean, end_lean = m["lean"], m["end_lean"]
    upright = end_lean is None or end_lean < BEND_LEAN
    if m["rise"] <= -DROP and m["pelvis_change"] <= -DROP / 2:  # the pelvis carries the fall: a seat
        return "sit_down"
    if max(m["rise"], m["head_change"]) >= DROP and upright:
        return "stand_up"
    if lean is not None and lean > LIE_LEAN and m["pelvis"] < FLOOR_HEIGHT:
        return "lie"
    if m["pelvis"] < LOW_HEIGHT:
        if max(abs(m["rise"]), abs(m["pelvis_change"])) * MARGIN >= DROP:
            return None  # low, but on its way down or up: a sit-down or stand-up as much as a sit
        if m["pelvis"] < FLOOR_HEIGHT or (m["over_feet"] is not None and m["over_feet"] > FOOT_SHARE):
            return "sit"
        return "crouch" if m["over_feet"] is not None else None
    if lean is not None and (lean > BEND_LEAN or m["head_change"] <= -DROP and not upright):
        return "bend"
    if glide or max(abs(m["rise"]), abs(m["head_change"])) * MARGIN >= DROP:
        return None  # in place, but gliding or nearly a sit-down / stand-up: ambiguous
    if m["turn"] is not None and m["turn"] >= TURN_DEGREES and m["turn_rate"] >= TURN_RATE:
        return "turn"
    act = m["activity"]
    if not act:
        return None  # no limbs seen: standing still and a gesture look the same
    arms = max([v for k, v in act.items() if k.endswith("arm")], default=0.0)
    legs = max([v for k, v in act.items() if k.endswith("leg")], default=0.0)
    if max(arms, legs) >= ACTIVE_SPEED:
        if arms >= MARGIN * legs:
            return "arms"
        if legs >= MARGIN * arms:
            return "legs"
        return None
    return "stand"


def _public(m, body):
    """The measures a report shows (rounded): speed in m/s or body heights per second."""
    v = m["speed_legs"]
    if body.metres:
        speed, unit = v * body.leg * body.metres, "m/s"
    else:
        speed, unit = v / HEIGHT_OF_LEG, "body heights/s"
    act = m["activity"]
    top = max(act.values(), default=0.0)
    limbs = [k for k, x in sorted(act.items(), key=lambda kv: -kv[1]) if top >= ACTIVE_SPEED and x >= top / MARGIN]

    def r(x, nd=3):
        return None if x is None else round(float(x), nd)

    return {"speed": r(speed), "speed_unit": unit,
            "froude": r(m["froude"]), "turn_rate_deg_s": r(m["turn_rate"], 1), "pelvis_height": r(m["pelvis"]),
            "lean_deg": r(m["lean"], 1), "flight_share": r(m["flight_share"]),
            "cycle_s": r(m["cycle_s"]), "limbs": limbs}


def _merge(parts):
    """Measures of a behaviour: its clips' ``(weight, measures)`` averaged by weight (limbs by rank)."""
    w = np.array([p[0] for p in parts], float)
    out = {}
    for key in parts[0][1]:
        vals = [p[1][key] for p in parts]
        if key == "limbs":
            score = {}
            for (wt, _), ls in zip(parts, vals):
                for rank, name in enumerate(ls):
                    score[name] = score.get(name, 0.0) + wt / (rank + 1)
            out[key] = sorted(score, key=lambda k: -score[k])[:2]
        elif key == "speed_unit":
            out[key] = vals[0]
        else:
            ok = [(wt, x) for wt, x in zip(w, vals) if x is not None]
            out[key] = round(float(sum(a * x for a, x in ok) / sum(a for a, _ in ok)), 3) if ok else None
    return out


def with_kinds(motion, segments, behaviors, *, fps=None):
    """``segments`` and ``behaviors`` with their ``kind`` and ``measures`` (a behaviour's kind:
    that of more than half its clips' frames; its measures: its clips' averaged by length)."""
    return kind_reader(motion, fps=fps)(segments, behaviors)


def kind_reader(motion, *, fps=None):
    """:func:`with_kinds` for many segmentations of one take (a path of counts): a function
    ``(segments, behaviors) -> (segments, behaviors)``; the body is read once and each clip
    measured once."""
    body = body_signals(motion)
    rate = fps or motion.fps
    if body is None:
        return lambda segments, behaviors: (segments, behaviors)
    take = _Take(body)
    known = {}

    def read(segments, behaviors):
        segs = []
        for s in segments:
            cyc = None if s.cycle_frames is None else s.cycle_frames / rate
            key = (s.start, s.end, cyc)
            if key not in known:
                m = clip_measures(take, s.start, s.end, cyc)
                known[key] = (clip_kind(m), _public(m, body))
            kind, measures = known[key]
            segs.append(replace(s, kind=kind, measures=dict(measures)))
        behs = []
        for beh in behaviors:
            clips = [segs[k] for k in beh.clips]
            frames = {}
            for c in clips:
                frames[c.kind] = frames.get(c.kind, 0) + c.length
            kind = max(frames, key=frames.get)
            kind = kind if frames[kind] * 2 > sum(frames.values()) else None
            measures = _merge([(c.length, c.measures) for c in clips])
            if beh.cycle_frames is not None:
                measures["cycle_s"] = round(beh.cycle_frames / rate, 3)
            behs.append(replace(beh, kind=kind, measures=measures))
        return segs, behs

    return read
