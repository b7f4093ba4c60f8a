"""The SVG picture: legend, seconds axis, ground-truth names, score, one colour per behaviour."""

import re
import xml.etree.ElementTree as ET

import pytest

import bs_segment as bs
from bs_segment.svg import render_svg

NS = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def demo():
    motion, truth = bs.make_synthetic_take(seed=0, sequence=[0, 1, 2, 0, 3, 1])
    return motion, truth, bs.segment(motion)


def _texts(root):
    return [t.text or "" for t in root.iter(NS + "text")]


def test_legend_names_the_behaviours_and_each_has_one_colour(demo):
    motion, _truth, result = demo
    root = ET.fromstring(render_svg(result, frame_start=motion.frame_start))
    texts = _texts(root)
    for b in result.behaviors:
        assert any(t.startswith(f"Behaviour {b.id + 1}: {len(b.clips)} clip") for t in texts), texts
    colours = {}
    for rect in root.iter(NS + "rect"):
        tip = rect.find(NS + "title")
        if tip is not None and tip.text.startswith("Behaviour "):
            colours.setdefault(tip.text.split(":")[0], set()).add(rect.get("fill"))
    assert len(colours) == len(result.behaviors)
    assert all(len(c) == 1 for c in colours.values()), colours            # the same colour for every clip
    assert len({next(iter(c)) for c in colours.values()}) == len(colours)  # different behaviours differ
    assert not any(re.fullmatch(r"Behaviour [A-Z]", t) for t in texts)    # no letters for behaviours


def test_time_axis_is_in_seconds(demo):
    motion, _truth, result = demo
    texts = _texts(ET.fromstring(render_svg(result, frame_start=motion.frame_start)))
    seconds = motion.n_frames / motion.fps
    ticks = [float(t) for t in texts if re.fullmatch(r"\d+(\.\d+)?", t)]
    assert ticks[0] == 0 and max(ticks) <= seconds and max(ticks) > 0.8 * seconds
    assert len(set(round(b - a, 6) for a, b in zip(ticks, ticks[1:]))) == 1      # evenly spaced
    assert any(t.startswith("seconds (frames 1-") for t in texts)


def test_ground_truth_names_and_score_are_drawn(demo):
    motion, truth, result = demo
    score = {"tp": 5, "reported": 5, "true": 5, "precision": 1.0, "recall": 1.0}
    svg = render_svg(result, frame_start=motion.frame_start, truth=([truth.names[b] for b in truth.labels],
                                                                     truth.windows), score=score)
    texts = _texts(ET.fromstring(svg))
    for name in set(truth.names[b] for b in truth.behaviors):
        assert name in texts, name                                          # in the truth legend
    assert any(t.startswith("score: 5 of 5 cuts") and "precision 1.00" in t for t in texts)
    assert "score:" not in render_svg(result, frame_start=motion.frame_start)
