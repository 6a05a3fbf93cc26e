"""Messages in English and Russian (lelib.i18n): the catalogs are complete and consistent, the
language is chosen as documented, and a wrong answer, a figure and the command line speak Russian."""
import gettext
import io
import re
import warnings
from pathlib import Path

import pytest
import sympy as sp

from lelib import i18n
from lelib.teach import checker

ROOT = Path(__file__).resolve().parents[1]
PO = ROOT / "lelib" / "locale" / "ru" / "LC_MESSAGES" / "lelib.po"
MO = PO.with_suffix(".mo")
_PLACEHOLDER = re.compile(r"\{([^{}]*)\}")

babel = pytest.importorskip("babel", reason="Babel extracts the messages (the test extra)")
from babel.messages.extract import extract_from_dir  # noqa: E402
from babel.messages.pofile import read_po  # noqa: E402


@pytest.fixture
def english(monkeypatch):
    """No language chosen by the environment: what a user without settings gets."""
    for var in ("LELIB_LANG", "LANGUAGE", "LC_ALL", "LC_MESSAGES", "LANG", "JPY_SESSION_NAME"):
        monkeypatch.delenv(var, raising=False)
    i18n.set_language(None)
    yield
    i18n.set_language(None)


@pytest.fixture
def russian(english, monkeypatch):
    monkeypatch.setenv("LELIB_LANG", "ru")


def _source_messages():
    """Every message id written in lelib's sources (_, N_, ngettext), as Babel extracts them."""
    ids = set()
    for _file, _line, msg, _comments, _ctx in extract_from_dir(str(ROOT / "lelib")):
        ids.add(msg if isinstance(msg, str) else tuple(msg))
    return ids


def _catalog():
    with open(PO, "rb") as fh:
        return read_po(fh, locale="ru")


def test_every_message_of_the_sources_has_a_russian_translation():
    cat = _catalog()
    translated = {m.id: m for m in cat if m.id}
    ids = _source_messages()
    assert len(ids) > 200                        # the checker, widgets, figures, CLI, grader
    missing = sorted(str(i) for i in ids if i not in translated)
    assert not missing, f"messages without a Russian translation (run 'make messages'): {missing[:10]}"
    empty = sorted(str(m.id) for m in translated.values()
                   if m.fuzzy or not all(m.string if isinstance(m.string, tuple) else [m.string]))
    assert not empty, f"untranslated or fuzzy in {PO.name}: {empty[:10]}"
    unused = sorted(str(i) for i in translated if i not in ids)
    assert not unused, f"translations of messages the sources no longer have: {unused[:10]}"


def test_translations_keep_the_placeholders_of_the_original():
    cat = _catalog()
    bad = []
    for m in cat:
        if not m.id:
            continue
        originals = m.id if isinstance(m.id, tuple) else (m.id,)
        want = sorted(set(_PLACEHOLDER.findall(originals[0])) | set(_PLACEHOLDER.findall(originals[-1])))
        for s in (m.string if isinstance(m.string, tuple) else (m.string,)):
            if sorted(set(_PLACEHOLDER.findall(s))) != want:
                bad.append((m.id, s))
    assert not bad, f"placeholders differ from the original: {bad[:5]}"


def test_placeholder_check_fails_on_a_changed_placeholder(tmp_path):
    """The check above can fail: a translation with a renamed placeholder is caught."""
    text = PO.read_text(encoding="utf-8").replace('msgstr "{name} — верно."', 'msgstr "{имя} — верно."')
    assert text != PO.read_text(encoding="utf-8")
    cat = read_po(io.BytesIO(text.encode("utf-8")), locale="ru")
    m = cat["{name} is right."]
    assert _PLACEHOLDER.findall(m.string) != _PLACEHOLDER.findall(m.id)


def test_compiled_catalog_is_the_po():
    """lelib.mo (committed, installed as package data) says exactly what lelib.po says."""
    with open(MO, "rb") as fh:
        mo = gettext.GNUTranslations(fh)
    cat = _catalog()
    for m in cat:
        if not m.id:
            continue
        if isinstance(m.id, tuple):
            for n, form in ((1, 0), (3, 1), (5, 2)):
                assert mo.ngettext(m.id[0], m.id[1], n) == m.string[form], (m.id, n)
        else:
            assert mo.gettext(m.id) == m.string, f"{MO.name} is stale for {m.id!r}: run 'make messages'"


def test_package_data_installs_the_catalogs():
    text = (ROOT / "pyproject.toml").read_text()
    assert "locale/*/LC_MESSAGES/lelib.mo" in text


# ---------------------------------------------------------------------------------------
# the choice of language
# ---------------------------------------------------------------------------------------
def test_english_is_the_default(english, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert i18n.language() == "en"
    m2, q2 = sp.symbols("m2 q2", positive=True)
    assert checker.check("s221", m2 * q2).message == "s221 is not right: the sign is wrong."


@pytest.mark.parametrize("var, value, lang", [("LELIB_LANG", "ru", "ru"), ("LELIB_LANG", "en", "en"),
                                              ("LANG", "ru_RU.UTF-8", "ru"), ("LC_ALL", "ru_RU", "ru"),
                                              ("LANG", "de_DE.UTF-8", "en"), ("LANG", "C.UTF-8", "en"),
                                              ("LANGUAGE", "ru:en", "ru")])
def test_language_from_the_environment(english, tmp_path, monkeypatch, var, value, lang):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(var, value)
    assert i18n.language() == lang


def test_lelib_lang_wins_over_the_locale(english, monkeypatch):
    monkeypatch.setenv("LANG", "ru_RU.UTF-8")
    monkeypatch.setenv("LELIB_LANG", "en")
    assert i18n.language() == "en"


def test_a_bad_lelib_lang_is_named(english, monkeypatch):
    monkeypatch.setenv("LELIB_LANG", "xx")
    with pytest.warns(UserWarning, match="LELIB_LANG: expected one of en, ru, got 'xx'; speaking English"):
        assert i18n.language() == "en"
    with pytest.raises(ValueError, match="language: expected one of en, ru"):
        i18n.set_language("klingon")
    monkeypatch.delenv("LELIB_LANG")


@pytest.mark.parametrize("path, lang", [("course/ru/05-three-dof-example.ipynb", "ru"),
                                        ("/home/s/course/ru", "ru"),
                                        ("course/05-three-dof-example.ipynb", None),
                                        ("assignments/source/ps3-coefficients-ru/ps3-coefficients-ru.ipynb", "ru"),
                                        ("autograded/alice/ps3-coefficients-ru", "ru"),
                                        ("assignments/source/ps3-coefficients/ps3-coefficients.ipynb", None),
                                        ("/ru/deep/down/course", None), ("", None), (None, None)])
def test_edition_of_a_path(path, lang):
    assert i18n.edition_of(path) == lang


def test_the_russian_edition_speaks_russian(english, tmp_path, monkeypatch):
    """A kernel's working directory is its notebook's: course/ru/ chooses Russian."""
    (tmp_path / "course" / "ru").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "course" / "ru")
    assert i18n.language() == "ru"
    monkeypatch.chdir(tmp_path / "course")
    assert i18n.language() == "en"
    monkeypatch.setenv("JPY_SESSION_NAME", str(tmp_path / "course" / "ru" / "00-start-here.ipynb"))
    assert i18n.language() == "ru"


def test_set_language_and_use(english):
    assert i18n.set_language("ru") == "ru"
    assert i18n.language() == "ru"
    with i18n.use("en"):
        assert i18n.gettext("{name} is right.") == "{name} is right."
    assert i18n.gettext("{name} is right.") == "{name} — верно."


# ---------------------------------------------------------------------------------------
# Russian said where a student reads it
# ---------------------------------------------------------------------------------------
def test_a_wrong_answer_is_told_in_russian(russian):
    m2, m3, l2, l3, q2 = sp.symbols("m2 m3 l2 l3 q2", positive=True)
    q3 = sp.Symbol("q3", real=True)
    assert checker.check("s221", m2 * q2).message == "s221 — неверно: знак неверен."
    res = checker.check("m311", m3 * (l2 + q2) ** 2 + 2 * m3 * l3 * (l2 + q2) * sp.sin(q3) + m3 * l3 ** 2 * sp.cos(q3) ** 2)
    assert res.message.startswith("m311 — неверно: ") and "sin и cos перепутаны" in res.message, res.message
    assert "НЕВЕРНО" in res._repr_html_() and "**НЕВЕРНО**" in res._repr_markdown_()
    ok = checker.check("s221", -m2 * q2)
    assert ok.ok and ok.message == "s221 — верно." and "ВЕРНО" in ok._repr_html_()


def test_reveal_bad_input_and_matrix_feedback_in_russian(russian):
    m2, q2 = sp.symbols("m2 q2", positive=True)
    res = checker.check("s221", m2 * q2, reveal=True)
    assert res.message == "s221 — неверно: знак неверен. Правильный ответ: `-m2*q2`."
    assert checker.check("s221", "m2*q2").message.startswith(
        "s221: получено: строка `'m2*q2'`; ожидалось выражение sympy — запишите его без кавычек")
    bad = checker.check("s221", sp.Symbol("M2") * q2).message
    assert "не определённый в этом упражнении" in bad and "`m2`" in bad, bad
    M = sp.Matrix([[1, 0], [0, 1]])
    res = checker.check_expression(sp.Matrix([[1, 0], [0, 2]]), M, name="E")
    assert res.message.startswith("E — неверно: 1 элемент неверен — элемент (строка 2, столбец 2): "), res.message
    res = checker.check_expression(sp.Matrix([[2, 1], [1, 2]]), M, name="E")
    assert res.message.startswith("E — неверно: 4 элемента неверны — "), res.message


def test_numbers_tolerance_in_russian(russian):
    res = checker.check_number(1.5, 1.0, rtol=1e-3, name="x")
    assert res.message == "x — неверно: он не укладывается в допуск 0.1 % относительный (относительная погрешность 0.5)."
    assert checker.check_number(1.0, 1.0, digits=3, rtol=0, name="x").message == \
        "x — верно (допуск 3 значащие цифры (±0.005))."


def test_the_grader_speaks_the_assignments_edition():
    from lelib.grading.preprocessors.verifyanswers import VerifyAnswers
    v = VerifyAnswers()
    v._missing, v._language = [], "ru"
    with i18n.use("ru"):
        ok, text = v._verdict("s221", None, [])
    assert not ok and text == "s221: ответ не получен (тестовая ячейка не выполнилась так, как написана)."


def test_russian_figure_has_every_glyph(russian):
    """matplotlib's bundled DejaVu Sans has Cyrillic: a Russian-labelled figure draws with no
    missing-glyph warning (made an error here), and a glyph it lacks would be caught."""
    import matplotlib
    matplotlib.use("Agg")
    import lelib
    from lelib.analysis.trajectory import line_trajectory
    from lelib.viz.plots import coefficient_figure, new_figure

    arm = lelib.load_model("paper-3dof").numeric()
    tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), 1.5, samples=21)
    fig = coefficient_figure(arm, tr, ["m11", "m211"])
    assert fig.axes[0].get_ylabel() == "коэффициент [кг·м²]"
    assert fig.axes[0].get_xlabel() == "время t [с]"
    assert fig._suptitle.get_text() == "m11, m211 вдоль движения — paper-3dof"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig.savefig(io.BytesIO(), format="png")
        fig.savefig(io.BytesIO(), format="svg")
    probe = new_figure()
    probe.axes[0].set_title("漢字")             # not in DejaVu Sans: the warning the test relies on
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UserWarning, match="missing from font"):
            probe.savefig(io.BytesIO(), format="png")


def test_units_in_russian(russian):
    assert [i18n.unit(u) for u in ("kg·m²", "N·m", "N", "rad", "m/s", "kg·m^-1")] == \
        ["кг·м²", "Н·м", "Н", "рад", "м/с", "кг·м^-1"]
    with i18n.use("en"):
        assert i18n.unit("kg·m²") == "kg·m²"


def test_paper_figure_titles_are_the_papers_russian(russian):
    from lelib.paper import FIGURES
    assert i18n.gettext(FIGURES[12]["title"]) == "Рис. 12. Коэффициент инерции m311(q2, q3)"
    assert i18n.gettext(FIGURES[9]["title"]).startswith("Рис. 9. Усилие привода Q_D1 на участке разгона")


def test_the_command_line_speaks_russian(russian, capsys):
    from lelib.cli import main
    assert main(["coefficients", "no-such-model-here"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lelib coefficients: ошибка: "), err
    assert main(["coefficients", "planar-2r"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# planar-2r: все ненулевые коэффициенты (индексы с 1"), out
    # a count takes its Russian plural form: 3 значения (paper-3dof), 6 значений (puma560)
    assert main(["evaluate", "paper-3dof", "--q", "1"]) == 2
    assert "--q: для этой модели ожидалось 3 значения, получено 1" in capsys.readouterr().err
    assert main(["evaluate", "puma560", "--q", "1"]) == 2
    assert "--q: для этой модели ожидалось 6 значений, получено 1" in capsys.readouterr().err


def test_progress_and_hints_frame_in_russian(russian):
    from lelib.teach import progress as pg
    from lelib.teach import exercises
    ex = exercises.get("ex0.1")
    text = pg._hint_text(ex, 0)
    assert text.startswith(f"Подсказка 1 из {len(ex.hints)}: "), text
    report = pg.Report(rows=(), notebook="05", path="/x", recording=True,
                       counts={"done": 1, "tried": 2, "open": 3})
    assert str(report).splitlines()[0] == "Прогресс, блокнот 05: решено 1, начато 2, не начато 3"
    assert "<th>попытки</th>" in report._repr_html_()               # one notebook: its exercises
    assert "Выполните эту ячейку ещё раз" in report._repr_html_()


def test_progress_table_cells_in_russian(russian):
    from lelib.teach import progress as pg
    row = pg.Status(name="ex0.1", label="0.1", notebook="00-start-here", description="ρ", status="tried",
                    attempts=2, hints=1, hints_available=2)
    html = pg.Report(rows=(row,), notebook="00", path="/x", counts={"done": 0, "tried": 1, "open": 0})._repr_html_()
    assert "<td>1 из 2</td>" in html and ">начато<" in html, html


def test_the_grader_chooses_the_editions_language():
    """VerifyAnswers speaks the assignment's edition: '<a>-ru' (or a notebook marked Russian)."""
    import nbformat
    from lelib.grading.preprocessors import verifyanswers as va

    seen = {}

    def fake_super(self, nb, resources):
        seen[resources["nbgrader"]["assignment"]] = i18n.language()
        return nb, resources

    orig = va.NbGraderPreprocessor.preprocess
    orig_cells = va.cells_of
    try:
        va.NbGraderPreprocessor.preprocess = fake_super
        va.cells_of = lambda resources: {}
        for a in ("ps3-coefficients", "ps3-coefficients-ru"):
            res = {"nbgrader": {"notebook": a, "assignment": a, "student": "s"}}
            va.VerifyAnswers().preprocess(nbformat.v4.new_notebook(), res)
    finally:
        va.NbGraderPreprocessor.preprocess = orig
        va.cells_of = orig_cells
    assert seen == {"ps3-coefficients": "en", "ps3-coefficients-ru": "ru"}


# ---------------------------------------------------------------------------------------
# the exercises' own words: hints and descriptions (lelib.teach.course, lelib.teach.exercises)
# ---------------------------------------------------------------------------------------
def test_every_hint_and_description_of_the_course_is_a_message():
    """A hint or a description written as a plain string would stay English in the Russian
    edition, unseen by the catalog test above: each one must be a message id of the catalog."""
    from lelib.teach import course, exercises
    ids = {m.id for m in _catalog() if m.id}
    course_ex = course.exercises_of()
    assert {e.notebook for e in course_ex} == set(course.NOTEBOOKS)
    texts = [(e.name, t) for e in course_ex for t in (*e.hints, e.description)]
    texts += [(n, exercises.get(n).description) for n in exercises.names()]
    assert len(texts) > 120
    unmarked = [(n, t) for n, t in texts if t not in ids]
    assert not unmarked, f"hints or descriptions that are not messages (mark them N_()): {unmarked[:5]}"


@pytest.fixture
def no_record(tmp_path, monkeypatch):
    """An empty progress record and no hints given yet in this session."""
    from lelib.teach import progress as pg
    monkeypatch.setenv("LELIB_DATA_DIR", str(tmp_path))
    monkeypatch.setattr(pg, "_session_hints", {})
    return pg


def test_a_hint_of_notebook_06_in_russian_and_in_english(russian, no_record):
    res = checker.check("ex6.1", 1.0, hint=True)
    assert not res.ok and res.message.startswith("ex6.1 — неверно"), res.message
    assert res.message.endswith("Подсказка 1 из 2: Скорость точки равна ṡ, умноженной на длину прямой, "
                                "`np.linalg.norm(np.subtract(end, start))`."), res.message
    res = checker.check("ex6.1", 1.0, hint=True)
    assert "Подсказка 2 из 2: ṡ наибольшая при t = T/2, где ṡ_max = 2/T." in res.message, res.message
    assert res.message.endswith("(Это была последняя подсказка; `check(…, reveal=True)` показывает ответ.)")
    no_record._session_hints.clear()
    with i18n.use("en"):
        res = checker.check("ex6.1", 1.0, hint=True)
    assert res.message.endswith("Hint 1 of 2: The speed of the point is ṡ times the length of the line, "
                                "`np.linalg.norm(np.subtract(end, start))`."), res.message
    assert not re.search("[а-яё]", res.message, re.I)


def test_the_progress_rows_of_notebook_08_in_russian_and_in_english(russian, no_record):
    import lelib
    report = lelib.progress("08")
    rows = str(report).splitlines()
    assert rows[0] == "Прогресс, блокнот 08-extremum-analysis: решено 0, начато 0, не начато 3", rows[0]
    row = next(r for r in rows if r.startswith("8.3 "))
    assert "ex8.3" in row and "не начато" in row, row
    assert row.endswith("род критической точки s31 при q2 = −l2 − l3, q3 = 0"), row
    assert next(r for r in rows if r.startswith("8.2 ")).endswith(
        "q2* в точке минимума m11 (m2 = 4, m3 = 2, l2 = 0.3, l3 = 0.25)")
    html = report._repr_html_()
    assert "<th>что найти</th>" in html and "<td>род критической точки s31 при q2 = −l2 − l3, q3 = 0</td>" in html
    with i18n.use("en"):
        rows = str(lelib.progress("08")).splitlines()
        html = lelib.progress("08")._repr_html_()
    row = next(r for r in rows if r.startswith("8.3 "))
    assert row.endswith("kind of s31's critical point at q2 = −l2 − l3, q3 = 0") and " open " in row, row
    assert "<th>what it asks</th>" in html and "<td>kind of s31&#x27;s critical point at q2 = −l2 − l3, q3 = 0</td>" in html
    assert not re.search("[а-яё]", "\n".join(rows) + html, re.I)


def test_a_coefficient_of_05_says_what_it_means_in_both_languages(russian, no_record):
    import lelib
    row = next(r for r in str(lelib.progress("05")).splitlines() if r.startswith("m111 "))
    assert row.endswith("момент инерции тонкостенной трубы (звено 1) относительно оси 1"), row
    with i18n.use("en"):
        row = next(r for r in str(lelib.progress("05")).splitlines() if r.startswith("m111 "))
    assert row.endswith("moment of inertia of the tube (link 1) about axis 1"), row


# -- the drill (lelib.practice): problem text, question, feedback, summary -------------------
def test_the_drills_problem_text_and_question_in_russian_and_in_english(russian):
    from lelib.teach.practice import practice
    p = practice("paper", 1, seed=21, log=None)
    text, question = p.text(), p.question
    assert text.startswith("### Манипулятор для тренировки — манипулятор R–P–R (структура статьи, "
                           "раздел 4)\n\nКолонна, вращающаяся вокруг вертикальной оси"), text[:300]
    for line in ("* Пара 2 (поступательная, звено — ползун) перемещается на $q_2$ вдоль горизонтальной "
                 "оси $x_1$ на высоте $l_1$",
                 "* Звено 1 (колонна): тонкостенная труба массой $m_{1}$, радиусом $R_{1}$ и длиной "
                 "$l_{1}$; её ось совпадает с осью пары, система координат — у нижнего торца ($m_{1} = "
                 "4$ кг, $R_{1} = \\tfrac{1}{10}$ м, $l_{1} = \\tfrac{1}{4}$ м).",
                 "**Ваши значения.** $l_{1} = \\tfrac{1}{4}$ м",
                 "* `m323` — вклад звена 3 в $M_{23}$ (формула 2) [кг·м]",
                 "(семейство `paper`, сложность 1): `lelib.practice('paper', 1, seed=21)` снова даёт "
                 "этот манипулятор."):
        assert line in text, (line, text)
    assert question == "Задание 1 из 7: `m111` — вклад звена 1 в $M_{11}$ (формула 2) [кг·м²]"
    # the words of every structure and body of the family, with no English left
    from lelib.teach.variants import draw
    for seed, fam in ((3, "rrr"), (3, "scara"), (3, "rrp"), (5, "three-dof"), (8, "any")):
        body = draw(seed, fam, 3).text()
        assert "**Требуется найти.**" in body and "Ускорение свободного падения" in body
        english = re.findall(r"\b(?:the|of|along|about|turns|slides|mass|link|joint|frame|"
                             r"multiplying|equation|gravity|part)\b", re.sub(r"`[^`]*`|\$[^$]*\$", "", body))
        assert not english, (fam, english, body)
    with i18n.use("en"):
        p = practice("paper", 1, seed=21, log=None)
        assert p.text().startswith("### Practice arm — R–P–R arm (the paper's structure, section 4)\n\n"
                                   "A column turning about the vertical axis")
        assert ("* Link 1, the column: a thin-walled tube of mass $m_{1}$, radius $R_{1}$ and length "
                "$l_{1}$, its axis on the joint axis, its frame at its lower end ($m_{1} = 4$ kg"
                in p.text())
        assert p.question == "Item 1 of 7: `m111` — link 1's part of $M_{11}$ (eq. 2) [kg·m²]"
        assert not re.search("[а-яё]", p.text() + p.question, re.I)


def test_the_drills_feedback_and_summary_in_russian_with_its_plural_forms(russian):
    from lelib.teach.practice import PracticeSummary, practice
    p = practice("paper", 1, seed=21, log=None)
    m3, l3 = sp.symbols("m3 l3", positive=True)
    res = p.check("m333", m3 * l3 ** 2)            # m3 = 4 kg, l3 = 1/2 m: the reference is 1
    assert not res.ok and res.message == (
        "m333 пока неверно: ответ записан через l3, m3, а у вашего манипулятора это числа (l3 = 1/2, "
        "m3 = 4); запишите его с числами — если их подставить, ответ верен."), res.message
    assert p.answer(p.variant.reference("m111")).ok
    assert str(p.progress()) == ("1 верный ответ из 2, выполнено 1 задание, пройдено 0 манипуляторов "
                                 "из 1 (m: 1/2)")
    assert repr(p).endswith("; выполнено 1/7)")
    # the three Russian forms: 1, 2–4, 5–20 (and 21 like 1, 12 like 5)
    s = PracticeSummary(attempts=30, right=22, items_done=5, arms=21, arms_completed=21)
    assert str(s) == "22 верных ответа из 30, выполнено 5 заданий, пройден 21 манипулятор из 21"
    s = PracticeSummary(attempts=12, right=12, items_done=3, arms=3, arms_completed=2)
    assert str(s) == "12 верных ответов из 12, выполнено 3 задания, пройдено 2 манипулятора из 3"
    while not p.finished:
        p.answer(p.variant.reference(p.current))
    assert p.question == ("Все 7 заданий манипулятора 9dfc1b44 выполнены. p = p.new() выбирает "
                          "другой манипулятор.").replace("9dfc1b44", p.variant.arm_id)
    with i18n.use("en"):
        assert str(s) == "12 of 12 answers right, 3 items done, 2 of 3 arms completed"
        assert p.question == f"All 7 items of arm {p.variant.arm_id} are done. p = p.new() draws another arm."
        res = p.check("m333", m3 * l3 ** 2)
        assert res.message.startswith("m333 is not right yet: it is written with l3, m3, which your "
                                      "arm gives as numbers (l3 = 1/2, m3 = 4)"), res.message


def test_the_effects_and_drives_are_named_in_the_readers_language(russian):
    """The words the shared code cells of 06–11 print and plot (lelib.notation): the paper's
    Russian names of the inertial forces, the drives, joints and links."""
    from lelib.notation import drive_name, effect_name, effect_names, joint_name, link_name, time_label
    assert effect_names() == {"QM": "касательные", "QS": "центробежные", "QK": "кориолисовы",
                              "QG": "сила тяжести"}
    assert (effect_name("QF"), drive_name(2), joint_name(3), link_name(4), time_label()) == (
        "внешние нагрузки", "привод 2", "пара 3", "звено 4", "время t [с]")
    with i18n.use("en"):
        assert effect_names(("QK", "QM")) == {"QK": "Coriolis", "QM": "tangential"}
        assert (drive_name(2), joint_name(3), link_name(4), time_label()) == (
            "drive 2", "joint 3", "link 4", "time t [s]")
    with pytest.raises(ValueError, match="effect: ожидалось одно из QM, QS, QK, QG, QF, получено 'QX'"):
        effect_name("QX")
    with i18n.use("en"), pytest.raises(ValueError, match="effect: expected one of QM, QS, QK, QG, QF, got 'QX'"):
        effect_name("QX")
