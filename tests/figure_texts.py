"""The texts of every figure a kernel shows, recorded for tests/test_notebooks.py.

The notebook tests start each kernel with :func:`kernel_arguments`: at start-up the kernel runs
:func:`install` (an IPython ``exec_lines`` entry — the notebooks themselves hold no hook), which
wraps matplotlib's ``FigureCanvasBase.print_figure`` — the one call through which the inline
backend, ``display(fig)`` and ``savefig`` render a figure.  After each render it appends one JSON
line to the given file: every non-empty text the figure drew (titles, axis labels, legends, tick
labels, annotations — tick labels hold their text only once drawn, hence after the render).
:func:`read` gives them back.
"""
from __future__ import annotations

import json
from pathlib import Path


def install(path):
    """Record the texts of every figure rendered from now on in this process into ``path``."""
    from matplotlib.backend_bases import FigureCanvasBase
    from matplotlib.text import Text

    render = FigureCanvasBase.print_figure

    def print_figure(self, *args, **kwargs):
        out = render(self, *args, **kwargs)
        texts = [t.get_text() for t in self.figure.findobj(Text) if t.get_visible() and t.get_text().strip()]
        with open(path, "a", encoding="utf-8") as f:
            f.write(json.dumps(texts, ensure_ascii=False) + "\n")
        return out

    FigureCanvasBase.print_figure = print_figure


def kernel_arguments(path):
    """The kernel's command-line arguments that run :func:`install` with ``path`` at start-up."""
    line = (f"__import__('runpy').run_path({str(Path(__file__).resolve())!r})['install']({str(path)!r})")
    return [f"--InteractiveShellApp.exec_lines={line}"]


def read(path):
    """The texts of each figure rendered, in order: a list of lists of strings."""
    p = Path(path)
    if not p.exists():
        return []
    return [json.loads(line) for line in p.read_text(encoding="utf-8").splitlines() if line.strip()]
