"""Sphinx extension: HTML that works offline and loads without console errors.

Jupyter Book 1 always loads ``sphinx_thebe``, even with ``launch_buttons.thebe: false``: its
configuration script then lands twice on every page (a ``const`` declared twice is a JavaScript
error), together with a thebe stylesheet and per-page thebe configuration that nothing uses.
This extension

* switches ``sphinx_thebe`` off entirely when the thebe launch button is off;
* drops repeated ``<script>`` and stylesheet entries from every page;
* writes a ``favicon.ico`` at the top of the build: the root ``index.html`` that Jupyter Book
  writes is a bare redirect without the pages' favicon link, and a browser that opens it asks
  for ``/favicon.ico`` (a 404 and a console error, or not, depending on the redirect's timing).

MathJax itself is served from the build by the ``sphinx-mathjax-offline`` extension.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sphinx.application import Sphinx
from sphinx.config import Config

__version__ = "0.1.0"


def _thebe_enabled(config: Config) -> bool:
    """Whether the book asks for a thebe launch button."""
    theme_options = config.html_theme_options or {}
    return bool(theme_options.get("launch_buttons", {}).get("thebe"))


def _switch_off_thebe(app: Sphinx) -> None:
    """Disconnect every ``sphinx_thebe`` event handler and drop its stylesheet."""
    for listeners in app.events.listeners.values():
        for listener in list(listeners):
            if getattr(listener.handler, "__module__", "").startswith("sphinx_thebe"):
                app.disconnect(listener.id)
    app.registry.css_files = [
        (filename, attributes)
        for filename, attributes in app.registry.css_files
        if filename != "sphinx-thebe.css"
    ]


def _on_config_inited(app: Sphinx, config: Config) -> None:
    """Without a thebe launch button, switch thebe off."""
    if not _thebe_enabled(config):
        _switch_off_thebe(app)


def _asset_key(asset: Any) -> tuple[Any, ...]:
    """What makes two script or stylesheet entries the same tag.

    A script that has only a body is registered once with the file name ``None`` and once with
    ``""`` when an extension adds it after the builder has started.
    """
    filename = getattr(asset, "filename", asset) or ""
    attributes = getattr(asset, "attributes", {})
    return (str(filename), getattr(asset, "priority", 0), tuple(sorted(attributes.items())))


def _unique(assets: list[Any]) -> list[Any]:
    """The assets in their order, each tag only at its first occurrence."""
    seen: set[tuple[Any, ...]] = set()
    kept = []
    for asset in assets:
        key = _asset_key(asset)
        if key not in seen:
            seen.add(key)
            kept.append(asset)
    return kept


def _on_html_page_context(
    app: Sphinx, pagename: str, templatename: str, context: dict[str, Any], doctree: Any
) -> None:
    """Give the page each script and stylesheet once."""
    for key in ("script_files", "css_files"):
        if key in context:
            context[key] = _unique(context[key])


def _on_build_finished(app: Sphinx, exception: Exception | None) -> None:
    """Write a 16 × 16 favicon.ico (a square in the theme's primary blue) beside index.html."""
    if exception is not None or app.builder.format != "html":
        return
    from PIL import Image  # matplotlib's dependency, installed with the book

    Image.new("RGBA", (16, 16), (69, 157, 185, 255)).save(Path(app.outdir) / "favicon.ico")


def setup(app: Sphinx) -> dict[str, Any]:
    """Register the extension."""
    # Late, so that every other extension has registered its handlers and assets.
    app.connect("config-inited", _on_config_inited, priority=900)
    app.connect("html-page-context", _on_html_page_context, priority=900)
    app.connect("build-finished", _on_build_finished)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}
