"""The hub's configuration files, loaded as JupyterHub loads them (no hub started).

deploy/hub/jupyterhub_config.py with two courses on one hub: one grader service, two groups and
their roles per course, one shared exchange; the students' and graders' nbgrader settings
(path_includes_course, the exchange, JupyterHub groups); the LTI 1.3 configuration; and
hubctl's clear errors for a missing exchange or a full disk. The end-to-end run in a browser is
tests/test_hub.py.
"""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from collections import namedtuple
from pathlib import Path

import pytest
from traitlets.config.loader import PyFileConfigLoader

ROOT = Path(__file__).resolve().parent.parent
HUB = ROOT / "deploy" / "hub"


def _state(tmp_path, **extra):
    state = tmp_path / "state"
    state.mkdir()
    for name in ("proxy_token", "hubctl_token", "service-lelib.token", "service-robotics.token"):
        (state / name).write_text(name + "-secret\n")
    courses = [{"id": "lelib", "grader": "grader-lelib", "home": "/home/grader-lelib",
                "root": "/home/grader-lelib/lelib", "port": 9101},
               {"id": "robotics", "grader": "grader-robotics", "home": "/home/grader-robotics",
                "root": "/home/grader-robotics/robotics", "port": 9102}]
    s = {"ip": "127.0.0.1", "port": 8123, "hub_port": 8124, "proxy_api_port": 8125,
         "exchange": "/srv/nbgrader/exchange", "env": "/opt/lelib-env", "etc": "/opt/lelib-env/etc/lelib-hub",
         "courses": courses,
         "expose_app": False, "lti13": False, "mem_limit_mb": None}
    s.update(extra)
    (state / "hub.json").write_text(json.dumps(s))
    return state


def _load(state, monkeypatch):
    monkeypatch.setenv("LELIB_HUB_STATE", str(state))
    return PyFileConfigLoader("jupyterhub_config.py", path=str(HUB)).load_config()


def test_two_courses_on_one_hub(tmp_path, monkeypatch):
    c = _load(_state(tmp_path), monkeypatch)
    assert c.JupyterHub.ip == "127.0.0.1" and c.JupyterHub.port == 8123
    assert c.JupyterHub.authenticator_class == "pam" and c.JupyterHub.spawner_class == "localprocess"
    assert c.Authenticator.allow_existing_users is True and c.Authenticator.allow_all is False
    assert c.Spawner.cmd == ["/opt/lelib-env/bin/jupyterhub-singleuser"]
    assert c.Spawner.environment["LELIB_EXCHANGE"] == "/srv/nbgrader/exchange"
    assert c.Spawner.environment["JUPYTER_CONFIG_PATH"] == "/opt/lelib-env/etc/lelib-hub/student"
    assert c.JupyterHub.db_url.endswith(str(tmp_path / "state" / "jupyterhub.sqlite"))
    services = {s["name"]: s for s in c.JupyterHub.services}
    assert sorted(services) == ["lelib", "lelib-hubctl", "robotics"]
    for cid, port in (("lelib", 9101), ("robotics", 9102)):
        s = services[cid]
        assert s["url"] == f"http://127.0.0.1:{port}" and s["user"] == f"grader-{cid}"
        assert s["api_token"] == f"service-{cid}.token-secret" and s["oauth_no_confirm"] is True
        assert s["environment"]["JUPYTER_CONFIG_PATH"] == "/opt/lelib-env/etc/lelib-hub/grader"
        assert s["environment"]["LELIB_EXCHANGE"] == "/srv/nbgrader/exchange"   # one exchange
        assert s["environment"]["LELIB_SANDBOX"] == "1"     # the formgrader's Autograde: sandbox or refuse
        assert s["timeout"] == 180                           # the hub waits for it on a loaded machine
        assert c.JupyterHub.load_groups[f"formgrade-{cid}"] == {"users": [f"grader-{cid}"]}
        assert c.JupyterHub.load_groups[f"nbgrader-{cid}"] == {"users": []}
    roles = {r["name"]: r for r in c.JupyterHub.load_roles}
    assert roles["formgrade-robotics"]["scopes"][0] == "access:services!service=robotics"
    assert roles["formgrade-robotics"]["groups"] == ["formgrade-robotics"]
    assert "access:services!service=lelib" not in roles["formgrade-robotics"]["scopes"]
    assert roles["nbgrader-lelib"]["scopes"] == ["list:services", "read:services!service=lelib"]
    assert roles["service-lelib"]["services"] == ["lelib"]
    assert "groups!group=nbgrader-lelib" in roles["service-lelib"]["scopes"]
    assert roles["server"]["scopes"] == ["inherit"]


def test_students_get_the_assignment_list_only():
    ext = json.loads((HUB / "etc" / "student" / "jupyter_server_config.d" / "lelib-student.json").read_text())
    off = ext["ServerApp"]["jpserver_extensions"]
    assert off == {"nbgrader.server_extensions.formgrader": False, "nbgrader.server_extensions.course_list": False}
    page = json.loads((HUB / "etc" / "student" / "labconfig" / "page_config.json").read_text())
    disabled = {k for k, v in page["disabledExtensions"].items() if v}
    assert {"@jupyter/nbgrader:formgrader", "@jupyter/nbgrader:create-assignment",
            "@jupyter/nbgrader:course-list"} <= disabled
    assert "@jupyter/nbgrader:assignment-list" not in disabled
    assert "@jupyter/nbgrader:validate-assignment" not in disabled


@pytest.mark.parametrize("role", ["student", "grader"])
def test_nbgrader_settings_of_the_hub(role, monkeypatch):
    monkeypatch.setenv("LELIB_EXCHANGE", "/srv/x/exchange")
    c = PyFileConfigLoader("nbgrader_config.py", path=str(HUB / "etc" / role)).load_config()
    assert c.Exchange.root == "/srv/x/exchange"
    assert c.Exchange.path_includes_course is True
    assert c.Authenticator.plugin_class.__name__ == "JupyterHubAuthPlugin"


def test_lti13_login_is_configured_from_the_state(tmp_path, monkeypatch):
    state = _state(tmp_path, lti13=True)
    (state / "lti13.json").write_text(json.dumps({
        "issuer": "https://lms.example.edu", "client_id": "tool-42",
        "authorize_url": "https://lms.example.edu/auth", "jwks_endpoint": "https://lms.example.edu/certs",
        "username_key": "email", "course": "lelib"}))
    c = _load(state, monkeypatch)
    assert c.JupyterHub.authenticator_class == "ltiauthenticator.lti13.auth.LTI13Authenticator"
    assert c.LTI13Authenticator.issuer == "https://lms.example.edu"
    assert c.LTI13Authenticator.client_id == ["tool-42"]
    assert c.LTI13Authenticator.jwks_endpoint == "https://lms.example.edu/certs"
    assert c.Authenticator.manage_groups is True and c.JupyterHub.load_groups == {}
    hook = c.Authenticator.post_auth_hook
    teacher = hook(None, None, {"name": "Ada.Lovelace@uni.example", "auth_state": {
        "https://purl.imsglobal.org/spec/lti/claim/roles":
            ["http://purl.imsglobal.org/vocab/lis/v2/membership#Instructor"]}})
    assert teacher["name"] == "ada-lovelace"
    assert teacher["groups"] == ["formgrade-lelib", "nbgrader-lelib"]
    learner = hook(None, None, {"name": "42", "auth_state": {
        "https://purl.imsglobal.org/spec/lti/claim/roles":
            ["http://purl.imsglobal.org/vocab/lis/v2/membership#Learner"]}})
    assert learner["name"] == "u42" and learner["groups"] == ["nbgrader-lelib"]


def _hubctl():
    spec = importlib.util.spec_from_file_location("hubctl", HUB / "hubctl.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_hubctl_refuses_a_full_disk_for_the_exchange(tmp_path, monkeypatch):
    hubctl = _hubctl()
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(hubctl.shutil, "disk_usage", lambda p: usage(10 * 2**30, 10 * 2**30 - 2**20, 2**20))
    with pytest.raises(hubctl.HubError, match=r"only 1 MB free on its disk; free at least 200 MB"):
        hubctl._check_exchange(tmp_path / "exchange")


def test_hubctl_errors_are_one_line(tmp_path):
    r = subprocess.run([sys.executable, str(HUB / "hubctl.py"), "status", "--state", str(tmp_path / "none")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "no hub running" in r.stdout
    r = subprocess.run([sys.executable, str(HUB / "hubctl.py"), "add-student", "x", "--state", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "no hub in" in r.stderr
    if os.geteuid() != 0:
        r = subprocess.run([sys.executable, str(HUB / "hubctl.py"), "start", "--state", str(tmp_path)],
                           capture_output=True, text=True)
        assert r.returncode == 2 and "must be started as root" in r.stderr


def test_hubctl_grade_runs_lelib_grade_as_root_and_hands_the_files_back(tmp_path, monkeypatch):
    """``hubctl.py grade`` (the sandboxed route on the hub): lelib grade in the grader's course
    directory with lelib grade's options after ``--``, then the grader's home chowned back."""
    import pwd
    hubctl = _hubctl()
    me = pwd.getpwuid(os.getuid())
    state = _state(tmp_path, courses=[{"id": "lelib", "grader": me.pw_name, "home": str(tmp_path / "home"),
                                       "root": str(tmp_path / "home" / "lelib"), "port": 9101}])
    calls = []

    class Done:
        returncode = 0

    monkeypatch.setattr(hubctl.os, "geteuid", lambda: 0)
    monkeypatch.setattr(hubctl.subprocess, "run", lambda cmd, **kw: calls.append((cmd, kw)) or Done())
    assert hubctl.main(["grade", "ps3-coefficients", "--state", str(state), "--", "--student", "ada", "--force"]) == 0
    (grade, kw), (chown, _) = calls
    assert grade == ["/opt/lelib-env/bin/lelib", "grade", "ps3-coefficients", "--course-dir",
                     str(tmp_path / "home" / "lelib"), "--student", "ada", "--force"]
    assert kw["cwd"] == str(tmp_path / "home" / "lelib") and kw["env"]["HOME"] == str(tmp_path / "home")
    assert kw["env"]["LELIB_EXCHANGE"] == "/srv/nbgrader/exchange"
    assert chown == ["chown", "-R", "--no-dereference", f"{me.pw_uid}:{me.pw_gid}", str(tmp_path / "home")]
    calls.clear()
    assert hubctl.main(["grade", "ps3", "--state", str(state), "--", "--course-dir", "/tmp"]) == 2
    assert hubctl.main(["grade", "ps3", "--course", "nope", "--state", str(state)]) == 2
    assert calls == []                                       # nothing ran
    monkeypatch.setattr(hubctl.os, "geteuid", lambda: 1000)
    assert hubctl.main(["grade", "ps3", "--state", str(state)]) == 2
    with pytest.raises(SystemExit):
        hubctl.main(["status", "--state", str(state), "--", "--force"])   # -- is grade's only
