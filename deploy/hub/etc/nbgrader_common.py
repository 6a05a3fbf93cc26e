"""nbgrader settings every account of the hub shares (loaded by etc/*/nbgrader_config.py)."""
import os

from nbgrader.auth import JupyterHubAuthPlugin


def apply(c):
    # one exchange for every course of the hub; the spawner sets LELIB_EXCHANGE
    c.Exchange.root = os.environ.get("LELIB_EXCHANGE", "/srv/nbgrader/exchange")
    # several courses: a fetched assignment lands in ./<course>/<assignment>
    c.Exchange.path_includes_course = True
    # who is in which course: the hub's groups nbgrader-<course> and formgrade-<course>
    c.Authenticator.plugin_class = JupyterHubAuthPlugin
