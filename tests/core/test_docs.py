"""The README and docs/: every relative link points at a file that exists (and a heading, for an
anchor); the README stays short; every picture in docs/ is shown somewhere."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)
CODE = re.compile(r"`[^`\n]*`")


def _prose(text):
    """The text without code blocks and code spans (a link in code is not a link)."""
    return CODE.sub("", FENCE.sub("", text))


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())     # a link: its text
    return re.sub(r"[^\w\- ]", "", text.replace("`", "")).replace(" ", "-")


def anchors(page):
    """Every anchor of a page's headings (a repeated heading gets -1, -2, ... as on GitHub)."""
    seen, out = {}, set()
    for line in FENCE.sub("", page.read_text(encoding="utf-8")).splitlines():
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            base = slug(m.group(1))
            n = seen.get(base, 0)
            seen[base] = n + 1
            out.add(base if n == 0 else f"{base}-{n}")
    return out


def relative_links(page):
    for target in LINK.findall(_prose(page.read_text(encoding="utf-8"))):
        if not re.match(r"[a-z][a-z0-9+.-]*:", target):      # not https:, mailto:, file:
            yield target


def test_the_slug_is_githubs():
    assert slug("In Blender (4.2 LTS and newer)") == "in-blender-42-lts-and-newer"
    assert slug("Clear, Split to Actions, Extract Cycle") == "clear-split-to-actions-extract-cycle"
    assert slug("`bs_segment.Motion` (dataclass)") == "bs_segmentmotion-dataclass"
    assert slug("What it promises, and how that is tested") == "what-it-promises-and-how-that-is-tested"


def test_the_link_finder_finds_links_and_skips_code(tmp_path):
    page = tmp_path / "p.md"
    page.write_text("[a](x.md) ![b](docs/y.png) [c](https://e.org/z) `[d](no.md)`\n"
                    "```\n[e](no.md)\n```\n[f [g]](z.md#h) [i](#top)\n")
    assert list(relative_links(page)) == ["x.md", "docs/y.png", "z.md#h", "#top"]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_points_at_a_file_and_heading(page):
    broken = []
    for target in relative_links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(f"{target}: no {dest.relative_to(ROOT) if ROOT in dest.parents else dest}")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(f"{target}: no heading #{anchor} in {dest.name}")
    assert not broken, f"{page.name}: " + "; ".join(broken)


def test_readme_is_short_and_every_picture_is_shown():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 210, f"README.md has {len(lines)} lines; move the detail to docs/"
    shown = {(page.parent / t).resolve() for page in PAGES for t in relative_links(page)}
    pictures = sorted((ROOT / "docs").glob("*.png"))
    assert pictures and [p.name for p in pictures if p.resolve() not in shown] == []
