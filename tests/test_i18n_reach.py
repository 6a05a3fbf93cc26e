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
    # an indexed or called field is the field too, and only the field
    assert english_words("specs['x']: 'drive' — номер сочленения") == []
    assert english_words("drive(t, q, qd): values must be finite") == ["be", "finite", "must", "values"]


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
    cases = [(lambda: w.PoseExplorer("paper-3dof", q=[1, 2]), "q: ожидалось 3 конечных значения"),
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


# ---------------------------------------------------------------------------------------
# the commands' output: progress, summaries, listings, one-line errors
# ---------------------------------------------------------------------------------------
def _one_russian_line(err, start, where):
    """One line that starts with ``start``, Russian after the command's ``ошибка:`` (the field the
    message begins with is a name)."""
    assert err.startswith(start), (where, err)
    assert err.count("\n") == 1, (where, err)
    assert_russian(err.split(": ошибка: ", 1)[-1], where)


def test_reproduce_speaks_russian_progress_summary_and_errors(russian, capsys, tmp_path, monkeypatch):
    import json
    import sys
    small = tmp_path / "small.json"          # the whole study, on a coarse grid: seconds
    small.write_text(json.dumps({"samples": 9, "surface": {"resolution": 3}, "extrema": {"grid": 3},
                                 "formats": ["svg"], "dpi": 20}), encoding="utf-8")
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)      # progress lines: only on a terminal
    code, out, err = _run(capsys, ["reproduce", "--out", str(tmp_path / "o"), "--params", str(small)])
    assert code == 0, err
    assert re.fullmatch(r"lelib reproduce: записано 14 файлов в \S+ \(\d+(\.\d+)? с\)\n", out), out
    lines = err.splitlines()
    assert len(lines) == 17 and lines[0].startswith("[ 1/17]") and " с  траектория: 9 отсчётов, прямая, " in lines[0]
    assert lines[2].endswith("критические точки m311, m11, s31, k12"), lines[2]
    assert any(line.endswith("fig12: Рис. 12. Коэффициент инерции m311(q2, q3)") for line in lines), err
    for line in lines:
        assert_russian(line, "reproduce progress")
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    report = json.loads((tmp_path / "o" / "report.json").read_text(encoding="utf-8"))
    assert report["figures"]["fig12"]["title"] == "Fig. 12. Inertia coefficient m311(q2, q3)"   # the data: English

    def bad(argv, start):
        code, out, err = _run(capsys, ["reproduce", "--out", str(tmp_path / "o")] + argv)
        assert code == 2 and out == "", (argv, out)
        assert err.startswith("lelib reproduce: ошибка: " + start) and err.count("\n") == 1, (argv, err)
        # the keys a mapping allows are names: the listing after "допустимы:" is not scanned
        assert_russian(err.split(": ошибка: ", 1)[1].split("здесь допустимы: ")[0], argv)

    params = tmp_path / "p.json"

    def with_params(text, start):
        params.write_text(text, encoding="utf-8")
        bad(["--params", str(params)], start)

    bad(["--params", str(tmp_path / "none.json")], "--params: файла ")
    bad(["--model", "planar-2r"], "--model: для встроенной модели 'planar-2r' нет исследования; исследования: ")
    bad(["--model", "no-such"], "--model: 'no-such' — не исследование (paper-3dof, ur5) и не существующий файл модели")
    with_params('{"speed": 3}', "params: неизвестный ключ 'speed'; здесь допустимы: ")
    with_params('{"line": 3}', "params: 'line' должен быть отображением вида ")
    with_params('{"formats": ["gif"]}', "params: 'formats' — список из 'png', 'svg', 'pdf'; получено ['gif']")
    with_params('{"samples": 1}', "params: 'samples' — целое число >= 2, получено 1")
    with_params('{"surface": {"q4": [0, 1]}}', "params: неизвестный ключ 'surface.q4'; здесь допустимы: ")
    with_params('{"surface": {"q2": [0, 1, 2]}}', "params: 'surface.q2' — пара [от, до] или одно значение")
    with_params('{"surface": {"q2": 0.5}}', "params: в 'surface' нужны ровно два сочленения с диапазоном [от, до], "
                                            "получено ['q3']")
    with_params("[1, 2]", "--params: ")
    (tmp_path / "file").write_text("x", encoding="utf-8")
    code, _out, err = _run(capsys, ["reproduce", "--out", str(tmp_path / "file")])
    assert code == 2 and ": — файл, а не каталог" not in err and "— файл, а не каталог" in err, err
    assert_russian(err, "reproduce --out file")


@pytest.mark.parametrize("n, form", [(1, "с 1 сочленением"), (3, "с 3 сочленениями"), (6, "с 6 сочленениями")])
def test_the_surfaces_joints_take_the_plural_form(russian, n, form):
    """``surface`` names a joint the study's arm does not have (a study's own defaults, changed in code)."""
    from lelib.reproduce import _surface_box
    with pytest.raises(ValueError) as e:
        _surface_box({f"q{n + 1}": [0, 1], "q1": [0, 1]}, n)
    assert str(e.value) == f"params: 'surface.q{n + 1}' — не сочленение этой модели {form}; используйте q1 … q{n}"
    assert_russian(str(e.value), "surface")


def test_reproduce_speaks_english_by_default(capsys, tmp_path, monkeypatch):
    for var in ("LELIB_LANG", "LANGUAGE", "LC_ALL", "LC_MESSAGES", "LANG", "JPY_SESSION_NAME"):
        monkeypatch.delenv(var, raising=False)
    i18n.set_language(None)
    code, out, err = _run(capsys, ["reproduce", "--out", str(tmp_path / "o"), "--model", "planar-2r"])
    assert code == 2 and err.startswith("lelib reproduce: error: --model: the built-in model 'planar-2r' has no study")


def _lelib(*args, env=None, cwd=None, timeout=300):
    import os
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "lelib", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, cwd=cwd, timeout=timeout)


@pytest.fixture
def ru_course(tmp_path, monkeypatch):
    """A copy of the course directory (sources, configuration) with its own secret, an empty
    exchange and a gradebook of two students; the commands run in Russian."""
    import os
    import shutil
    import sys
    from pathlib import Path
    from nbgrader.api import Gradebook
    from lelib.grading import variantplan
    root = Path(__file__).resolve().parents[1]
    c = tmp_path / "course"
    shutil.copytree(root / "assignments", c, ignore=shutil.ignore_patterns(
        "gradebook.db", "release", "submitted", "autograded", "feedback", "*-ru"))
    secret, exchange = tmp_path / "secret", tmp_path / "exchange"
    exchange.mkdir()
    os.chmod(exchange, 0o777)
    env = dict(LELIB_LANG="ru", LELIB_COURSE_SECRET_FILE=str(secret), LELIB_EXCHANGE=str(exchange),
               PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    monkeypatch.delenv("LELIB_VARIANTS", raising=False)
    variantplan.new_secret(secret)
    with Gradebook(f"sqlite:///{c / 'gradebook.db'}") as gb:
        for s in ("ada", "bob"):
            gb.add_student(s)
    return c, env, tmp_path


def test_variants_listing_and_errors_are_russian(ru_course):
    c, env, tmp = ru_course
    r = _lelib("variants", "ps3-coefficients", "--course-dir", str(c), env=env)
    assert r.returncode == 0, r.stderr
    head, *rows = r.stdout.splitlines()
    assert head.startswith("# ps3-coefficients (lelib): варианты включены, семейство ps3-coefficients, с оценкой; 2 студента"), head
    assert_russian(head, "variants header")
    assert [row.split()[0] for row in rows] == ["ada", "bob"]
    r = _lelib("variants", "ps3-coefficients", "--course-dir", str(c), env=dict(env, LELIB_VARIANTS="off"))
    assert "варианты выключены, у всех манипулятор статьи, " in r.stdout.splitlines()[0], r.stdout
    r = _lelib("variants", "--course-dir", str(c), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib variants: ошибка: укажите ASSIGNMENT (например, lelib variants ", "no assignment")
    r = _lelib("variants", "ps3-coefficients", "--course-dir", str(tmp), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib variants: ошибка: --course-dir: в ", "no config")
    r = _lelib("variants", "--new-secret", "--course-dir", str(c), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib variants: ошибка: секрет курса: ", "secret exists")
    assert "уже есть; от него зависят манипуляторы группы" in r.stderr


def test_solutions_listing_check_and_errors_are_russian(ru_course):
    c, env, tmp = ru_course
    out = tmp / "solutions"
    r = _lelib("solutions", "--course-dir", str(c), "--out", str(out), env=env)
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 5                       # one path per assignment
    r = _lelib("solutions", "--course-dir", str(c), "--out", str(out), "--check", env=env)
    assert r.returncode == 0 and r.stdout == "решения актуальны\n", (r.stdout, r.stderr)
    (out / "ps1-transforms.ipynb").unlink()
    r = _lelib("solutions", "--course-dir", str(c), "--out", str(out), "--check", env=env)
    assert r.returncode == 1
    _one_russian_line(r.stderr, "lelib solutions: устарели: ps1-transforms — выполните 'lelib solutions'", "stale")
    r = _lelib("solutions", "--course-dir", str(tmp), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib solutions: ошибка: --course-dir: в ", "no sources")
    r = _lelib("solutions", "--student", "ada", "--check", "--course-dir", str(c), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib solutions: ошибка: --check и --student: ", "check and student")
    r = _lelib("solutions", "--student", "ada", "--assignment", "ps9", "--course-dir", str(c), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib solutions: ошибка: --assignment: ps9 нет среди ps1-transforms, ", "unknown")


def test_release_feedback_listing_summary_and_errors_are_russian(ru_course):
    """No submission is graded here (that needs sandboxed kernels): the plan of who gets what —
    a student who submitted but was not graded, one who never submitted — and the summary."""
    from nbgrader.api import Gradebook
    c, env, tmp = ru_course
    A = "ps3-coefficients"
    r = _lelib("release-feedback", A, "--course-dir", str(c), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, f"lelib release-feedback: ошибка: задания '{A}' нет в журнале оценок ", "no assignment")
    with Gradebook(f"sqlite:///{c / 'gradebook.db'}") as gb:
        gb.add_assignment(A)
    (c / "submitted" / "ada" / A).mkdir(parents=True)           # handed in, never graded
    r = _lelib("release-feedback", A, "--course-dir", str(c), env=env)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert re.fullmatch(r"ada\s+пропущен\s+не проверена; сначала выполните lelib grade ps3-coefficients", lines[0]), lines
    assert lines[1] == (f"lelib release-feedback {A}: выпущено 0, вручить 0, задержано 0, не проверено 1, "
                        "с ошибкой 0"), lines
    for line in lines:                       # a student's id is a name
        assert_russian(line.removeprefix("ada "), "release-feedback")
    r = _lelib("release-feedback", A, "--course-dir", str(c), "--student", "st9", env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib release-feedback: ошибка: --student: st9 нет в журнале оценок", "unknown student")
    r = _lelib("release-feedback", A, "--course-dir", str(c), env=dict(env, LELIB_EXCHANGE=str(tmp / "none")))
    assert r.returncode == 2
    _one_russian_line(r.stderr, f"lelib release-feedback: ошибка: каталога обмена nbgrader {tmp / 'none'} нет: "
                                "создайте его (`sudo mkdir -p ", "no exchange")


def test_grade_bad_input_is_told_in_russian(ru_course):
    """Every path that stops before a submission runs (no kernel is started)."""
    c, env, tmp = ru_course
    A = "ps3-coefficients"
    cases = [(["--course-dir", str(tmp / "nope")], f"--course-dir: {tmp / 'nope'} — не каталог"),
             (["--workers", "0"], "--workers: нужно не меньше 1"),
             (["--timeout", "0"], "--timeout: нужно положительное число секунд")]
    for args, part in cases:
        r = _lelib("grade", A, "--course-dir", str(c), *args, env=env)
        assert r.returncode == 2, (args, r.stderr)
        _one_russian_line(r.stderr, "lelib grade: ошибка: " + part, args)
    r = _lelib("grade", "ps3 coefficients", "--course-dir", str(c), env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib grade: ошибка: assignment: ожидался идентификатор задания", "bad id")
    empty = tmp / "empty"
    empty.mkdir()
    r = _lelib("grade", A, "--course-dir", str(empty), "--no-sandbox", env=env)
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib grade: ошибка: журнал оценок: ", "no gradebook")
    assert f"gradebook.db не существует; сначала выполните 'nbgrader generate_assignment {A}' в " in r.stderr
    # without bubblewrap on the PATH: the sandbox's reason and what to do, in Russian
    r = _lelib("grade", A, "--course-dir", str(c), env=dict(env, PATH=str(tmp / "no-bin")))
    assert r.returncode == 2
    _one_russian_line(r.stderr, "lelib grade: ошибка: нет песочницы для кода работ: ", "no sandbox")
    assert "установите bubblewrap" in r.stderr or "нужен root" in r.stderr


def test_the_graders_summary_words_are_russian(russian):
    """The lines `lelib grade` prints per submission and at the end (driven by the run itself in
    tests/test_grading_pipeline.py, in English), said in Russian: counts in their plural forms."""
    import io
    from lelib.grading.grader import CellNotes, GradeReport, StudentResult, _progress, _summary
    notes = CellNotes(restored=("a", "b", "c"), ignored=("x",))
    assert notes.text() == "восстановлено 3 ячейки, проигнорировано 1"
    assert CellNotes(ignored=("x",)).text() == "проигнорирована 1 ячейка"
    assert CellNotes(unverifiable=tuple("abcdef")).text() == "не удалось проверить 6 ячеек"
    rep = GradeReport("ps3-coefficients", seconds=12.3)
    rep.results = {"ada": StudentResult("ada", "graded", 15, 17, seconds=4.2, cells=notes),
                   "bob": StudentResult("bob", "failed", message="превышен предел времени 9 с на работу"),
                   "eve": StudentResult("eve", "skipped", message="уже проверена автоматически (используйте --force)")}
    out = io.StringIO()
    for k, r in enumerate(rep.results.values(), 1):
        if r.status != "skipped":
            _progress(out, k, 2, r)
    _summary(out, rep)
    lines = out.getvalue().splitlines()
    assert lines[0].endswith("15 / 17     (4.2 с)  восстановлено 3 ячейки, проигнорировано 1"), lines[0]
    assert "bob              ОШИБКА: превышен предел" in lines[1]
    assert lines[2] == "готово за 12.3 с: проверено 1, пропущено 1, с ошибкой 1"
    assert lines[3] == "ячейки, принятые не в сданном виде: восстановлено 3 ячейки, проигнорировано 1 —"
    assert lines[4] == "  ada: восстановлены a, b, c; проигнорированы x"
    assert lines[5].endswith("— в журнале оценок для этого студента ничего не изменено")
    for line in lines:                       # a student's id is a name
        assert_russian(re.sub(r"\b(ada|bob)\b", " ", line), "grade summary")


# ---------------------------------------------------------------------------------------
# the library's detailed errors: URDF, bodies, arrays
# ---------------------------------------------------------------------------------------
def _urdf(body):
    return f'<robot name="r">{body}</robot>'


_LINKS = '<link name="a"/><link name="b"/>'


def _j(name="j1", kind="revolute", parent="a", child="b", extra=""):
    return f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{extra}</joint>'


def _inertial(mass='<mass value="1"/>', inertia='<inertia ixx="1" iyy="1" izz="1" ixy="0" iyz="0" ixz="0"/>'):
    return f"<inertial>{mass}{inertia}</inertial>"


URDF_CASES = [
    (_urdf('<link/>'), "у <link> нет атрибута 'name'; дайте имя каждому звену"),
    (_urdf('<link name="a"/><link name="a"/>'), "два звена названы 'a'; имена звеньев должны быть уникальными"),
    (_urdf(_LINKS + '<joint type="fixed"/>'), "у <joint> нет атрибута 'name'"),
    (_urdf(_LINKS + _j() + _j()), "два сочленения названы 'j1'"),
    (_urdf(_LINKS + _j(kind="ball")), "сочленение 'j1': тип 'ball' — не тип сочленения URDF; используйте один из: "),
    (_urdf(_LINKS + '<joint name="j1" type="revolute"><child link="b"/></joint>'),
     "сочленение 'j1': нет <parent link=\"...\"/>; назовите родительское звено"),
    (_urdf(_LINKS + _j(extra='<axis xyz="0 0 0"/>')),
     "атрибут 'xyz': ось не может быть нулевой; запишите направление, например <axis xyz=\"0 0 1\"/>"),
    (_urdf(_LINKS + _j(extra='<axis xyz="0 0"/>')), "атрибут 'xyz'='0 0': ожидалось 3 числа через пробел, получено 2"),
    (_urdf(_LINKS + _j(extra='<origin xyz="0 0 abc"/>')), "<origin>: атрибут 'xyz': 'abc' — не число"),
    (_urdf(_LINKS + _j(parent="c")), "сочленение 'j1': родительское звено 'c' — не <link> робота"),
    (_urdf(_LINKS + _j(child="a")), "сочленение 'j1' соединяет звено 'a' с самим собой (замкнутый контур)"),
    (_urdf(_LINKS + '<link name="c"/>' + _j() + _j("j2", child="b", parent="c")),
     "звено 'b' — дочернее у сочленений 'j1' и 'j2' (замкнутый контур)"),
    (_urdf(_LINKS + '<link name="c"/>' + _j()), "у звеньев 'a', 'c' нет родительского сочленения"),
    (_urdf(_LINKS + _j(kind="fixed")), "у робота нет сочленений revolute, continuous или prismatic"),
    (_urdf('<link name="a"/><link name="b">' + _inertial(mass="") + '</link>' + _j()),
     "звено 'b' <inertial>: нет <mass value=\"...\"/>"),
    (_urdf('<link name="a"/><link name="b">' + _inertial(inertia="") + '</link>' + _j()), "звено 'b' <inertial>: нет <inertia "),
    (_urdf('<link name="a"/><link name="b">' + _inertial('<mass value="1 2"/>') + '</link>' + _j()),
     "<mass>: атрибут 'value'='1 2': ожидалось 1 число через пробел, получено 2"),
    (_urdf('<link name="a"/><link name="b">' + _inertial('<mass/>') + '</link>' + _j()),
     "<mass>: нет атрибута 'value'; запишите 1 число, например `value=\"0\"`"),
    (_urdf('<link name="a"/><link name="b">' + _inertial() * 3 + '</link>' + _j()),
     "звено 'b' <inertial>: 3 элемента <inertial>; у звена не больше одного"),
    (_urdf('<link name="a"/><link name="b">' + _inertial('<mass value="-1"/>') + '</link>' + _j()),
     "<inertial>: масса должна быть > 0, получено -1 (передайте check=False, чтобы прочитать числа файла как есть)"),
    (_urdf('<link name="a"/><link name="b">' + _inertial(inertia='<inertia ixx="1" iyy="1" izz="5" ixy="0" iyz="0" '
                                                                 'ixz="0"/>') + '</link>' + _j()),
     "невозможная инерция: главные моменты [1.0, 1.0, 5.0] нарушают неравенство треугольника"),
    (_urdf('<link name="a"/><link name="b"/><link name="c"/>' + _j() + _j("j2", child="c")),
     "цепей из 1 подвижного сочленения — 2, они кончаются в 'b', 'c'; выберите одну через tip= (--tip) или "
     "звено, где они расходятся, 'a'"),
]


@pytest.mark.parametrize("text, part", URDF_CASES, ids=[c[1][:40] for c in URDF_CASES])
def test_urdf_errors_are_russian(russian, text, part):
    from lelib.urdf import URDFError, read_urdf
    with pytest.raises(URDFError) as e:
        read_urdf(text)
    said = str(e.value)
    assert said.startswith("<urdf string>: ") and part in said, said
    assert_russian(said, "URDF")


def test_to_urdf_and_the_ur5_description_are_russian(russian, capsys):
    import warnings
    import lelib
    from lelib.urdf import to_urdf
    with pytest.raises(ValueError) as e:
        to_urdf(lelib.load_model("planar-2r"))
    assert str(e.value).startswith("модель 'planar-2r': у параметров ['g', 'l1', 'l2', 'm1', 'm2'] нет значений")
    assert_russian(str(e.value), "to_urdf")
    arm = lelib.load_model("planar-2r").numeric().with_gravity((0, -9.81, 0))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        to_urdf(arm)
    assert len(caught) == 1 and str(caught[0].message).startswith("модель 'planar-2r': тяготение (0, -9.81, 0)")
    assert_russian(str(caught[0].message), "to_urdf warning")
    code, out, _err = _run(capsys, ["models"])
    line = next(line for line in out.splitlines() if line.startswith("ur5 "))
    assert "URDF из example-robot-data: цепь 'world' → 'wrist_3_link', сочленения shoulder_pan_joint" in line, line
    assert_russian(line.split(None, 3)[3], "ur5 description")


def _n_joint_model(n):
    """An arm of n revolute joints (a model file's model: plain rods)."""
    import lelib
    return lelib.load_model("planar-2r") if n == 2 else lelib.Model(
        [lelib.Link.dh(a=1, alpha=0, d=0, body=lelib.bodies.point_mass(1, (1, 0, 0))) for _ in range(n)])


@pytest.mark.parametrize("n, form", [(1, "1 значение"), (3, "3 значения"), (6, "6 значений")])
def test_counts_take_the_russian_plural_form(russian, n, form):
    """ 1 значение, 3 значения, 6 значений — in every message that counts."""
    import numpy as np
    import lelib
    from lelib.modelfile import ModelFileError, read_model_file
    arm = _n_joint_model(n)
    wrong = [0.0] * (n + 1)
    msgs = []
    for call in (lambda: lelib.M(arm, np.zeros((2, n + 1))),            # numeric: a batch of the wrong width
                 lambda: lelib.kinetostatics(arm, [0] * n, qd=wrong),   # symbolic path at numbers
                 lambda: lelib.M(arm, wrong)):
        with pytest.raises((ValueError, TypeError)) as e:
            call()
        msgs.append(str(e.value))
    with pytest.raises(TypeError) as e:
        lelib.M(arm, "q")
    msgs.append(str(e.value))
    for m in msgs:
        assert form in m, (n, m)
        assert_russian(m, f"n={n}")
    plural = {1: "конечное значение обобщённой координаты", 3: "конечных значения обобщённых координат",
              6: "конечных значений обобщённых координат"}[n]
    assert plural in i18n.ngettext("q: expected {n} finite joint value for model {model}, got {q}",
                                   "q: expected {n} finite joint values for model {model}, got {q}", n)
    with pytest.raises(ModelFileError) as e:                  # a model file's vector: com has 3
        import tempfile, os
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "m.yaml")
            with open(p, "w", encoding="utf-8") as fh:
                fh.write("links:\n  - {joint: revolute, mass: 1, com: [0, 0]}\n")
            read_model_file(p)
    assert "ожидалось 3 значения, получено 2" in str(e.value), str(e.value)


def test_bodies_and_arrays_errors_are_russian(russian):
    import numpy as np
    import sympy as sp
    import lelib
    from lelib import bodies
    from lelib._validate import as_q, check_index, check_joints
    arm = lelib.load_model("paper-3dof").numeric()
    m = sp.Symbol("m")
    cases = [
        (lambda: bodies.Body.from_inertia(-1), "тело: масса должна быть > 0, получено -1"),
        (lambda: bodies.Body.from_inertia(1, com=(0, 0)), "com: ожидалось 3 компоненты [x, y, z], получено 2"),
        (lambda: bodies.Body.from_inertia(1, inertia=(1, 2)), "inertia: ожидалась матрица 3×3 или [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]"),
        (lambda: bodies.Body.from_inertia(1, inertia=(1, 1, 5, 0, 0, 0)), "тело: невозможная инерция"),
        (lambda: bodies.Body.from_inertia(1, inertia=(1, 1, -1, 0, 0, 0)), "тело: тензор инерции относительно центра масс"),
        (lambda: bodies.Body.from_pseudo_inertia(np.eye(3)), "pseudo_inertia: ожидалась матрица 4×4, получена форма (3, 3)"),
        (lambda: bodies.Body.from_pseudo_inertia(np.array([[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])),
         "тело: псевдоинерция должна быть симметричной (H = Hᵀ); H[1,2] = 2, а H[2,1] = 0"),
        (lambda: bodies.thin_tube(m, 1, 1).subs({m: -2}), "тонкостенная труба: масса должна быть > 0, получено -2"),
        (lambda: bodies.slender_rod(1, 1, axis=(sp.sqrt(2) / 2, sp.sqrt(2) / 2, 0)),
         "axis: примитивы направлены вдоль x, y или z"),
        (lambda: bodies.slender_rod(1, 1, axis=(1, 1, 0)), "axis: ось [1, 1, 0] — не единичный вектор (норма 1.41421)"),
        (lambda: bodies.slender_rod(1, 1, origin="middle"), "origin: ожидалось 'center', 'start' или 'end', получено 'middle'"),
        (lambda: bodies.inertia_from_pseudo(sp.diag(1, 0, 0, 0)), "pseudo_inertia: нулевая масса при ненулевых моментах"),
        (lambda: lelib.M(arm, np.full(3, np.nan)), "q: значения должны быть конечными; q[0, 0] = nan"),
        (lambda: lelib.M(arm, np.zeros((0, 3))), "q: пустой пакет (0 конфигураций)"),
        (lambda: lelib.M(arm, np.zeros((2, 2, 3))), "q: ожидалась форма (3,) или (N, 3), получена (2, 2, 3)"),
        (lambda: lelib.M(arm, np.array(["a", "b", "c"])), "q: элемент 1 — 'a'; используйте числа или символы sympy (model.q)"),
        (lambda: as_q(arm, np.array(["a", "b", "c"])), "q: ожидались вещественные числа формы (3,) или (N, 3), получено ndarray типа <U1"),
        (lambda: lelib.M(lelib.load_model("paper-3dof"), [True, 0, 0]), "q: элемент 1 — True; используйте числа или символы sympy"),
        (lambda: lelib.M(lelib.load_model("paper-3dof"), [[0, 0, 0], [1, 1, 1]]),
         "q: ожидалось 3 значения обобщённых координат (одна конфигурация), получены вложенные последовательности; "
         "для пакета (N, n) конфигураций нужна числовая модель"),
        (lambda: lelib.kinetostatics(arm, np.zeros((4, 3)), np.zeros((3, 3)), np.zeros((4, 3))),
         "qd: 3 конфигурации не совпадают с 4 у q; задайте qd форму q"),
        (lambda: check_index(arm, 4, "link"), "link: ожидалось 1..3 (с 1), получено 4"),
        (lambda: check_index(arm, 1.5, "link"), "link: ожидалось целое число 1..3, получено 1.5"),
        (lambda: check_joints(arm, [], "joints"), "joints: укажите хотя бы одно сочленение (с 1), например `joints=(2, 3)`"),
        (lambda: check_joints(arm, [1, 1], "joints"), "joints: сочленение повторяется в [1, 1]"),
        (lambda: check_joints(arm, [4], "joints"), "joints: ожидались номера сочленений 1..3 (с 1), получено 4"),
        (lambda: lelib.kinetostatics(arm, np.zeros((4, 3)), np.zeros(3), np.zeros(3),
                                     loads=[lelib.Load(link=3, force=np.zeros((5, 3)))]),
         "`force` нагрузки: форма (5, 3) не подходит к 4 конфигурациям; используйте (3,) или (4, 3)"),
        (lambda: lelib.kinetostatics(arm, np.zeros(3), np.zeros(3), np.zeros(3), loads=[1]),
         "loads: ожидались объекты lelib.Load, получено int"),
    ]
    for make, part in cases:
        with pytest.raises((ValueError, TypeError)) as e:
            make()
        said = str(e.value)
        assert part in said, (part, said)
        # a Python type's name (int, ndarray) and a value (nan) are names
        assert_russian(re.sub(r"(получено|типа) (int|ndarray)|= nan", " ", said), part)


# ---------------------------------------------------------------------------------------
# lelib.analysis: trajectories, extrema, ablations, simulation
# ---------------------------------------------------------------------------------------
def _analysis_cases():
    """(call, a part of the Russian message) — bad input to every raise site of lelib.analysis, as
    a student of the Russian notebooks gives it."""
    from types import SimpleNamespace
    import numpy as np
    import lelib
    from lelib.analysis import ablation as ab, extrema as ex, simulation as sim, trajectory as tj
    arm = lelib.load_model("paper-3dof").numeric()
    sym = lelib.load_model("paper-3dof")
    p2 = lelib.load_model("planar-2r").numeric()
    A, B = (0.6, -0.2, 0.5), (0.25, 0.5, 0.75)
    tr = tj.line_trajectory(arm, A, B, 1.0, samples=11)
    box = [(-0.3, 0.3), (-1.0, 4.0)]
    one = tj.Trajectory(np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    no_fd = SimpleNamespace(accelerations=None, model=arm, outputs=("M",))
    diverging = SimpleNamespace(accelerations=lambda q, qd, tau: np.full(q.shape, np.inf), model=arm,
                                outputs=("FD",), integrate=lambda *a: None)
    return [
        # time laws
        (lambda: tj.time_law([0.1], -1.0), "duration: длительность должна быть положительным конечным числом секунд, получено -1.0"),
        (lambda: tj.time_law([0.1], "two"), "duration: ожидалось число секунд, получено 'two'"),
        (lambda: tj.time_law([0.1], 1.0, "cubic"), "profile: неизвестный закон движения 'cubic'; используйте один из: 'accel-decel', 'trapezoid', 'quintic'"),
        (lambda: tj.time_law([0.1], 1.0, accel_fraction="half"), "accel_fraction: ожидалось число (доля длительности), получено 'half'"),
        (lambda: tj.time_law([0.1], 1.0, accel_fraction=1.5), "accel_fraction: участок разгона — доля длительности строго между 0 и 1"),
        (lambda: tj.time_law([0.1], 1.0, "trapezoid", blend=0.7), "blend: участок разгона (= торможения)"),
        (lambda: tj.time_law(["soon"], 1.0), "t: ожидались моменты времени в секундах (числа)"),
        (lambda: tj.time_law([np.nan], 1.0), "t: моменты времени должны быть конечными"),
        (lambda: tj.time_law([0.0, 3.0], 1.0), "t: моменты времени должны лежать в [0, `duration`] = [0, 1] с, получено [0, 3]"),
        (lambda: tj.joint_trajectory(3, [0, 0, 0], [1, 1, 1], 1.0, samples=1), "samples: ожидалось целое число отсчётов >= 2, получено 1"),
        # the trajectory object
        (lambda: tr.phase("cruise"), "phase: неизвестный участок 'cruise'; у этой траектории участки 'acceleration', 'deceleration'"),
        (lambda: one.phase("cruise"), "у этой траектории нет участков"),
        (lambda: one.retimed(1.0), "retimed: у этой траектории нулевая длительность"),
        # lines, points, components
        (lambda: tj.line_trajectory(sym, A, B, 1.0), "траектории: нужна числовая модель"),
        (lambda: tj.line_trajectory(arm, A, A, 1.0), "отрезок: начало и конец совпадают"),
        (lambda: tj.line_trajectory(arm, "origin", B, 1.0), "`start` отрезка: ожидалось 3 конечные координаты (в метрах), получено 'origin'"),
        (lambda: tj.line_trajectory(arm, A, (1, 2), 1.0), "`end` отрезка: ожидалось 3 конечные координаты"),
        (lambda: tj.line_trajectory(arm, A, B, 1.0, ik="analytic"), "ik: ожидалось 'auto', 'closed-form' или 'numeric', получено 'analytic'"),
        (lambda: tj.line_trajectory(arm, A, (0.3, 0.3, 0.9), 1.0, samples=11), "вне досягаемости paper-3dof: её высота должна лежать в пределах l1 ± l3"),
        (lambda: tj.line_trajectory(p2, (1.2, 0.3, 0.0), (2.5, 0.3, 0.0), 1.0, components="xy", q_guess=[0.0, 1.0], samples=11),
         "отрезок: точка (1.616, 0.3, 0) м при t = 0.4 с вне досягаемости planar-2r (или особое положение)"),
        (lambda: tj.line_trajectory(arm, (0.4, 0.0, 0.6), (-0.4, 0.0, 0.6), 1.0, samples=11),
         "траектория: прохождение особого положения при t = 0.5 с, точка (0, 0, 0.6) м"),
        (lambda: tj.line_trajectory(arm, (0.4, 0.0, 0.6), (-0.4, 0.0, 0.6), 1.0, samples=10, accel_fraction=0.3),
         "траектория: q1 скачком меняется между t ="),
        (lambda: tj.line_trajectory(lelib.load_model("puma560").numeric(), A, B, 1.0),
         "components: у модели 'puma560' 6 сочленений; выберите 6 компонент задачи"),
        (lambda: tj.line_trajectory(p2, A, B, 1.0, components="xq"), "components: не удаётся прочитать 'xq'"),
        (lambda: tj.line_trajectory(p2, A, B, 1.0, components=["x", "w"]), "components: неизвестная компонента 'w'"),
        (lambda: tj.line_trajectory(p2, A, B, 1.0, components=["x", "x"]), "components: компонента повторяется в ['x', 'x']"),
        (lambda: tj.task_rates(arm, [0.1, 0.1, 0.1], np.zeros((1, 2)), np.zeros((1, 2)), components="xy"),
         "components: компонент задачи ['x', 'y'] — 2, а точным скоростям обобщённых координат при 3 сочленениях"),
        (lambda: tj.point_position(arm, [0, 0, 0], point=(1, 2)), "point: ожидалось 3 конечные координаты в системе координат звена 3"),
        (lambda: tj.point_bias(arm, np.zeros((2, 3)), np.zeros((3, 3))), "qd: форма (3, 3) не совпадает с формой q (2, 3)"),
        (lambda: tj.ik_paper_3dof(arm, A, wrist="up"), "wrist: ожидалось 'out' (cos q3 >= 0) или 'in' (cos q3 <= 0), получено 'up'"),
        (lambda: tj.ik_paper_3dof(arm, A, reach="left"), "reach: ожидалось 'front' (r >= 0) или 'back' (r <= 0), получено 'left'"),
        (lambda: tj.ik_paper_3dof(p2, A), "ik: обратная задача кинематики в замкнутой форме — для структуры 'paper-3dof'"),
        (lambda: tj.ik_paper_3dof(arm, A, point=(0.1, 0.05, 0)), "ik: решению в замкнутой форме нужна точка (d, 0, 0)"),
        (lambda: tj.ik_paper_3dof(arm, [(1, 2)]), "points: ожидалась форма (3,) или (N, 3), получена (1, 2)"),
        (lambda: tj.ik_paper_3dof(arm, [np.inf, 0, 0]), "points: координаты должны быть конечными"),
        (lambda: tj.ik_numeric(arm, [A, B, A], q_guess=np.zeros((2, 3))), "q_guess: 2 начальных значения, а точек — 3"),
        (lambda: tj.joint_trajectory(3, [0, 0], [1, 1, 1], 1.0), "q_start: ожидалось 3 конечных значения обобщённых координат, получено [0.0, 0.0]"),
        (lambda: tj.joint_trajectory("arm", [0], [1], 1.0), "model: ожидалась модель lelib (`Model`) или число сочленений"),
        # extrema
        (lambda: ex.derivatives(arm, "m11", [0, 0, 0], order=3), "order: ожидалось 0, 1 или 2, получено 3"),
        (lambda: ex.classify("abc"), "hessian: ожидалась квадратная матрица чисел"),
        (lambda: ex.classify(np.zeros((2, 3))), "hessian: ожидалась квадратная матрица (…, d, d), получена форма (2, 3)"),
        (lambda: ex.newton(sym, "m11", [0, 0, 0]), "метод Ньютона: нужна числовая модель"),
        (lambda: ex.newton(arm, "m11", [0, 0, 0], joints=(2, 3), box="wide"), "box: ожидалась одна пара `(low, high)` на каждое свободное сочленение"),
        (lambda: ex.newton(arm, "m11", [0, 0, 0], joints=(2, 3), box=[(0, 1)]), "box: ожидалось 2 пары `(low, high)` для сочленений [2, 3], получена форма (1, 2)"),
        (lambda: ex.newton(arm, "m11", [0, 0, 0], joints=(2,), box=[(0, 1), (0, 1)]), "box: ожидалась 1 пара `(low, high)` для сочленений [2]"),
        (lambda: ex.newton(arm, "m11", [0, 0, 0], joints=(2, 3), box=[(np.nan, 1), (0, 1)]), "box: границы должны быть числами"),
        (lambda: ex.newton(arm, "m11", [0, 0, 0], joints=(2, 3), box=[(0, 1), (2, 1)]), "box: у сочленения q3 нижняя граница 2 >= верхней 1"),
        (lambda: ex.find_extrema(sym, "m11", box, joints=(2, 3)), "поиск экстремумов: нужна числовая модель"),
        (lambda: ex.find_extrema(arm, "m11", [(-0.3, 0.3), (-np.inf, 1)], joints=(2, 3)), "box: глобальному поиску нужны конечные границы"),
        (lambda: ex.find_extrema(arm, "m11", box, joints=(2, 3), grid=2), "grid: ожидалось целое число точек на ось >= 3, получено 2"),
        (lambda: ex.critical_points_symbolic(sym, "m11", joints=(1,)), "m11: градиент по ['q1'] тождественно равен нулю"),
        (lambda: ex.critical_points_symbolic(sym, "s31", joints=(2, 3), values={"zz": 1}), "values: 'zz' — не параметр модели 'paper-3dof'"),
        (lambda: ex.surface(sym, "m311", box), "поверхности: нужна числовая модель"),
        (lambda: ex.surface(arm, "m311", box, joints=(1, 2, 3)), "joints: для поверхности нужно ровно два сочленения, получено [1, 2, 3]"),
        (lambda: ex.surface(arm, "m311", [(0, 1), (0, np.inf)]), "box: для поверхности нужны конечные границы"),
        (lambda: ex.surface(arm, "m311", box, resolution=1), "resolution: ожидалось целое число >= 2, получено 1"),
        # ablations
        (lambda: ab.coefficient_history(arm, tr, []), "names: укажите хотя бы одно имя коэффициента"),
        (lambda: ab.drive_forces(arm, tr.q), "traj: для усилий приводов нужны q, q̇ и q̈"),
        (lambda: ab.ablate(arm, tr, 5), "zero: ожидалось имя класса или коэффициента либо их список"),
        (lambda: ab.ablate(arm, tr, [5]), "zero: ожидались имена классов или коэффициентов (строки), получено 5"),
        (lambda: ab.ablate(arm, tr, "x11"), "zero: неизвестный коэффициент 'x11': используйте m<k><i><j>"),
        (lambda: ab.ablate(arm, tr, "m411"), "zero: коэффициент 'm411': номер звена должен быть 1..3; классы: m, s, k, g, f"),
        (lambda: ab.coefficient_history(arm, tr, "m211+"), "коэффициент 'm211+': пустое слагаемое в сумме"),
        (lambda: ex.newton(arm, "k14", [0, 0, 0]), "коэффициент 'k14': h (номер пары) должен быть 1..3"),
        (lambda: ab.ablate(arm, tr.q, "k"), "traj: для исключения эффектов нужны q, q̇ и q̈"),
        (lambda: ab.ablate_many(arm, tr, ["k"], terms=lelib.dynamics_terms(arm, tr.q)), "terms: ожидались `DynamicsTerms` с долями звеньев"),
        (lambda: ab.ablations(arm, tr, []), "specs: ожидался словарь"),
        (lambda: ab.ablations(arm, tr, {"x": dict(drive=4, zero=["g"])}), "specs['x']: 'drive' должен быть номером сочленения 1..3, получено 4"),
        (lambda: ab.paper_ablations(arm, tr, which="D4"), "which: неизвестное исключение 'D4'; в статье: D1*"),
        (lambda: ab.paper_ablations(p2, tj.joint_trajectory(p2, [0, 0], [1, 1], 1.0, samples=5)),
         "исключения статьи: определены для трёхзвенного манипулятора статьи; у модели 'planar-2r' сочленений — 2"),
        (lambda: ab.link_shares(arm, tr.q), "traj: для долей звеньев нужны q, q̇ и q̈"),
        # simulation
        (lambda: sim.forward_dynamics(sym, [0, 0, 0], [0, 0, 0]), "прямая задача динамики: нужна числовая модель"),
        (lambda: sim.forward_dynamics(arm, np.zeros((4, 3)), np.zeros((4, 3)), QD=np.zeros((2, 3))), "QD: строк 2, а у q 4 конфигурации"),
        (lambda: sim.forward_dynamics(arm, [0, 0, 0], [0, 0, 0], QD="abc"), "QD: ожидались числа формы (3,) или (N, 3), получено str"),
        (lambda: sim.simulate(arm, [0, 0, 0], [0, 0, 0], -1.0, 0.01), "t_end: должно быть конечным числом > 0, получено -1.0"),
        (lambda: sim.simulate(arm, [0, 0, 0], [0, 0, 0], 1.0, "0.01"), "dt: ожидалось число секунд, получено str"),
        (lambda: sim.simulate(sym, [0, 0, 0], [0, 0, 0], 1.0, 0.1), "моделирование: нужна числовая модель"),
        (lambda: sim.simulate(arm, np.zeros((3, 3)), np.zeros((2, 3)), 1.0, 0.1), "qd0: форма (2, 3) не совпадает с формой q0 (3, 3)"),
        (lambda: sim.simulate(arm, [0, 0, 0], [0, 0, 0], 0.1, 0.01, drive=[1, 2]), "drive: для модели 'paper-3dof' ожидалась форма (3,) или (N, 3), получена (2,)"),
        (lambda: sim.simulate(arm, [0, 0, 0], [0, 0, 0], 0.1, 0.01, drive=lambda t, q, qd: [np.nan, 0, 0]),
         "drive(t, q, qd): значения должны быть конечными"),
        (lambda: sim.simulate(no_fd, [0, 0, 0], [0, 0, 0], 0.1, 0.01), "model: в этой скомпилированной модели нет прямой задачи динамики"),
        (lambda: sim.simulate(diverging, [0, 0, 0], [0, 0, 0], 0.1, 0.01), "моделирование: при t = 0 с состояние перестало быть конечным"),
    ]


def test_analysis_bad_input_is_told_in_russian(russian):
    """Every raise site of lelib.analysis (time laws, lines, IK, extrema, ablations, simulation) says
    what is wrong in Russian, naming the field first."""
    for call, part in _analysis_cases():
        with pytest.raises((ValueError, TypeError)) as e:
            call()
        said = str(e.value)
        assert part in said, (part, said)
        # a Python type's name (str) is a name
        assert_russian(re.sub(r"получено str\b", " ", said), part)


def test_analysis_results_speak_russian(russian):
    """What Newton and the extremum search report (messages, not errors) is Russian, the count of
    iterations said without a case that 1 would break."""
    import numpy as np
    import lelib
    from lelib.analysis import extrema as ex
    arm = lelib.load_model("paper-3dof").numeric()
    said = [ex.newton(arm, "m11", [0, 0.15, 1.2], joints=(2, 3), max_iter=1).message,
            ex.newton(arm, "m311", [0, 0.1, 0.3], joints=(2, 3), box=[(0, 0.2), (-1, 1)]).message,
            ex.newton(arm, "m11", [0, 0.0, 3.0], joints=(2, 3)).message,
            ex.find_extrema(arm, "m111", [(-0.3, 0.3), (-1.0, 4.0)], joints=(2, 3)).messages[0],
            ex.find_extrema(arm, "m211", [(-0.3, 0.3), (-1.0, 4.0)], joints=(2, 3)).messages[0]]
    assert "m11: метод Ньютона не сошёлся (итераций: 1;" in said[0], said[0]
    assert "m11: минимум при q2 = -0.0166667, q3 = 3.14159" in said[2], said[2]
    for text in said:
        assert_russian(text, text)
    assert np.isfinite(ex.newton(arm, "m11", [0, 0.0, 3.0], joints=(2, 3)).value)


def test_analysis_errors_are_english_by_default(monkeypatch):
    """Without a language chosen lelib.analysis speaks English, word for word as before."""
    for var in ("LELIB_LANG", "LANGUAGE", "LC_ALL", "LC_MESSAGES", "LANG", "JPY_SESSION_NAME"):
        monkeypatch.delenv(var, raising=False)
    i18n.set_language(None)
    import lelib
    from lelib.analysis import extrema as ex, trajectory as tj
    arm = lelib.load_model("paper-3dof").numeric()
    with pytest.raises(ValueError) as e:
        tj.time_law([0.1], -1.0)
    assert str(e.value) == "duration: must be a positive finite number of seconds, got -1.0"
    with pytest.raises(ValueError) as e:
        ex.newton(arm, "m11", [0, 0, 0], joints=(2, 3), box=[(0, 1), (2, 1)])
    assert str(e.value) == "box: joint q3 has low 2 >= high 1; give each pair as (low, high) with low < high"
    with pytest.raises(ValueError) as e:
        tj.joint_trajectory(3, [0, 0], [1, 1, 1], 1.0)
    assert str(e.value) == "q_start: expected 3 finite joint values, got [0.0, 0.0]"
    assert "did not converge in 1 iterations" in ex.newton(arm, "m11", [0, 0.15, 1.2], joints=(2, 3), max_iter=1).message
