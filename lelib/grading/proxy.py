"""Stand-in process for a warm grading kernel (see lelib.grading.kernel): stdlib only.

    python -S proxy.py -f CONNECTION_FILE     (with LELIB_KERNEL_ZYGOTE=socket)

Asks the zygote to fork a kernel with this process's arguments, working directory and
environment, forwards SIGINT/SIGTERM/SIGQUIT to it, and exits when it exits.  Killed
itself, it takes the kernel with it: the zygote kills a kernel whose proxy is gone.
"""
import json
import os
import signal
import socket
import sys


def forward_signals(pid):
    """Relay SIGINT, SIGTERM, SIGQUIT and SIGHUP sent to this process to ``pid`` (the kernel);
    the sandbox's supervisor and intermediate process use it too."""
    def forward(signum, frame):
        try:
            os.kill(pid, signum)
        except OSError:          # the kernel is already gone: nothing to relay to
            pass

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGQUIT, signal.SIGHUP):
        signal.signal(sig, forward)


def main():
    path = os.environ["LELIB_KERNEL_ZYGOTE"]
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.connect(path)
    # the kernel's parent is the zygote, not the grader: it watches the zygote instead
    env = {k: v for k, v in os.environ.items() if k not in ("LELIB_KERNEL_ZYGOTE", "JPY_PARENT_PID")}
    s.sendall(json.dumps({"argv": sys.argv[1:], "cwd": os.getcwd(), "env": env}).encode() + b"\n")
    f = s.makefile("rb")
    pid = json.loads(f.readline())["pid"]

    forward_signals(pid)
    while True:
        try:
            line = f.readline()
        except InterruptedError:
            continue
        if not line:
            os._exit(1)
        msg = json.loads(line)
        if "exit" in msg:
            code = msg["exit"]
            os._exit(code if code >= 0 else 128 - code)


if __name__ == "__main__":
    main()
