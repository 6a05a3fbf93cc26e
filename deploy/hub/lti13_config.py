"""LTI 1.3 login from an LMS (Moodle, Canvas, ...) for the course hub — see README.md, "LTI 1.3".

Loaded by ``jupyterhub_config.py`` when the hub is started with ``hubctl.py start --lti13``;
reads the LMS's registration from ``$LELIB_HUB_STATE/lti13.json``::

    {"issuer": "https://moodle.example.edu",
     "client_id": "the client id the LMS gave the tool",
     "authorize_url": "https://moodle.example.edu/mod/lti/auth.php",
     "jwks_endpoint": "https://moodle.example.edu/mod/lti/certs.php",
     "username_key": "email",
     "course": "lelib"}

The LMS is then the gate: whoever it launches into the tool logs in, named by the claim
``username_key`` (made a valid account name), and lands in the hub's groups by the LTI roles
of the launch — ``Instructor`` / ``TeachingAssistant`` → ``formgrade-<course>`` and
``nbgrader-<course>``, everyone → ``nbgrader-<course>``. Servers still run as system accounts
(``LocalProcessSpawner``): the account is created at the first spawn. On the LMS side, register
the tool with the hub's URLs ``/hub/lti13/oauth_login`` (login initiation),
``/hub/lti13/oauth_callback`` (redirect) and ``/hub/lti13/config`` (JSON configuration).
This file is not tested against an LMS here; ``tests/test_hub_config.py`` checks that it loads
and sets what it says.
"""
import json
import os
import pwd
import re
import subprocess
from pathlib import Path

STATE = Path(os.environ.get("LELIB_HUB_STATE", "/srv/lelib-hub"))
LTI = json.loads((STATE / "lti13.json").read_text())
COURSE = LTI.get("course", "lelib")
ROLES_CLAIM = "https://purl.imsglobal.org/spec/lti/claim/roles"
TEACHING = ("#Instructor", "#TeachingAssistant", "#Administrator", "#ContentDeveloper")

c = get_config()  # noqa: F821 - provided by traitlets

c.JupyterHub.authenticator_class = "ltiauthenticator.lti13.auth.LTI13Authenticator"
c.LTI13Authenticator.issuer = LTI["issuer"]
c.LTI13Authenticator.client_id = [LTI["client_id"]] if isinstance(LTI["client_id"], str) else LTI["client_id"]
c.LTI13Authenticator.authorize_url = LTI["authorize_url"]
c.LTI13Authenticator.jwks_endpoint = LTI["jwks_endpoint"]
c.LTI13Authenticator.username_key = LTI.get("username_key", "email")
c.LTI13Authenticator.tool_name = LTI.get("tool_name", f"lelib course ({COURSE})")
c.Authenticator.enable_auth_state = True
c.Authenticator.allow_all = True                 # the LMS decides who is launched into the course
c.Authenticator.manage_groups = True             # groups come from the launch's LTI roles ...
c.JupyterHub.load_groups = {}                    # ... (and may not also be loaded from config)


def account_name(name):
    """A valid system account name from an LMS identity (an e-mail address, a subject id)."""
    base = re.sub(r"[^a-z0-9_-]", "-", name.split("@")[0].lower()).strip("-") or "user"
    if not base[0].isalpha():
        base = "u" + base
    return base[:32]


def post_auth_hook(authenticator, handler, authentication):
    roles = (authentication.get("auth_state") or {}).get(ROLES_CLAIM, [])
    groups = {f"nbgrader-{COURSE}"}
    if any(r.endswith(TEACHING) for r in roles):
        groups.add(f"formgrade-{COURSE}")
    authentication["name"] = account_name(authentication["name"])
    authentication["groups"] = sorted(groups)
    return authentication


def pre_spawn_hook(spawner):
    """Create the system account the server runs as, at its first spawn."""
    try:
        pwd.getpwnam(spawner.user.name)
    except KeyError:
        subprocess.run(["useradd", "--create-home", "--shell", "/bin/bash", spawner.user.name], check=True)


c.Authenticator.post_auth_hook = post_auth_hook
c.Spawner.pre_spawn_hook = pre_spawn_hook
