"""nbgrader settings of the hub's accounts (JUPYTER_CONFIG_PATH points here; see ../../README.md)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from nbgrader_common import apply  # noqa: E402

apply(get_config())  # noqa: F821 - provided by traitlets
