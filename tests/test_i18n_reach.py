"""Everything lelib says in Russian is Russian: the explorers (built, a control moved, a bad value
given), their figures, the command line (help, bad arguments, bad model files) and the checker are
driven with ``LELIB_LANG=ru`` and every text they show is searched for English words left outside
formulas, code, quoted values, names and symbols.

The scanner's own test shows that it finds an English word, so a message that is not translated
fails here by its text."""
from __future__ import annotations

import re

import pytest

from lelib import i18n

from russian_text import assert_russian, english_words   # the scanner, shared with test_notebooks


def test_the_scanner_finds_english_and_keeps_names():
    assert english_words("q2 [рад] — привод 2, m311 = `m3*l3**2`, 'paper-3dof', $Q_{D1}$") == []
    assert english_words("lelib coefficients: ошибка: drive 2 is not right") == ["drive", "is", "not", "right"]
    assert english_words("<b>Pose</b> положение") == ["Pose"]
    assert english_words("set: 'm9' — не параметр модели 'paper-3dof'; её параметры: ['m1']") == []


@pytest.fixture
def russian(monkeypatch):
    for var in ("LANGUAGE", "LC_ALL", "LC_MESSAGES", "LANG", "JPY_SESSION_NAME"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("LELIB_LANG", "ru")
    i18n.set_language(None)
    yield
    i18n.set_language(None)


# ---------------------------------------------------------------------------------------
# the explorers
# ---------------------------------------------------------------------------------------
def _widget_texts(widget):
    """Every text a widget tree shows: descriptions, HTML, the options of its dropdowns."""
    out, todo = [], [widget]
    while todo:
        w = todo.pop()
        todo.extend(getattr(w, "children", ()))
        desc = getattr(w, "description", "")
        if desc:
            out.append(("description", desc))
        if type(w).__name__ in ("HTML", "HTMLMath", "Label") and w.value:
            out.append(("html", w.value))
        for label in getattr(w, "_options_labels", ()):
            out.append(("option", label))
    return out


def _figure_texts(fig):
    from matplotlib.text import Text
    return [("figure", t.get_text()) for t in fig.findobj(Text) if t.get_text().strip()]


def _check_explorer(ex, where):
    texts = _widget_texts(ex.widget) + _figure_texts(ex.fig)
    assert len(texts) > 5
    bad = [(kind, t, english_words(t)) for kind, t in texts if english_words(t)]
    assert not bad, f"{where}: English left: {bad[:8]}"
    prose = " ".join(t for _k, t in texts)
    assert re.search("[а-яё]{4}", prose, re.I), where
    return prose


@pytest.fixture(scope="module")
def widgets_module():
    import matplotlib
    matplotlib.use("Agg")
    pytest.importorskip("ipywidgets")
    from lelib.teach import widgets
    return widgets


def test_pose_and_body_explorers_speak_russian(russian, widgets_module):
    w = widgets_module
    ex = w.PoseExplorer("paper-3dof", readout=("A", "M", "S", "K", "QG"), velocities=True)
    prose = _check_explorer(ex, "PoseExplorer")
    assert "Обобщённые координаты" in prose and "(формула 5)" in ex.table.value and "столбцы" in ex.table.value
    ex.sliders[1].value = 0.4
    _check_explorer(ex, "PoseExplorer, q2 moved")
    for kind in ("point", "rod", "tube", "sphere"):
        b = w.BodyExplorer(kind)
        prose = _check_explorer(b, f"BodyExplorer({kind})")
        assert "<b>H</b> при m = " in b.H_num.value and "кг·м²" in b.H_num.value, b.H_num.value
    assert [label for label in b.origin._options_labels] == ["центр", "начало", "конец"]


def test_coefficient_and_surface_explorers_speak_russian(russian, widgets_module):
    w = widgets_module
    ex = w.CoefficientExplorer("paper-3dof", "m11", "q3", params=("m3",))
    prose = _check_explorer(ex, "CoefficientExplorer")
    assert "в положении, заданном ползунками" in ex.readout.value and "кг·м²" in ex.readout.value
    assert "<b>Параметры</b>" in prose
    s = w.SurfaceExplorer("paper-3dof", "m311", "q2", "q3", resolution=21)
    prose = _check_explorer(s, "SurfaceExplorer")
    assert "наибольшее в области" in s.readout.value, s.readout.value
    s.y.value = "q2"                               # the same joint on both axes: said in Russian
    assert s.error == "ось x и ось y: выберите два разных сочленения"
    assert "<b>Не обновлено</b>" in s.status.value and "НЕ АКТУАЛЬНО" in s.live._veil_text.get_text()
    assert not english_words(s.status.value), s.status.value


def test_motion_explorers_speak_russian(russian, widgets_module):
    w = widgets_module
    t = w.TrajectoryExplorer("paper-3dof", samples=41)
    prose = _check_explorer(t, "TrajectoryExplorer")
    assert "пик" in t.table.value and "привод 1" in t.table.value and "Н·м" in t.table.value
    assert "разгон, затем торможение (статья)" in prose and "длительность T [с]" in prose
    a = w.AblationExplorer("paper-3dof", samples=41)
    prose = _check_explorer(a, "AblationExplorer")
    assert "касательные" in a.table.value and "кориолисовы" in a.table.value, a.table.value
    a.measure.value = "rms"
    assert "СКЗ" in a.bar_ax.get_xlabel()
    _check_explorer(a, "AblationExplorer, RMS")
    d = w.DesignExplorer("paper-3dof", samples=41)
    _check_explorer(d, "DesignExplorer")
    assert "пик базового варианта" in d.table.value


def test_explorer_errors_name_the_field_in_russian(russian, widgets_module):
    w = widgets_module
    cases = [(lambda: w.PoseExplorer("paper-3dof", q=[1, 2]), "q: ожидалось 3 конечных значений"),
             (lambda: w.PoseExplorer("paper-3dof", readout=("X",)), "readout: неизвестные ['X']"),
             (lambda: w.BodyExplorer("cube"), "kind: ожидалось одно из"),
             (lambda: w.CoefficientExplorer("paper-3dof", "m311", params=("m9",)), "params: 'm9' — не параметр"),
             (lambda: w.TrajectoryExplorer("paper-3dof", duration=-1), "duration: ожидалось положительное")]
    for make, start in cases:
        with pytest.raises(ValueError) as e:
            make()
        assert str(e.value).startswith(start), str(e.value)
        assert not english_words(str(e.value)), str(e.value)


# ---------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------
def _run(capsys, argv):
    from lelib.cli import main
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err


COMMANDS = ["coefficients", "evaluate", "export", "models", "reproduce", "grade", "release-feedback",
            "solutions", "variants"]


@pytest.mark.parametrize("argv", [["--help"]] + [[c, "--help"] for c in COMMANDS], ids=" ".join)
def test_the_help_is_russian(russian, capsys, argv):
    code, out, _err = _run(capsys, argv)
    assert code == 0
    assert out.startswith("использование: lelib"), out
    assert "показать эту справку и выйти" in out
    assert "параметры:" in out
    body = out.split("\n\n", 1)[1]             # after the usage: the description and the arguments
    for line in body.splitlines():
        if line.strip() and not line.lstrip().startswith("{"):
            # an argument's own name (``--q Q [Q ...]``, ``model``) is a name; its help is the text after it
            text = re.sub(r"^\s*(-\S+(?: [A-Z=_.\[\]]+)*(?:, )?)+\s*", " ", line)
            text = re.sub(r"^  [a-z][\w-]*(?:\s{2,}|$)", " ", text)
            assert not english_words(text), (argv, line)


def test_argparse_errors_are_russian(russian, capsys):
    cases = [([], "lelib: ошибка: нужны следующие аргументы: command"),
             (["evaluate", "planar-2r"], "lelib evaluate: ошибка: нужны следующие аргументы: --q"),
             (["evaluate", "planar-2r", "--q"], "lelib evaluate: ошибка: аргумент --q: ожидался хотя бы один "
                                                "аргумент; запишите после него n чисел, например --q -0.5,0.2,0.1"),
             (["nosuch"], "lelib: ошибка: аргумент command: недопустимый выбор: 'nosuch' (выберите из"),
             (["models", "--bogus"], "lelib: ошибка: неизвестные аргументы: --bogus")]
    for argv, start in cases:
        code, out, err = _run(capsys, argv)
        assert code == 2 and out == "", argv
        assert err.startswith(start), (argv, err)
        assert err.count("\n") == 1 and not english_words(err), (argv, err)


def test_argparse_speaks_english_again_after_a_russian_run(russian, capsys, monkeypatch):
    """The translation is lelib's own: argparse outside ``lelib.cli.main`` is left as it was."""
    import argparse
    _run(capsys, ["--help"])
    assert argparse._("usage: ") == "usage: "
    monkeypatch.setenv("LELIB_LANG", "en")
    code, out, _err = _run(capsys, ["--help"])
    assert out.startswith("usage: lelib") and "show this help message and exit" in out


def _model_file(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


def test_bad_input_of_the_command_line_is_told_in_russian(russian, capsys, tmp_path):
    link = "links:\n  - {joint: revolute, a: l1, mass: m1}\n"
    cases = [
        (["coefficients", "no-such-model-here"], "model: 'no-such-model-here' — не встроенная модель ("),
        (["coefficients", str(tmp_path / "gone.yaml")], "gone.yaml' — не встроенная модель ("),
        (["coefficients", str(tmp_path)], ": это каталог; укажите файл модели"),
        (["coefficients", _model_file(tmp_path, "bad.yaml", "links: [\n")], ": недопустимый YAML: "),
        (["coefficients", _model_file(tmp_path, "top.yaml", "colour: red\n" + link)],
         ": неизвестные поля верхнего уровня ['colour']; допустимы "),
        (["coefficients", _model_file(tmp_path, "nojoint.yaml", "links:\n  - {a: 1}\n")],
         ": звено 1: нет поля 'joint' (revolute или prismatic)"),
        (["coefficients", _model_file(tmp_path, "kind.yaml", "links:\n  - {joint: spherical}\n")],
         ": звено 1: поле 'joint': неизвестный тип сочленения 'spherical'; используйте 'revolute' или 'prismatic'"),
        (["coefficients", _model_file(tmp_path, "expr.yaml", "links:\n  - {joint: revolute, a: 'l1 +'}\n")],
         ": звено 1: поле 'a': 'l1 +' не является выражением (проверьте скобки и операции)"),
        (["coefficients", _model_file(tmp_path, "mass.yaml", "links:\n  - {joint: revolute, com: [0, 0, 0]}\n")],
         ": звено 1: нет поля 'mass' (для com/inertia нужна масса)"),
        (["coefficients", _model_file(tmp_path, "x.urdf", "<robot><link></robot>")], ": некорректный XML (строка 1, столбец 15: mismatched tag)"),
        (["coefficients", "paper-3dof", "--tip", "x"], "tip: конечное звено задаётся только для модели URDF"),
        (["evaluate", "paper-3dof", "--q", "0", "0", "0", "--set", "m9=1"], "set: 'm9' — не параметр модели"),
        (["evaluate", "paper-3dof", "--q", "0", "x", "0"], "--q: 'x' — не число"),
        (["evaluate", "paper-3dof", "--q", "0", "0"], "--q: для этой модели ожидалось 3 значения, получено 2"),
        (["evaluate", "paper-3dof", "--q", "0", "0", "0", "--set", "m3=abc"], "--set m3: 'abc' — не число"),
    ]
    for argv, part in cases:
        code, out, err = _run(capsys, argv)
        assert code == 2, (argv, out, err)
        assert err.startswith(f"lelib {argv[0]}: ошибка: ") and part in err, (argv, err)
        assert err.count("\n") == 1, err
        said = err.split(": ошибка: ", 1)[1]
        if "недопустимый YAML: " in said:       # after it, PyYAML's own words (line and column)
            said = said.split("недопустимый YAML: ")[0]
        said = re.sub(r"(столбец \d+: )[^)]*", r"\1", said)   # expat's name of the XML error
        assert not english_words(said), (argv, err)


def test_the_coefficients_listing_and_models_are_russian(russian, capsys):
    code, out, err = _run(capsys, ["coefficients", "planar-2r"])
    assert code == 0
    comments = [line for line in out.splitlines() if line.startswith("#")]
    assert comments[0].startswith("# planar-2r: все ненулевые коэффициенты")
    assert any(line.startswith("# нулевые элементы: ") for line in comments)
    assert "# звено 1 (плечо)" in comments and any(line.startswith("#   нули: ") for line in comments)
    for line in comments:
        assert not english_words(line.replace("×", " ").replace("·", " ")), line
    assert "звено 1/2" in err and not english_words(err), err
    code, out, _err = _run(capsys, ["models"])
    lines = {line.split()[0]: line for line in out.splitlines()}
    assert "Крахмалев (2012), раздел 4" in lines["paper-3dof"]
    for name in ("paper-3dof", "planar-2r", "scara", "puma560"):
        assert not english_words(lines[name].split(None, 3)[3]), lines[name]


# ---------------------------------------------------------------------------------------
# the checker
# ---------------------------------------------------------------------------------------
def test_the_checkers_feedback_is_russian(russian):
    import sympy as sp
    from lelib.teach import checker
    m2, m3, l2, l3, q2 = sp.symbols("m2 m3 l2 l3 q2", positive=True)
    q3 = sp.Symbol("q3", real=True)
    said = [checker.check("s221", m2 * q2), checker.check("s221", -m2 * q2), checker.check("s221", "m2*q2"),
            checker.check("s221", sp.Symbol("M2") * q2), checker.check("s221", m2 * q2, reveal=True),
            checker.check("m311", m3 * (l2 + q2) ** 2 + 2 * m3 * l3 * (l2 + q2) * sp.sin(q3)),
            checker.check_number(1.5, 1.0, rtol=1e-3, name="x"),
            checker.check_expression(sp.Matrix([[1, 0], [0, 2]]), sp.eye(2), name="E")]
    for res in said:
        assert_russian(res.message, "checker")


# ---------------------------------------------------------------------------------------
# argparse's messages in the catalog
# ---------------------------------------------------------------------------------------
def test_argparse_messages_are_translated_with_their_placeholders():
    """argparse formats its messages with %: a translation keeps every %(name)s, %s, %r."""
    from lelib.cli import ARGPARSE_MESSAGES
    fmt = re.compile(r"%(?:\([a-z_]+\))?[sr]")
    ru = i18n.translation("ru")
    for msg in ARGPARSE_MESSAGES:
        text = ru.gettext(msg)
        assert text != msg and re.search("[а-яё]", text), msg
        assert sorted(fmt.findall(text)) == sorted(fmt.findall(msg)), (msg, text)
