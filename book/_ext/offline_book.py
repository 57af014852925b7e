"""Keep the built book self-contained.

Jupyter Book 1.x always loads ``sphinx_thebe``. Thebe (live code cells) is off in
``_config.yml``, but the extension still writes its configuration script into every page, and
with Sphinx 7 it does so twice, which makes the browser raise "Identifier 'THEBE_JS_URL' has
already been declared" (and names a script on a CDN). This extension, loaded after it,
disconnects sphinx_thebe's page hooks.

It also adds the book's style sheet, ``book/_static/book.css`` (wrapping code and tables on a
phone, status labels).
"""

from pathlib import Path

STATIC = Path(__file__).resolve().parent.parent / "_static"


def _static(app, config):
    config.html_static_path.append(str(STATIC))


def setup(app):
    app.connect("config-inited", _static)
    app.add_css_file("book.css")
    for event in ("env-before-read-docs", "doctree-resolved"):
        for listener in list(app.events.listeners.get(event, [])):
            if getattr(listener.handler, "__module__", "") == "sphinx_thebe":
                app.disconnect(listener.id)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
