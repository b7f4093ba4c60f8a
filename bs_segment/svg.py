"""An SVG picture of a segmentation: the decision graph and the segments over time.

Left: rho against delta for every analysis sample (as the paper's Fig. 4a), cluster
centres drawn large in their letter's colour. Right/below: one colour bar per row over
time: the letters (Behavior String), the segments coloured by behaviour (one colour per
behaviour, named ``Behaviour 1``, ... as everywhere, in a legend) with the cuts as black
lines (as Fig. 7), and, when given, the ground-truth segments with their names and their
accepted windows, and the score. A time axis in seconds runs under the bars.
"""

from __future__ import annotations

from html import escape

import numpy as np

from .report import behavior_names

__all__ = ["render_svg", "PALETTE"]

PALETTE = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948", "#b07aa1", "#ff9da7",
           "#9c755f", "#bab0ac", "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#17becf"]


def _color(i):
    return PALETTE[int(i) % len(PALETTE)]


def _bar(parts, x0, y, width, n, height, title):
    out = [f'<text x="{x0}" y="{y - 4}" font-size="12">{escape(title)}</text>']
    for start, length, color, tip in parts:
        x = x0 + width * start / n
        w = max(width * length / n, 0.5)
        out.append(f'<rect x="{x:.2f}" y="{y}" width="{w:.2f}" height="{height}" fill="{color}">'
                   f'<title>{escape(tip)}</title></rect>')
    return out


def _tick_step(seconds):
    """A round tick spacing giving at most about 12 ticks."""
    for step in (0.5, 1, 2, 5, 10, 15, 30, 60, 120, 300, 600):
        if seconds / step <= 12:
            return step
    return 1200


def _legend(items, x0, y, width):
    """Colour swatches with names, wrapped to ``width``; returns (elements, rows used)."""
    out, x, rows = [], x0, 1
    for color, text in items:
        w = 22 + 6.5 * len(text)
        if x + w > x0 + width and x > x0:
            x, y, rows = x0, y + 16, rows + 1
        out.append(f'<rect x="{x:.1f}" y="{y - 10}" width="12" height="12" fill="{color}"/>')
        out.append(f'<text x="{x + 16:.1f}" y="{y}" font-size="11">{escape(text)}</text>')
        x += w + 10
    return out, rows


def render_svg(result, *, title="", frame_start=0, truth=None, score=None):
    """SVG text for a :class:`~bs_segment.pipeline.Segmentation`.

    ``truth``: optional ``(labels_per_frame, windows)`` with windows in sample indices;
    ``score``: optional dict with ``tp``, ``reported``, ``true``, ``precision``, ``recall``.
    """
    names = behavior_names(sorted(result.behaviors, key=lambda b: b.id))
    beh_legend = [(_color(b.id), f"{names[b.id]}: {len(b.clips)} clip{'s' if len(b.clips) != 1 else ''}"
                   + (f", cycle {result.seconds(b.cycle_frames):.2f} s" if b.cycle_frames else ""))
                  for b in sorted(result.behaviors, key=lambda b: b.id)]
    truth_names = list(dict.fromkeys(truth[0])) if truth is not None else []
    W, H = 960, 420                     # H grows to what the rows below need (set at the end)
    g = ['<?xml version="1.0" encoding="UTF-8"?>',
         f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" '
         'font-family="sans-serif">', f'<rect width="{W}" height="{H}" fill="white"/>',
         f'<text x="20" y="24" font-size="15" font-weight="bold">{escape(title)}</text>']
    # decision graph
    px, py, pw, ph = 60, 50, 300, 230
    rho, delta = np.asarray(result.rho), np.asarray(result.delta)
    rmax = rho.max() if rho.max() > 0 else 1.0
    dmax = delta.max() if delta.max() > 0 else 1.0
    g.append(f'<rect x="{px}" y="{py}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>')
    g.append(f'<text x="{px + pw / 2}" y="{py + ph + 30}" font-size="12" text-anchor="middle">density ρ</text>')
    g.append(f'<text x="{px - 40}" y="{py + ph / 2}" font-size="12" transform="rotate(-90 {px - 40} '
             f'{py + ph / 2})" text-anchor="middle">distance δ</text>')
    idx = np.arange(rho.size)
    if rho.size > 3000:
        idx = np.unique(np.concatenate([np.linspace(0, rho.size - 1, 3000).astype(int), result.centers]))
    for i in idx:
        x = px + pw * rho[i] / rmax
        y = py + ph - ph * delta[i] / dmax
        g.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="1.2" fill="#888"/>')
    from .behavior_string import LETTERS
    for k, c in enumerate(result.centers):
        x = px + pw * rho[c] / rmax
        y = py + ph - ph * delta[c] / dmax
        g.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="5" fill="{_color(k)}" stroke="black"/>')
        g.append(f'<text x="{x + 7:.1f}" y="{y + 4:.1f}" font-size="11">{LETTERS[k]}</text>')
    g.append(f'<text x="{px}" y="{py - 8}" font-size="12">decision graph: {result.n_clusters} centres, '
             f'd_c = {result.d_c:.3g}</text>')
    # text summary
    tx = 400
    lines = [f"{result.n_frames} frames at {result.fps:g} fps, analysed at {result.analysis_fps:g} fps",
             f"preset: {result.preset}", f"key words: " + (", ".join(
                 f"{k.word} ×{k.count} (cycle {k.cycle_frames:.0f} f)" if k.cycle_frames else k.word
                 for k in result.key_words) or "none"),
             f"cuts: {', '.join(str(c + frame_start) for c in result.cuts) or 'none'}",
             f"behaviours: {len(result.behaviors)}"]
    if score is not None:
        lines.append(f"score: {score['tp']} of {score['reported']} cuts in a true cut's window, {score['true']} true; "
                     f"precision {score['precision']:.2f}, recall {score['recall']:.2f}")
    for i, line in enumerate(lines):
        g.append(f'<text x="{tx}" y="{py + 14 + 20 * i}" font-size="12">{escape(line[:110])}</text>')
    n = result.n_frames
    bx, bw, bh = 60, 860, 22
    y = 330
    g += _bar([(r.start, r.length, _color(LETTERS.index(r.letter)), f"{r.letter}{r.length}") for r in result.runs],
              bx, y, bw, n, bh, "Behavior String (letters over time)")
    y += 50
    g += _bar([(s.start, s.length, _color(s.behavior),
                f"{names[s.behavior]}: frames {s.start + frame_start}-{s.end + frame_start}, spelled {s.word}")
               for s in result.segments], bx, y, bw, n, bh, "behaviours (one colour each, black = cut)")
    for s_ in result.segments:
        if bw * s_.length / n > 60:
            g.append(f'<text x="{bx + bw * s_.start / n + 3:.2f}" y="{y + 15}" font-size="10" fill="white">'
                     f'{escape(names[s_.behavior])}</text>')
    for c in result.cuts:
        x = bx + bw * c / n
        g.append(f'<line x1="{x:.2f}" x2="{x:.2f}" y1="{y - 2}" y2="{y + bh + 2}" stroke="black" stroke-width="2"/>')
    leg, rows = _legend(beh_legend, bx, y + bh + 18, bw)
    g += leg
    y += bh + 18 + 16 * rows
    if truth is not None:
        labels, windows = truth
        labels = list(labels)
        parts, start = [], 0
        for i in range(1, len(labels) + 1):
            if i == len(labels) or labels[i] != labels[start]:
                parts.append((start, i - start, _color(truth_names.index(labels[start]) + 8), str(labels[start])))
                start = i
        y += 30
        g += _bar(parts, bx, y, bw, n, bh, "ground truth (dark = accepted cut window)")
        for start, length, _c, name in parts:
            if bw * length / n > 40:
                g.append(f'<text x="{bx + bw * start / n + 3:.2f}" y="{y + 15}" font-size="10" fill="white">'
                         f'{escape(name)}</text>')
        for lo, hi in windows:
            g.append(f'<rect x="{bx + bw * lo / n:.2f}" y="{y}" width="{bw * (hi - lo) / n:.2f}" height="{bh}" '
                     'fill="black" fill-opacity="0.35"/>')
        leg, rows = _legend([(_color(k + 8), str(name)) for k, name in enumerate(truth_names)], bx, y + bh + 18, bw)
        g += leg
        y += bh + 18 + 16 * (rows - 1)
    # time axis in seconds under the bars
    ya = y + 30
    seconds = n / result.fps
    g.append(f'<line x1="{bx}" x2="{bx + bw}" y1="{ya}" y2="{ya}" stroke="#444"/>')
    step = _tick_step(seconds)
    t = 0.0
    while t <= seconds + 1e-9:
        x = bx + bw * t / seconds
        g.append(f'<line x1="{x:.2f}" x2="{x:.2f}" y1="{ya}" y2="{ya + 5}" stroke="#444"/>')
        g.append(f'<text x="{x:.2f}" y="{ya + 17}" font-size="10" text-anchor="middle">{t:g}</text>')
        t += step
    g.append(f'<text x="{bx + bw}" y="{ya + 32}" font-size="11" text-anchor="end">seconds '
             f'(frames {frame_start}-{frame_start + n - 1} at {result.fps:g} fps)</text>')
    H = int(ya + 45)
    g[1] = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" '
            'font-family="sans-serif">')
    g[2] = f'<rect width="{W}" height="{H}" fill="white"/>'
    g.append("</svg>")
    return "\n".join(g) + "\n"
