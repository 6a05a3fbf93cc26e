"""The processes on this machine as the grading tests see them through ``/proc``: which are
sandboxed (their host uid is at or above the sandbox's ``UID_BASE``), which mention a path."""
import os

from lelib.grading import sandbox as sb


def sandbox_uids():
    """{pid: host uid} of the sandboxed processes on the machine."""
    out = {}
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/status") as fh:
                    uid = next(int(ln.split()[1]) for ln in fh if ln.startswith("Uid:"))
            except (OSError, StopIteration):
                continue
            if uid >= sb.UID_BASE:
                out[int(p)] = uid
    return out
