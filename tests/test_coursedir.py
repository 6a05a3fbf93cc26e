"""Where the grading commands work and what they check first (lelib.grading.coursedir,
lelib.grading.failures): the course directory found as nbgrader finds it, a full disk and a
missing exchange refused with one clear line, a failure's log kept with its telling line."""
from collections import namedtuple

import pytest

from lelib.grading import coursedir, failures

usage = namedtuple("usage", "total used free")


def _course(path):
    path.mkdir(parents=True, exist_ok=True)
    (path / "nbgrader_config.py").write_text("c = get_config()\n")
    return path


def test_the_current_directory_when_it_is_a_course(tmp_path, monkeypatch):
    course = _course(tmp_path / "assignments")
    monkeypatch.chdir(course)                       # the guide's `cd assignments && lelib grade`
    assert coursedir.find_course_dir() == str(course)


def test_the_configured_root_of_a_grader_account(tmp_path, monkeypatch):
    course = _course(tmp_path / "home" / "lelib")
    jdir = tmp_path / "home" / ".jupyter"
    jdir.mkdir()
    (jdir / "nbgrader_config.py").write_text(f"c = get_config()\nc.CourseDirectory.root = {str(course)!r}\n")
    monkeypatch.setenv("JUPYTER_CONFIG_DIR", str(jdir))
    monkeypatch.chdir(tmp_path / "home")
    assert coursedir.find_course_dir() == str(course)


def test_this_projects_layout_and_a_clear_error_otherwise(tmp_path, monkeypatch):
    monkeypatch.setenv("JUPYTER_CONFIG_DIR", str(tmp_path / "nothing"))
    monkeypatch.setenv("JUPYTER_CONFIG_PATH", "")
    course = _course(tmp_path / "repo" / "assignments")
    monkeypatch.chdir(tmp_path / "repo")
    assert coursedir.find_course_dir() == str(course)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match=r"--course-dir: no course directory here .* pass --course-dir"):
        coursedir.find_course_dir()
    with pytest.raises(FileNotFoundError, match=r"--course-dir: .*/nope is not a directory"):
        coursedir.find_course_dir(str(tmp_path / "nope"))


def test_a_full_disk_stops_lelib_grade_before_it_starts(tmp_path, monkeypatch):
    from lelib.grading import grader
    course = _course(tmp_path / "course")
    monkeypatch.setattr(coursedir.shutil, "disk_usage", lambda p: usage(2**34, 2**34 - 5 * 2**20, 5 * 2**20))
    with pytest.raises(coursedir.DiskFull, match=r"has 5 MB free, less than the 100 MB this needs; free some"):
        grader.grade("ps3-coefficients", str(course))


def test_a_missing_or_closed_exchange(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"exchange .*/gone does not exist: create it \(sudo mkdir"):
        coursedir.check_exchange(str(tmp_path / "gone"))
    assert coursedir.disk_full_message(OSError(28, "No space left on device", "/srv/x"), "feedback for ada") == \
        "feedback for ada: the disk is full (/srv/x); free some space and run it again"
    assert coursedir.disk_full_message(OSError(13, "denied"), "x") is None


def test_a_failures_log_is_kept_with_its_telling_line(tmp_path):
    res = {"log": "[INFO] Converting\n[ERROR] Traceback (most recent call last):\n  File \"x.py\", line 1\n"
                  "nbformat.reader.NotJSONError: Notebook does not appear to be JSON: '{\"cells\": ['\n"
                  "[ERROR] Please see the the above traceback for details on the specific errors.",
           "error": "Traceback ...\nnbgrader.converters.base.NbGraderException: Please see the above traceback"}
    kept = failures.keep_log(str(tmp_path), "ps3", "ada", res, "the notebook is not a valid .ipynb file")
    assert kept.path == str(tmp_path / "grading-logs" / "ps3" / "ada.log")
    assert kept.last_line.startswith("nbformat.reader.NotJSONError: Notebook does not appear to be JSON")
    text = (tmp_path / "grading-logs" / "ps3" / "ada.log").read_text()
    assert "NotJSONError" in text and "the notebook is not a valid .ipynb file" in text
    assert str(kept) == f"log: {kept.path}: {kept.last_line}"
    died = failures.keep_log(str(tmp_path), "ps3", "bob", None, "exceeded the time limit of 9 s per submission")
    assert died.last_line == "exceeded the time limit of 9 s per submission"       # all there is
