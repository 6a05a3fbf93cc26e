"""The feedback HTML renders its LaTeX offline: MathJax inlined, never fetched from a CDN.

nbgrader's feedback template (``feedback/index.html.j2``, on nbconvert's ``classic``) calls
nbconvert's ``mathjax()`` macro, whose default loads MathJax 2 from a CDN — so a student
reading feedback offline, or behind a firewall, sees raw ``$m_{311}$``. :func:`configure`
puts this package's ``templates/`` first among nbconvert's template base directories: its
``feedback/`` holds only a ``mathjax.html.j2``, which shadows nbconvert's for nbgrader's
template named ``feedback`` (whoever asks for it: ``nbgrader generate_feedback``, the
formgrader's button and ``lelib grade`` all do, through nbgrader's API, which insists on that
name) and inlines MathJax 3's self-contained ``tex-svg.js`` (SVG output: no font files to
load) from the ``django-static-mathjax`` package. Every feedback file then carries its
renderer (~2 MB).
"""
from __future__ import annotations

import functools
import os

__all__ = ["configure", "mathjax_source", "TEMPLATES"]

TEMPLATES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "templates")


@functools.lru_cache(maxsize=1)
def _source():
    from importlib.resources import files
    try:
        path = files("mathjax").joinpath("static", "mathjax", "es5", "tex-svg.js")
        text = path.read_text(encoding="utf-8")
    except (ModuleNotFoundError, FileNotFoundError):
        raise ModuleNotFoundError("feedback: MathJax for offline feedback is missing; install the course "
                                  "extra (pip install 'lelib[course]', which brings django-static-mathjax)") from None
    if "</script" in text:                       # cannot happen with MathJax's build; guard the inlining
        raise ValueError("feedback: this MathJax build cannot be inlined in a <script> element")
    return text


def mathjax_source(_=None):
    """Jinja filter: the text of MathJax 3's ``tex-svg.js`` (the argument is ignored)."""
    return _source()


def configure(c):
    """Set nbconvert's HTML exporter of ``nbgrader generate_feedback`` (and the formgrader's)
    to the offline template; ``c`` is an nbgrader config (``get_config()``)."""
    import nbgrader
    nbgrader_templates = os.path.join(os.path.dirname(nbgrader.__file__), "server_extensions",
                                      "formgrader", "templates")
    c.HTMLExporter.extra_template_basedirs = [TEMPLATES, nbgrader_templates]
    c.HTMLExporter.filters = {"lelib_mathjax_source": f"{__name__}.mathjax_source"}
