"""No dead internal link in the README, BENCHMARKS.md or the guide in docs/src.

A relative link must name a file or folder that exists, and a `#anchor`
(in the same page or another) a heading of that page, under the slug both
GitHub and mdBook give it, so that the pages read alike in the repository's
browser and in the rendered book. The pages are parsed by markdown-it-py
(CommonMark with tables), and the headings' slugs are those of
mdit-py-plugins' anchors plugin, which follows GitHub's. External links
(http, https, mailto) are not followed: there is no network here.
"""

import pathlib
import re
import unicodedata
from urllib.parse import unquote, urlsplit

import pytest
from markdown_it import MarkdownIt
from mdit_py_plugins.anchors import anchors_plugin

from conftest import ROOT


def pages(root=ROOT):
    """The pages whose links are checked."""
    return [root / "README.md", root / "BENCHMARKS.md", *sorted((root / "docs" / "src").rglob("*.md"))]


def github_slug(title):
    """GitHub's heading id: mdit-py-plugins' default slug, which mimics it."""
    from mdit_py_plugins.anchors.index import slugify

    return slugify(title)


def mdbook_slug(title):
    """mdBook's heading id: letters, digits, `_` and `-` kept (ASCII
    lowercased), whitespace to `-`, the rest dropped."""
    out = []
    for ch in title:
        if ch in "_-" or unicodedata.category(ch)[0] in "LN":
            out.append(ch.lower() if ch.isascii() else ch)
        elif ch.isspace():
            out.append("-")
    return "".join(out)


def parse(text, slug):
    md = MarkdownIt("commonmark").enable("table").use(anchors_plugin, min_level=1, max_level=6, slug_func=slug)
    return md.parse(text)


def anchors(text):
    """The heading ids of a page that GitHub and mdBook both give."""
    ids = []
    for slug in (github_slug, mdbook_slug):
        ids.append({t.attrGet("id") for t in parse(text, slug) if t.type == "heading_open"})
    return ids[0] & ids[1]


def links(text):
    """(line, target) of every link and image of a page."""
    found = []
    for token in parse(text, github_slug):
        if token.type != "inline" or not token.children:
            continue
        line = token.map[0] + 1 if token.map else 0
        for child in token.children:
            if child.type == "link_open":
                found.append((line, child.attrGet("href")))
            elif child.type == "image":
                found.append((line, child.attrGet("src")))
    return found


def dead_links(page, root=ROOT, cache=None):
    """What is wrong with each internal link of `page`, as `page:line: …`."""
    cache = {} if cache is None else cache

    def anchors_of(path):
        if path not in cache:
            cache[path] = anchors(path.read_text())
        return cache[path]

    problems = []
    for line, target in links(page.read_text()):
        where = f"{page.relative_to(root)}:{line}: `{target}`"
        parts = urlsplit(target)
        if parts.scheme or parts.netloc:
            continue  # external: not followed
        path = unquote(parts.path)
        if path.startswith("/"):
            dest = root / path.lstrip("/")
        elif path:
            dest = (page.parent / path).resolve()
        else:
            dest = page
        if not dest.exists():
            problems.append(f"{where}: no such file {dest}")
            continue
        if parts.fragment:
            if dest.is_dir() or dest.suffix != ".md":
                problems.append(f"{where}: an anchor into {dest.name}, which is not a markdown page")
            elif unquote(parts.fragment) not in anchors_of(dest):
                problems.append(f"{where}: {dest.name} has no heading `#{parts.fragment}`")
    return problems


PAGES = pages()


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_no_dead_internal_link(page):
    problems = dead_links(page)
    assert not problems, "dead links:\n" + "\n".join(problems)


def test_every_chapter_is_in_the_summary():
    src = ROOT / "docs" / "src"
    listed = {(src / target).resolve() for _, target in links((src / "SUMMARY.md").read_text())}
    chapters = {p.resolve() for p in src.rglob("*.md") if p.name != "SUMMARY.md"}
    assert chapters - listed == set(), f"chapters not in SUMMARY.md: {sorted(chapters - listed)}"
    assert (ROOT / "docs" / "book.toml").is_file()
    assert re.search(r'(?m)^src = "src"$', (ROOT / "docs" / "book.toml").read_text())


def test_the_check_finds_a_dead_file_and_a_dead_anchor(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "other.md").write_text("# Other page\n\n## Balance laws: PD → ZMP → P and MPC-ZMP\n")
    page = tmp_path / "README.md"
    page.write_text(
        "# Title\n\n"
        "## On the BEAR: `bear_redundant.toml`\n\n"
        "[fine](#on-the-bear-bear_redundanttoml) [fine](docs/other.md#balance-laws-pd--zmp--p-and-mpc-zmp)\n"
        "[fine](docs/other.md) [fine](docs/) [external](https://example.invalid/x#y) [mail](mailto:a@b.c)\n\n"
        "| a | b |\n| --- | --- |\n| [gone](docs/missing.md) | [bad anchor](docs/other.md#no-such-heading) |\n\n"
        "![missing picture](images/none.png) [self](#title) [wrong case](#Title)\n"
    )
    problems = dead_links(page, root=tmp_path)
    assert len(problems) == 4, problems
    assert "README.md:10: `docs/missing.md`: no such file" in problems[0]
    assert "README.md:10: `docs/other.md#no-such-heading`: other.md has no heading" in problems[1]
    assert "images/none.png" in problems[2]
    assert "`#Title`" in problems[3]


def test_github_and_mdbook_slugs_agree_on_the_headings_used():
    for title, slug in [
        ("Balance laws: PD → ZMP → P and MPC-ZMP", "balance-laws-pd--zmp--p-and-mpc-zmp"),
        ("On the BEAR: bear_redundant.toml", "on-the-bear-bear_redundanttoml"),
        ("testbed allan: noise identification (redundant-IMU paper §5.5–5.6)", "testbed-allan-noise-identification-redundant-imu-paper-5556"),
    ]:
        assert github_slug(title) == slug
        assert mdbook_slug(title) == slug


def test_pages_are_found():
    names = {p.relative_to(ROOT).as_posix() for p in PAGES}
    assert {"README.md", "BENCHMARKS.md", "docs/src/SUMMARY.md", "docs/src/scenarios.md"} <= names
    assert all(isinstance(p, pathlib.Path) for p in PAGES)
