"""JupyterHub configuration of a lelib course hub on one machine (see README.md beside this file).

Started by ``hubctl.py start`` (``make hub``), which writes the hub's settings to
``$LELIB_HUB_STATE/hub.json`` (state directory, default ``/srv/lelib-hub``) and runs
``jupyterhub -f deploy/hub/jupyterhub_config.py`` as root. Nothing here needs editing:

* **login**: local system accounts through PAM; only accounts enrolled with
  ``hubctl.py add-student`` / ``add-instructor`` (users in the hub's database) may log in.
  LTI 1.3 from an LMS instead: ``lti13_config.py`` beside this file.
* **servers**: every user's JupyterLab runs as that user (``LocalProcessSpawner``) from the
  project's environment (``lelib`` with the course extra), with nbgrader's Assignments tab
  only (``etc/student``).
* **courses**: each course of ``hub.json`` has a grader account ``grader-<course>`` running
  a JupyterLab *service* at ``/services/<course>/`` with the formgrader and the course
  directory (``etc/grader``); instructors are the group ``formgrade-<course>``, students the
  group ``nbgrader-<course>`` (nbgrader's ``JupyterHubAuthPlugin`` reads them).
* **exchange**: one nbgrader exchange for every course (``path_includes_course``), a
  directory every account can write (mode 0777, as nbgrader's release requires).
"""
import json
import os
from pathlib import Path

HERE = Path(__file__).resolve().parent
STATE = Path(os.environ.get("LELIB_HUB_STATE", "/srv/lelib-hub"))
_settings_file = STATE / "hub.json"
if not _settings_file.exists():
    raise SystemExit(f"{_settings_file} does not exist: start the hub with "
                     f"'python {HERE / 'hubctl.py'} start' (make hub), which writes it")
S = json.loads(_settings_file.read_text())
BIN = Path(S["env"]) / "bin"
ETC = Path(S.get("etc") or HERE / "etc")               # a copy of etc/ that every account can read


def _secret(name):
    return (STATE / name).read_text().strip()


c = get_config()  # noqa: F821 - provided by traitlets

# ---------------------------------------------------------------------------- network
c.JupyterHub.ip = S["ip"]
c.JupyterHub.port = S["port"]
c.JupyterHub.hub_ip = "127.0.0.1"                      # the hub's own API: loopback only
c.JupyterHub.hub_port = S["hub_port"]
c.ConfigurableHTTPProxy.api_url = f"http://127.0.0.1:{S['proxy_api_port']}"
c.ConfigurableHTTPProxy.command = [str(HERE / "node_modules" / ".bin" / "configurable-http-proxy")]
c.ConfigurableHTTPProxy.auth_token = _secret("proxy_token")

# ---------------------------------------------------------------------------- state
# users, groups and tokens survive a restart: the database and the secrets live in STATE
c.JupyterHub.db_url = f"sqlite:///{STATE / 'jupyterhub.sqlite'}"
c.JupyterHub.cookie_secret_file = str(STATE / "jupyterhub_cookie_secret")
c.JupyterHub.pid_file = str(STATE / "jupyterhub.pid")
c.JupyterHub.cleanup_servers = True                    # a stopped hub leaves no server running
c.JupyterHub.cleanup_proxy = True

# ---------------------------------------------------------------------------- login
c.JupyterHub.authenticator_class = "pam"
c.PAMAuthenticator.open_sessions = False               # no PAM session per spawn (containers lack it)
c.Authenticator.allow_existing_users = True            # enrolled = in the hub's database
c.Authenticator.allow_all = False
c.Authenticator.admin_users = set(S.get("admins", []))

# ---------------------------------------------------------------------------- servers
_path = f"{BIN}:/usr/local/bin:/usr/bin:/bin"
c.JupyterHub.spawner_class = "localprocess"
c.Spawner.cmd = [str(BIN / "jupyterhub-singleuser")]
c.Spawner.default_url = "/lab"
c.Spawner.start_timeout = 180                          # a loaded 2-core machine starts slowly
c.Spawner.http_timeout = 180
c.Spawner.environment = {
    "PATH": _path,
    "LELIB_EXCHANGE": S["exchange"],
    "JUPYTER_CONFIG_PATH": str(ETC / "student"),
}
if S.get("expose_app"):                                # tests drive JupyterLab's model
    c.Spawner.args = ["--LabApp.expose_app_in_browser=True"]
if S.get("mem_limit_mb"):
    c.Spawner.mem_limit = f"{int(S['mem_limit_mb'])}M"

# ---------------------------------------------------------------------------- courses
groups, services = {}, []
roles = [
    # a server's token may do what its owner may (nbgrader's Assignments tab reads the
    # owner's groups to list their courses), as in nbgrader's multiple-classes demo
    {"name": "server", "scopes": ["inherit"]},
    {"name": "lelib-hubctl", "services": ["lelib-hubctl"],
     "scopes": ["admin:users", "admin:groups", "admin:servers", "tokens", "list:services",
                "read:services", "read:hub"]},
]
services.append({"name": "lelib-hubctl", "api_token": _secret("hubctl_token")})
for course in S["courses"]:
    cid, grader, home = course["id"], course["grader"], course["home"]
    # the grader account is a hub user of its course's formgrade group: the formgrader asks
    # the hub for its own account's courses (it cannot log in: its system account has no password)
    groups[f"formgrade-{cid}"] = {"users": [grader]}
    groups[f"nbgrader-{cid}"] = {"users": []}
    roles += [
        {"name": f"formgrade-{cid}", "groups": [f"formgrade-{cid}"],
         "scopes": [f"access:services!service={cid}", "list:services", f"read:services!service={cid}"]},
        {"name": f"nbgrader-{cid}", "groups": [f"nbgrader-{cid}"],
         "scopes": ["list:services", f"read:services!service={cid}"]},
        # the course's formgrader adds the students it enrols to nbgrader-<course>
        {"name": f"service-{cid}", "services": [cid],
         "scopes": ["read:users", f"read:groups!group=nbgrader-{cid}", f"groups!group=nbgrader-{cid}"]},
    ]
    services.append({
        "name": cid,
        "display": True,
        "url": f"http://127.0.0.1:{course['port']}",
        "command": [str(BIN / "jupyterhub-singleuser")],
        "user": grader,
        "cwd": home,
        "api_token": _secret(f"service-{cid}.token"),
        "oauth_no_confirm": True,
        "timeout": 180,                                # the hub waits this long for it (default 30 s:
                                                       # too short on a loaded 2-core machine)
        "environment": {
            "HOME": home,
            "PATH": _path,
            "LELIB_EXCHANGE": S["exchange"],
            "JUPYTER_CONFIG_PATH": str(ETC / "grader"),
            "JUPYTERHUB_DEFAULT_URL": "/lab",
            # grading kernels must be sandboxed (the sandbox needs root, this account is not):
            # the formgrader's Autograde refuses rather than run submissions with the grader's
            # rights; `hubctl.py grade` (root) grades sandboxed (README.md, "Grading and the sandbox")
            "LELIB_SANDBOX": "1",
        },
    })
c.JupyterHub.load_groups = groups
c.JupyterHub.load_roles = roles
c.JupyterHub.services = services

# LTI 1.3 login from an LMS (Moodle, Canvas, ...): see lti13_config.py
if S.get("lti13"):
    load_subconfig(str(HERE / "lti13_config.py"))  # noqa: F821 - provided by traitlets
