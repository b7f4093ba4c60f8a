"""The whole pipeline on generated takes with known cuts, behaviours and cycles."""

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.evaluate import adjusted_rand_index, precision_recall
from bs_segment.presets import PRESETS, resolve_params


@pytest.mark.parametrize("preset", ["paper", "default"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_synthetic_takes_are_cut_at_the_true_cuts(seed, preset):
    motion, truth = bs.make_synthetic_take(seed=seed)
    r = bs.segment(motion, preset=preset)
    pr = precision_recall(r.cuts, truth.windows)
    assert pr.recall == 1.0 and pr.precision == 1.0, (r.cuts, truth.cuts)


def test_returning_behaviour_gets_the_same_id_and_cycles_match():
    motion, truth = bs.make_synthetic_take(seed=0, sequence=[0, 1, 2, 0, 3, 1])
    r = bs.segment(motion)
    assert len(r.segments) == 6
    ids = [s.behavior for s in r.segments]
    assert ids[0] == ids[3] and ids[1] == ids[5]
    assert len(set(ids)) == 4
    for seg, beh in zip(r.segments, truth.behaviors):
        assert seg.cycle_frames == pytest.approx(truth.periods[beh], rel=0.1)
    frame_ids = np.concatenate([[s.behavior] * s.length for s in r.segments])
    assert adjusted_rand_index(frame_ids, truth.labels) > 0.9


def test_result_holds_the_decision_graph():
    motion, _ = bs.make_synthetic_take(seed=1)
    r = bs.segment(motion, analysis_fps=30)
    m = -(-motion.n_frames // r.step)
    assert r.step == 4 and r.rho.shape == r.delta.shape == r.gamma.shape == (m,)
    assert r.labels.shape == (motion.n_frames,)
    assert r.centers.size == r.n_clusters == len(set(r.labels.tolist()))
    # centre k has letter k
    la = r.labels[np.minimum(r.centers * r.step, motion.n_frames - 1)]
    assert la.tolist() == list(range(r.n_clusters))
    assert "".join(x.letter * x.length for x in r.runs) == "".join(
        bs.behavior_string.LETTERS[i] for i in r.labels)


def test_paper_preset_is_literal():
    p = PRESETS["paper"]
    assert (p["rotation"], p["analysis_fps"], p["alpha"], p["beta"], p["neighbor_share"], p["theta"],
            p["min_word_count"], p["lone_letter_seconds"] * 120) == ("euler", None, 1.0, 1.0, 0.01, 0.05, 3, 600)


@pytest.mark.parametrize("kw, msg", [({"theta": 0}, "theta"), ({"alpha": -1}, "alpha"),
                                     ({"rotation": "quat"}, "rotation"), ({"nope": 1}, "unknown parameter"),
                                     ({"min_word_count": 1.5}, "whole number"), ({"analysis_fps": "x"}, "number")])
def test_bad_parameters(kw, msg):
    with pytest.raises(bs.ParameterError, match=msg):
        resolve_params("default", **kw)


def test_unknown_preset():
    with pytest.raises(bs.ParameterError, match="unknown preset"):
        bs.segment(np.zeros((100, 3)), fps=30, preset="fast")


def test_too_short_and_constant_motions():
    with pytest.raises(bs.MotionError, match="too few frames"):
        bs.segment(np.random.default_rng(0).normal(size=(8, 3)), fps=30)
    with pytest.raises(bs.MotionError, match="never changes"):
        bs.segment(np.ones((200, 3)), fps=30)


def test_array_motion_needs_fps():
    with pytest.raises(bs.ParameterError, match="fps"):
        bs.segment(np.zeros((100, 3)))


def test_report_uses_source_frame_numbers():
    motion, truth = bs.make_synthetic_take(seed=2)
    r = bs.segment(motion)
    rep = bs.to_report(r, motion)
    assert rep["schema"] == "bs_segment.report/1"
    assert rep["frame_start"] == 1
    assert rep["cuts"] == [c + 1 for c in r.cuts]
    assert rep["segments"][0]["start"] == 1 and rep["segments"][-1]["end"] == motion.n_frames
    assert all(a["end"] + 1 == b["start"] for a, b in zip(rep["segments"], rep["segments"][1:]))
    assert rep["clusters"]["count"] == len(rep["clusters"]["centers"])
    import json
    json.dumps(rep)  # plain values only


def test_expmap_is_invariant_to_a_constant_rest_frame_change():
    """The reason the default uses rotation vectors: a bone-space re-expression keeps distances."""
    from bs_segment.features import pose_features
    from bs_segment.rotations import quat_from_euler, quat_multiply
    motion, _ = bs.make_synthetic_take(seed=0, sequence=[0, 1])
    X, _ = pose_features(motion, rotation="expmap")
    # conjugate every joint by a fixed rotation C: q' = C q C^-1, stored as quaternions
    cols, joints = [], []
    C = quat_from_euler(np.array([[30.0, -20.0, 50.0]]), "XYZ")
    Cinv = C * np.array([1, -1, -1, -1])
    for j in motion.joints:
        if j.kind != "euler" or j.is_root:
            continue
        q = quat_from_euler(motion.values[:, list(j.channels)], j.order)
        q2 = quat_multiply(quat_multiply(np.repeat(C, len(q), 0), q), np.repeat(Cinv, len(q), 0))
        joints.append(bs.Joint(j.name, "quaternion", tuple(range(4 * len(joints), 4 * len(joints) + 4))))
        cols.append(q2)
    m2 = bs.Motion(np.hstack(cols), [f"c{i}" for i in range(4 * len(cols))], joints, motion.fps)
    Y, _ = pose_features(m2, rotation="expmap")
    d1 = np.linalg.norm(X[:50, None] - X[None, 50:100], axis=-1)
    d2 = np.linalg.norm(Y[:50, None] - Y[None, 50:100], axis=-1)
    np.testing.assert_allclose(d1, d2, atol=1e-9)


def test_progress_rises_to_one_through_every_stage():
    motion, _ = bs.make_synthetic_take(seed=0)
    seen = []
    bs.segment(motion, progress=lambda f, m: seen.append((f, m)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and 0.0 <= fractions[0] and fractions[-1] == 1.0
    messages = {m for _, m in seen}
    assert {"density", "nearest denser point", "cuts", "cycles", "done"} <= messages
