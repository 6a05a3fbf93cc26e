"""The course cells' captions (lelib.teach.captions): each is said by a course notebook, in the
edition's language, and a text that is not a caption is refused by name."""
import ast
import re
from pathlib import Path

import pytest

from lelib import i18n
from lelib.teach.captions import CAPTIONS, caption
from lelib.analysis.extrema import KIND_LABEL

SOURCES = sorted((Path(__file__).resolve().parents[1] / "notebooks" / "course").glob("*.md"))
CELL = re.compile(r"```\{code-cell\}[^\n]*\n(.*?)```", re.S)


def _cell_strings():
    """Every string literal of the course's code cells (their sources, notebooks/course/*.md)."""
    out = set()
    for path in SOURCES:
        for cell in CELL.findall(path.read_text(encoding="utf-8")):
            code = "\n".join(line for line in cell.splitlines() if not line.startswith("%"))
            code = re.sub(r"^---\n.*?\n---\n", "", code, flags=re.S)     # a cell's metadata block
            for node in ast.walk(ast.parse(code)):
                if isinstance(node, ast.Constant) and isinstance(node.value, str):
                    out.add(node.value)
    return out


def test_every_caption_is_written_in_a_course_cell():
    """No caption is left over: each one (but the kinds, said from lelib's results) is a string of
    some code cell of the course."""
    strings = _cell_strings()
    kinds = set(KIND_LABEL.values()) | {"revolute", "prismatic"}
    unused = sorted(c for c in CAPTIONS - kinds if c not in strings)
    assert not unused, f"captions no course cell says: {unused}"
    assert len(CAPTIONS) > 100


def test_a_caption_in_both_languages():
    text = "{drive}: largest difference to lelib.Q_D over 200 random states = {e:.2e}"
    with i18n.use("en"):
        assert caption(text, drive="drive 2", e=1.5e-14) == \
            "drive 2: largest difference to lelib.Q_D over 200 random states = 1.50e-14"
        assert caption("saddle") == "saddle"
    with i18n.use("ru"):
        assert caption(text, drive="привод 2", e=1.5e-14) == \
            "привод 2: наибольшее отличие от lelib.Q_D в 200 случайных состояниях = 1.50e-14"
        assert caption("saddle") == "седло" and caption("prismatic") == "поступательная"
        assert caption("(7): max |Q_D + Q_G + Q_F − Q_M − Q_S − Q_K| =") == \
            "(7): наибольшее |Q_D + Q_G + Q_F − Q_M − Q_S − Q_K| ="


def test_a_text_that_is_not_a_caption_is_refused():
    with pytest.raises(ValueError, match=r"caption: 'M is symmetric' is not one of the course's captions"):
        caption("M is symmetric")
    with pytest.raises(ValueError, match="caption: 3 is not"):
        caption(3)
