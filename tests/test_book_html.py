"""The built book in a real browser: every page of _build/html in headless Chromium.

Run after `jupyter-book build --all -W .` (.ci/run does). Skipped when the book has not been
built or Chromium is missing, so that a plain `pytest -q` passes before the build; with
HRL_BOOK_HTML_REQUIRED=1 in the environment (as .ci/run sets it) those are failures instead.

Each page is opened in a fresh browser context (empty local storage), served from 127.0.0.1, and
the test fails on: a console error, an uncaught page error, a failed request or an HTTP error
status, a request to anything but the local server, a broken image, a link to a missing local
page or #anchor, a MathJax error, or TeX left in the visible text; and, for reading at normal
size, on a table or a code block wider than its container (the reader would have to scroll it
sideways) and on a figure with text (a plot or a diagram) shown below MIN_FIGURE_SCALE of its
natural width. A picture without text, such as a render, is exempt when it, or the figure it
is in, has a class whose name says ``render`` or ``photo`` (``:figclass: render`` on a
``{glue:figure}``). The figures are drawn for the content column that
test_figures_are_drawn_for_the_column measures (hrl.analysis.figures.COLUMN_PX). When this file
is named on the command line (`pytest -q tests/test_book_html.py`, as the README and .ci/run
run it), a full-page screenshot of each page goes to _build/screenshots/; the whole suite's run
checks the same pages without writing them (a long page's screenshot costs seconds).
"""

from __future__ import annotations

import base64
import functools
import html
import http
import http.server
import io
import os
import re
import shutil
import threading
from html.parser import HTMLParser
from pathlib import Path
from typing import NamedTuple
from urllib.parse import unquote, urldefrag, urlsplit

import pytest

from hrl.analysis.tables import CODE_NAME

ROOT = Path(__file__).resolve().parents[1]
HTML = ROOT / "_build" / "html"
SCREENSHOTS = ROOT / "_build" / "screenshots"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# Folders of the build that hold assets and page sources, not pages.
NOT_PAGES = {"_static", "_sources", "_images", "_downloads", ".doctrees", "jupyter_execute"}
# TeX that MathJax should have typeset: the opening delimiters and environments.
RAW_TEX = re.compile(r"\\\(|\\\[|\$\$|\\begin\{")
# A matplotlib figure glued without an image (its text form, e.g. with a non-inline backend).
FIGURE_AS_TEXT = re.compile(r"<Figure size \d+x\d+ with \d+ Axes>")
# At most this many raw-TeX excerpts are listed per page.
MAX_EXCERPTS = 5
# A figure with text may be shown no smaller than this share of its natural width: its text,
# set at 9 pt or more (hrl.analysis.figures.SMALLEST_PT), then stays readable.
MIN_FIGURE_SCALE = 0.7
# The window the pages are opened in (a laptop's).
VIEWPORT = {"width": 1280, "height": 900}

REQUIRED = os.environ.get("HRL_BOOK_HTML_REQUIRED") == "1"


def _cannot_run(reason: str) -> None:
    if REQUIRED:
        raise RuntimeError(f"HRL_BOOK_HTML_REQUIRED=1 but {reason}")
    pytest.skip(reason, allow_module_level=True)


if not HTML.is_dir():
    _cannot_run(
        "the book is not built (_build/html is missing): run `jupyter-book build --all -W .`"
    )
if not CHROMIUM.exists() and shutil.which("chromium") is None:
    _cannot_run("chromium is missing: `apt-get install -y chromium` (Debian's package)")
try:
    from playwright import sync_api
except ImportError:
    _cannot_run("playwright is missing: install the `test` extra")


def _pages() -> list[str]:
    pages = []
    for path in sorted(HTML.rglob("*.html")):
        rel = path.relative_to(HTML)
        if not NOT_PAGES.intersection(rel.parts[:-1]):
            pages.append(rel.as_posix())
    return pages


PAGES = _pages()


class _Anchors(HTMLParser):
    """The ids and names that a page's #fragments can point at."""

    def __init__(self) -> None:
        super().__init__()
        self.anchors: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for key, value in attrs:
            if value and (key == "id" or (key == "name" and tag == "a")):
                self.anchors.add(value)


@functools.cache
def _anchors(rel: str) -> frozenset[str]:
    parser = _Anchors()
    parser.feed((HTML / rel).read_text(encoding="utf-8"))
    return frozenset(parser.anchors)


# A request for one range of bytes, as a video element asks: "bytes=START-", "bytes=START-END".
_RANGE = re.compile(r"bytes=(\d+)-(\d*)")


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    """Serves the build, answering a request for a range of a file with that range (206).

    As any web server does: a video element with preload="metadata" then asks for the range it
    needs and closes the request; without ranges it holds the whole file's request open for
    15 s, and the page would not be idle until then.
    """

    def log_message(self, format, *args):
        pass

    def send_head(self):
        match = _RANGE.fullmatch(self.headers.get("Range", ""))
        path = self.translate_path(self.path)
        if match is None or not os.path.isfile(path):
            return super().send_head()
        size = os.path.getsize(path)
        start = int(match.group(1))
        end = min(int(match.group(2) or size - 1), size - 1)
        if start > end:
            self.send_error(http.HTTPStatus.REQUESTED_RANGE_NOT_SATISFIABLE)
            return None
        with open(path, "rb") as f:
            f.seek(start)
            part = f.read(end - start + 1)
        self.send_response(http.HTTPStatus.PARTIAL_CONTENT)
        self.send_header("Content-Type", self.guess_type(path))
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Content-Length", str(len(part)))
        self.end_headers()
        return io.BytesIO(part)


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request, client_address):
        pass  # a browser that drops a connection is not our concern


@pytest.fixture(scope="module")
def base_url():
    handler = functools.partial(_QuietHandler, directory=str(HTML))
    server = _Server(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()
    thread.join(timeout=10)


@pytest.fixture(scope="module")
def screenshots(request) -> bool:
    """Whether test_page writes its screenshot: when this file is named on the command line."""
    here = Path(__file__).resolve()
    start = Path(request.config.invocation_params.dir)
    return any((start / arg.split("::")[0]).resolve() == here for arg in request.config.args)


@pytest.fixture(scope="module")
def browser():
    executable = CHROMIUM if CHROMIUM.exists() else Path(shutil.which("chromium"))
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(executable), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


# Runs in the page once it has loaded: waits for images and MathJax, then reports.
_INSPECT = """
async () => {
  const images = Array.from(document.images);
  for (const img of images) { img.loading = "eager"; }
  await Promise.all(images.map((img) => img.complete ? null :
    new Promise((done) => { img.addEventListener("load", done); img.addEventListener("error", done);
                            setTimeout(done, 10000); })));
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  const brokenImages = images.filter((img) => !img.complete || img.naturalWidth === 0)
    .map((img) => img.currentSrc || img.src || img.outerHTML.slice(0, 200));
  const links = Array.from(document.querySelectorAll("a[href]")).map((a) => a.href);
  const texts = [];
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    const parent = node.parentElement;
    if (!parent || parent.closest("pre, code, script, style, noscript, mjx-container, textarea")) {
      continue;
    }
    if (parent.checkVisibility && !parent.checkVisibility()) { continue; }
    texts.push(node.textContent);
  }
  const mathErrors = Array.from(document.querySelectorAll("mjx-merror, .mjx-merror"))
    .map((el) => el.textContent);
  // what a table or figure is called: its caption, else the nearest id, else its first cell
  const name = (el) => {
    const caption = el.querySelector("caption, figcaption");
    const text = caption ? caption.textContent : "";
    const labelled = el.closest("[id]");
    const cell = el.querySelector("th, td");
    return (text || (labelled ? "#" + labelled.id : "") || (cell ? cell.textContent : ""))
      .trim().replace(/\\s+/g, " ").slice(0, 80);
  };
  const article = document.querySelector("article.bd-article") || document.body;
  const wideTables = Array.from(article.querySelectorAll("table")).map((table) => {
    const box = table.parentElement;
    const width = Math.max(table.getBoundingClientRect().width, table.scrollWidth);
    return {name: name(table), width: Math.round(width), container: box.clientWidth,
            scrolls: box.scrollWidth > box.clientWidth + 1};
  }).filter((t) => t.scrolls || t.width > t.container + 1);
  // a code block the reader would have to scroll sideways
  const widePre = Array.from(article.querySelectorAll("pre"))
    .filter((pre) => pre.scrollWidth > pre.clientWidth + 1)
    .map((pre) => pre.textContent.split("\\n").reduce((a, b) => (b.length > a.length ? b : a), "")
      .slice(0, 100));
  const smallFigures = images.filter((img) => article.contains(img) && img.naturalWidth > 0)
    .filter((img) => !img.closest("[class*=render], [class*=photo]"))
    .map((img) => ({name: name(img.closest("figure, .figure, div.cell_output, p") || img),
                    natural: img.naturalWidth,
                    shown: Math.round(img.getBoundingClientRect().width)}))
    .filter((f) => f.shown > 0 && f.shown < MIN_SCALE * f.natural);
  const figureBoxes = Array.from(article.querySelectorAll("figure")).map((figure) => {
    const style = getComputedStyle(figure);
    return figure.clientWidth - parseFloat(style.paddingLeft) - parseFloat(style.paddingRight);
  });
  return {brokenImages, links, text: texts.join(" "), mathErrors, wideTables, widePre, smallFigures,
          figureWidth: figureBoxes.length ? Math.max(...figureBoxes) : null,
          typeset: document.querySelectorAll("mjx-container").length};
}
""".replace("MIN_SCALE", str(MIN_FIGURE_SCALE))


def _screenshot(context, tab, path: Path) -> None:
    """A PNG of the whole page, its encoding set for speed (Chromium's optimizeForSpeed).

    A third faster than Playwright's full-page screenshot, whose PNG is packed tighter: the
    long pages are some 30 000 px tall.
    """
    cdp = context.new_cdp_session(tab)
    size = cdp.send("Page.getLayoutMetrics")["cssContentSize"]
    shot = cdp.send("Page.captureScreenshot", {
        "format": "png", "optimizeForSpeed": True, "captureBeyondViewport": True,
        "clip": {"x": 0, "y": 0, "width": size["width"], "height": size["height"], "scale": 1}})
    path.write_bytes(base64.b64decode(shot["data"]))
    cdp.detach()


def _local_target(url: str, base_url: str) -> tuple[str, str] | None:
    """The built file and fragment that a local link points at, or None for other links."""
    if not url.startswith(base_url):
        return None
    address, fragment = urldefrag(url)
    path = unquote(urlsplit(address).path).lstrip("/")
    if path == "" or path.endswith("/"):
        path += "index.html"
    return path, unquote(fragment)


class _Shown(NamedTuple):
    """A page opened in a fresh browser context and inspected (:data:`_INSPECT`)."""

    context: object
    tab: object
    report: dict
    problems: list[str]
    """What went wrong as it loaded (console, page errors, requests), as it still goes on."""


def _open(browser, base_url: str, page: str) -> _Shown:
    """``page`` loaded in a fresh context (empty local storage), idle, and inspected."""
    problems: list[str] = []
    context = browser.new_context(viewport=VIEWPORT)
    tab = context.new_page()

    def on_console(message):
        if message.type == "error":
            problems.append(f"console error: {message.text} ({message.location.get('url')})")

    def on_request(request):
        url = request.url
        if not url.startswith((base_url, "data:", "blob:", "about:")):
            problems.append(f"request outside the build: {url}")

    def on_response(response):
        if response.status >= 400:
            problems.append(f"HTTP {response.status}: {response.url}")

    tab.on("console", on_console)
    tab.on("pageerror", lambda error: problems.append(f"page error: {error}"))
    tab.on("request", on_request)
    def on_failed(request):
        # A video with preload="metadata" stops its download once it has what it needs; that
        # cancelled request is no failure (test_videos_load_play_and_have_a_poster plays them).
        if request.resource_type == "media" and request.failure == "net::ERR_ABORTED":
            return
        problems.append(f"failed request: {request.url} ({request.failure})")

    tab.on("requestfailed", on_failed)
    tab.on("response", on_response)
    try:
        tab.goto(base_url + page, wait_until="load", timeout=60_000)
        tab.wait_for_load_state("networkidle", timeout=60_000)
        report = tab.evaluate(_INSPECT)
        tab.wait_for_load_state("networkidle", timeout=60_000)  # fonts MathJax asked for
    except BaseException:
        context.close()
        raise
    return _Shown(context, tab, report, problems)


#: The pages that tests after test_page read again (the figure column and the videos of the
#: chapters, the scorecard's badges): each is opened and inspected once per process, by
#: whichever test comes first, and kept open for the others (a page's load costs seconds).
KEPT = {"book/ch2_rl.html", "book/ch3_options.html", "book/scorecard.html"}


@pytest.fixture(scope="module")
def opened(base_url, browser):
    """``opened(page)``: the page of KEPT as :func:`_open` shows it, opened once."""
    shown: dict[str, _Shown] = {}

    def get(page: str) -> _Shown:
        assert page in KEPT, page
        if page not in shown:
            shown[page] = _open(browser, base_url, page)
        return shown[page]

    yield get
    for kept in shown.values():
        kept.context.close()


@pytest.mark.parametrize("page", PAGES)
def test_page(page, base_url, browser, opened, screenshots):
    shown = opened(page) if page in KEPT else _open(browser, base_url, page)
    try:
        if screenshots:
            shot = SCREENSHOTS / (page.removesuffix(".html").replace("/", "__") + ".png")
            shot.parent.mkdir(parents=True, exist_ok=True)
            _screenshot(shown.context, shown.tab, shot)
        problems = list(shown.problems)   # what went wrong until now
    finally:
        if page not in KEPT:
            shown.context.close()

    report = shown.report
    problems += [f"broken image: {src}" for src in report["brokenImages"]]
    problems += [f"a table wider than its container ({t['width']} px in {t['container']} px): "
                 f"{t['name']}" for t in report["wideTables"]]
    problems += [f"a code block wider than the column (its longest line: {line})"
                 for line in report["widePre"]]
    problems += [f"a figure shown at {f['shown'] / f['natural']:.2f} of its natural width "
                 f"({f['shown']} of {f['natural']} px; at least {MIN_FIGURE_SCALE}, or a "
                 f"'render' class if it has no text): {f['name']}"
                 for f in report["smallFigures"]]
    problems += [f"MathJax error: {text}" for text in report["mathErrors"]]
    if 'class="math' in (HTML / page).read_text(encoding="utf-8") and not report["typeset"]:
        problems.append("the page has math but MathJax typeset none of it")
    text = " ".join(report["text"].split())
    raw = list(RAW_TEX.finditer(text))
    for match in raw[:MAX_EXCERPTS]:
        excerpt = text[max(match.start() - 30, 0) : match.end() + 50]
        problems.append(f"raw TeX in the text: ...{excerpt}...")
    if len(raw) > MAX_EXCERPTS:
        problems.append(f"... and {len(raw) - MAX_EXCERPTS} more pieces of raw TeX")
    # a figure the kernel could not draw shows as its text form instead of an image
    problems += [f"a figure shown as text, not drawn: {m}" for m in FIGURE_AS_TEXT.findall(text)]
    for url in sorted(set(report["links"])):
        target = _local_target(url, base_url)
        if target is None:
            continue
        path, fragment = target
        if not (HTML / path).is_file():
            problems.append(f"link to a missing page: {url}")
        elif fragment and path.endswith(".html") and fragment not in _anchors(path):
            problems.append(f"link to a missing anchor: {url}")
    assert not problems, f"{page}:\n  " + "\n  ".join(problems)


def test_the_book_has_pages():
    assert "book/intro.html" in PAGES, PAGES


def test_figures_are_drawn_for_the_column(opened):
    """The theme's content column is as wide as the figures are drawn for.

    hrl.analysis.figures draws a figure COLUMN_PX wide at most, so that it is shown at its
    natural size; if the theme's column changes, COLUMN_PX has to follow it.
    """
    from hrl.analysis import figures

    width = opened("book/ch2_rl.html").report["figureWidth"]
    assert width is not None, "chapter 2 shows no figure"
    assert abs(width - figures.COLUMN_PX) <= 2, (
        f"the theme's figure column is {width} px wide; hrl.analysis.figures.COLUMN_PX is "
        f"{figures.COLUMN_PX}")


#: How far down the scorecard's page every conclusion's verdict must be: two screens of 900 px.
FIRST_SCREENS_PX = 1800


def test_every_verdict_is_on_the_scorecards_first_two_screens(opened):
    """At 1280 × 900 every conclusion's badge lies within FIRST_SCREENS_PX of the page's top."""
    from hrl.analysis import scorecard

    badges = opened("book/scorecard.html").tab.evaluate("""() => Array.from(
        document.querySelectorAll(".hrl-grid tr[data-claim]")).map((row) => {
          const badge = row.querySelector(".hrl-verdict");
          const box = badge.getBoundingClientRect();
          return {claim: row.dataset.claim, bottom: box.bottom + window.scrollY,
                  word: badge.textContent, shown: box.width > 0 && box.height > 0};
        })""")
    expected = {c.key for c in scorecard.CLAIMS if c.kind == scorecard.CONCLUSION}
    assert {b["claim"] for b in badges} == expected
    late = [(b["claim"], round(b["bottom"])) for b in badges
            if not b["shown"] or b["bottom"] > FIRST_SCREENS_PX]
    assert not late, f"badges below {FIRST_SCREENS_PX} px or hidden: {late}"
    assert all(b["word"] for b in badges)


def test_math_is_served_from_the_build():
    ledger = (HTML / "book" / "deviations.html").read_text(encoding="utf-8")
    scripts = re.findall(r'<script[^>]*\bsrc="([^"]*mathjax[^"]*)"', ledger, flags=re.I)
    assert scripts, "the ledger loads no MathJax"
    for src in scripts:
        assert "://" not in src, f"MathJax from outside the build: {src}"
        assert (HTML / "book" / src.split("?")[0]).resolve().is_file(), src


# Runs in a page: for every video, whether its poster loads, and how far it gets once played.
_PLAY = """
async () => {
  const videos = Array.from(document.querySelectorAll("article video"));
  const results = [];
  for (const video of videos) {
    const poster = await new Promise((done) => {
      if (!video.poster) { done(0); return; }
      const img = new Image();
      img.onload = () => done(img.naturalWidth);
      img.onerror = () => done(0);
      img.src = video.poster;
    });
    video.muted = true;
    video.preload = "auto";
    let played = null;
    try { await video.play(); played = "playing"; } catch (e) { played = String(e); }
    await new Promise((done) => {
      const check = () => video.readyState >= 4 || video.error ? done() : setTimeout(check, 100);
      check(); setTimeout(done, 20000);
    });
    await new Promise((done) => setTimeout(done, 500));
    results.push({src: video.currentSrc, poster, played, readyState: video.readyState,
                  error: video.error ? video.error.code : null, time: video.currentTime,
                  width: video.videoWidth, shown: Math.round(video.getBoundingClientRect().width),
                  container: video.parentElement.clientWidth});
    video.pause();
  }
  return results;
}
"""
# The pages with the humanoid's videos, and how many each shows.
VIDEO_PAGES = {"book/ch2_rl.html": 3, "book/ch3_options.html": 1}


@pytest.mark.parametrize("page", sorted(VIDEO_PAGES))
def test_videos_load_play_and_have_a_poster(page, base_url, opened):
    """Every video of the page plays offline in Chromium: poster shown, enough data, moving."""
    videos = opened(page).tab.evaluate(_PLAY)
    assert len(videos) == VIDEO_PAGES[page], videos
    for v in videos:
        assert v["src"].startswith(base_url) and v["src"].endswith(".mp4"), v
        assert v["poster"] > 0, f"the poster does not load: {v}"
        assert v["error"] is None and v["played"] == "playing", v
        assert v["readyState"] == 4, f"not enough data to play through (readyState): {v}"
        assert v["time"] > 0 and v["width"] > 0, f"does not play: {v}"
        assert v["shown"] <= v["container"], f"wider than its column: {v}"


# Elements whose code is code, not prose: code blocks and a notebook cell's input and output.
CODE_BLOCK_CLASSES = {"cell_input", "cell_output", "highlight"}
# Elements without an end tag, which never enclose anything.
VOID_ELEMENTS = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta",
                 "param", "source", "track", "wbr"}


class _InlineCode(HTMLParser):
    """The texts of a page's <code> elements that stand in its prose (not in a code block)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.open: list[tuple[str, bool]] = []  # open elements: tag, whether it is a code block
        self.codes: list[str] = []
        self._text: list[str] | None = None
        self._depth = 0

    def _in_block(self) -> bool:
        return any(block for _, block in self.open)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag in VOID_ELEMENTS:
            return
        classes = set((dict(attrs).get("class") or "").split())
        block = tag == "pre" or (tag == "div" and bool(CODE_BLOCK_CLASSES & classes))
        if tag == "code" and self._text is None and not self._in_block():
            self._text, self._depth = [], len(self.open) + 1
        self.open.append((tag, block))

    def handle_startendtag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        pass

    def handle_endtag(self, tag: str) -> None:
        if tag in VOID_ELEMENTS or tag not in {t for t, _ in self.open}:
            return
        while self.open:
            closed, _ = self.open.pop()
            if self._text is not None and len(self.open) < self._depth:
                self.codes.append(" ".join("".join(self._text).split()))
                self._text = None
            if closed == tag:
                break

    def handle_data(self, data: str) -> None:
        if self._text is not None:
            self._text.append(data)


def test_no_code_names_in_the_prose():
    """No page but the reproduction index names code in its prose, captions or tables.

    The reader is a researcher reading the thesis: a function, an experiment's identifier, a
    path or a configuration assignment is said in words there. Commands to type stand in code
    blocks, which this test does not read; nor the notebook cells' input and output.
    """
    found = []
    for page in PAGES:
        if not page.startswith("book/") or page == "book/reproduction.html":
            continue
        parser = _InlineCode()
        parser.feed((HTML / page).read_text(encoding="utf-8"))
        parser.close()
        found += [f"{page}: {text}" for text in parser.codes if CODE_NAME.search(text)]
    assert not found, (f"{len(found)} code names in the prose (say them in words, or put a "
                       "command in a code block):\n  " + "\n  ".join(found))


def _visible_text(page: str) -> str:
    """A built page's text, tags dropped and white space collapsed."""
    text = re.sub(r"<(script|style)\b.*?</\1>", " ", (HTML / page).read_text(encoding="utf-8"),
                  flags=re.S)
    return " ".join(html.unescape(re.sub(r"<[^>]+>", "", text)).split())


def test_numbers_said_on_two_pages_agree():
    """The intro and the scorecard count the conclusions and the comparisons alike."""
    intro, card = _visible_text("book/intro.html"), _visible_text("book/scorecard.html")
    conclusions = {re.search(r"Of the (\d+) conclusions", t).group(1) for t in (intro, card)}
    assert len(conclusions) == 1, conclusions
    said = re.search(r"Of the (\d+) comparisons of two learners", intro).group(1)
    paired = re.search(r"of (\d+) of the (\d+) comparisons of two learners", card).group(2)
    assert said == paired
