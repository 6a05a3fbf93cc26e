"""The processes on this machine as the grading and hub tests (and benchmarks/hub_load.py) see
them through ``/proc``: each one's real uid, which belong to given accounts, which are sandboxed
(a host uid at or above the sandbox's ``UID_BASE``)."""
import os


def uids():
    """{pid: real uid} of every process on the machine (those that end meanwhile are left out)."""
    out = {}
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/status") as fh:
                    out[int(p)] = next(int(ln.split()[1]) for ln in fh if ln.startswith("Uid:"))
            except (OSError, StopIteration):
                continue
    return out


def pids_of(accounts):
    """The pids whose real uid is one of ``accounts`` (a set of uids), in /proc's order."""
    return [p for p, u in uids().items() if u in accounts]


def sandbox_uids():
    """{pid: host uid} of the sandboxed processes on the machine."""
    from lelib.grading import sandbox as sb
    return {p: u for p, u in uids().items() if u >= sb.UID_BASE}
