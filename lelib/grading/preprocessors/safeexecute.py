"""SafeExecute — nbgrader's ``Execute`` that survives runaway submissions.

A cell that ignores the interrupt after its time limit, or kills the kernel (a crash,
``os._exit``, a segfault, the memory limit), gets an error output for *that cell*; the kernel
is restarted and the cells before it are re-run silently, so every other cell is still graded.
Without it nbgrader drops the whole submission.  Output is capped per cell while it streams in
(an output flood cannot exhaust the grader).

The kernel learns whose submission it runs (``LELIB_STUDENT``, nbgrader's student id) and
nothing else of the course: the setup cell shows that student's arm from the release's table
(:func:`lelib.teach.variants.my_arm`); the verdicts never depend on it.
"""
from __future__ import annotations

import os

import nbformat
from jupyter_core.utils import ensure_async, run_sync
from nbclient.exceptions import CellTimeoutError, DeadKernelError
from nbgrader.preprocessors import Execute
from traitlets import Bool, Integer

from ..kernelmanager import GradingKernelManager
from .outputs import RUNAWAY, error_output

__all__ = ["SafeExecute"]


class SafeExecute(Execute):
    """nbgrader's ``Execute``, robust to cells that hang past an interrupt or kill the kernel."""

    max_restarts = Integer(3, help="kernel restarts per notebook before the rest is not run").tag(config=True)
    replay = Bool(True, help="after a restart, re-run the earlier cells silently").tag(config=True)
    max_output_chars = Integer(200_000, help="output kept per cell while it executes").tag(config=True)

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("kernel_manager_class", GradingKernelManager)
        super().__init__(*args, **kwargs)

    async def async_start_new_kernel(self, **kwargs):
        student = ((self.resources or {}).get("nbgrader") or {}).get("student")
        if student:                                     # restarts reuse the same launch arguments
            # on top of the environment nbconvert may already pass (JPY_SESSION_NAME)
            kwargs["env"] = dict(kwargs.get("env") or os.environ, LELIB_STUDENT=str(student))
        return await super().async_start_new_kernel(**kwargs)

    start_new_kernel = run_sync(async_start_new_kernel)

    # -- per notebook / per cell state ----------------------------------------------------
    def preprocess(self, nb, resources=None, km=None):
        self._broken, self._restarts, self._dead = set(), 0, False
        self._out_chars = {}
        return super().preprocess(nb, resources, km)

    def preprocess_cell(self, cell, resources, index):
        if cell.cell_type != "code" or not cell.source.strip():
            return super().preprocess_cell(cell, resources, index)
        if self._dead:
            cell.outputs = [error_output("NotRun", "not run: the kernel could not be restarted after "
                                             "an earlier cell hung or crashed.")]
            return cell, resources
        try:
            return super().preprocess_cell(cell, resources, index)
        except DeadKernelError:
            text = ("the kernel died while running this cell (a crash, os._exit, or the memory "
                    "limit); it was restarted and the earlier cells were re-run.")
            ename = "KernelDied"
        except CellTimeoutError:
            text = (f"this cell did not finish within its time limit ({self.timeout} s) and "
                    "ignored the interrupt; the kernel was restarted and the earlier cells were re-run.")
            ename = "CellTimeoutError"
        self.log.warning("cell %d: %s", index, ename)
        cell.outputs.append(error_output(ename, text))
        self._broken.add(index)
        run_sync(self._recover)(index)
        return cell, self.resources

    def output(self, outs, msg, display_id, cell_index):
        # cap what a flooding cell can store while it runs (LimitOutput trims later)
        content = msg.get("content", {})
        size = len(str(content.get("text", ""))) + sum(len(str(v)) for v in content.get("data", {}).values())
        used = self._out_chars.get(cell_index, 0)
        if used > self.max_output_chars:
            return None
        self._out_chars[cell_index] = used + size
        if used + size > self.max_output_chars:
            outs.append(nbformat.v4.new_output("stream", name="stdout",
                                               text="\n... output truncated by the grader ...\n"))
            return None
        return super().output(outs, msg, display_id, cell_index)

    # -- recovery ------------------------------------------------------------------------
    async def _fresh_kernel(self):
        if self.kc is not None:
            await ensure_async(self.kc.stop_channels())
        await ensure_async(self.km.restart_kernel(now=True))
        self.kc = self.km.client()
        await ensure_async(self.kc.start_channels())
        await ensure_async(self.kc.wait_for_ready(timeout=self.startup_timeout))
        self.kc.allow_stdin = False

    async def _reply(self, msg_id, timeout):
        import asyncio
        from queue import Empty
        loop = asyncio.get_running_loop()
        deadline = loop.time() + (timeout or 60)
        while True:
            left = deadline - loop.time()
            if left <= 0:
                return None
            try:
                msg = await ensure_async(self.kc.shell_channel.get_msg(timeout=min(left, 1.0)))
            except Empty:
                if not await ensure_async(self.kc.is_alive()):
                    return None
                continue
            if msg["parent_header"].get("msg_id") == msg_id:
                return msg

    async def _recover(self, index):
        self._restarts += 1
        if self._restarts > self.max_restarts:
            self._dead = True
            return
        try:
            await self._fresh_kernel()
        except Exception as e:  # pragma: no cover - the machine is in trouble
            self.log.error("could not restart the kernel: %s", e)
            self._dead = True
            return
        if not self.replay:
            return
        for j in range(index):
            c = self.nb.cells[j]
            if c.cell_type != "code" or j in self._broken or not c.source.strip():
                continue
            if any(o.output_type == "error" and o.get("ename") in RUNAWAY for o in c.get("outputs", [])):
                continue                  # an interrupted loop would only loop again
            msg_id = await ensure_async(self.kc.execute(c.source, silent=True, store_history=False,
                                                        allow_stdin=False))
            if await self._reply(msg_id, self._get_timeout(c)) is None:
                # an earlier cell no longer finishes: continue in a clean kernel instead
                self.log.warning("replay of cell %d failed; continuing in a fresh kernel", j)
                try:
                    await self._fresh_kernel()
                except Exception:  # pragma: no cover
                    self._dead = True
                return
