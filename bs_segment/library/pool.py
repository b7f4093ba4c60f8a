"""The process pool: one forked process per take, ``jobs`` at a time, within a memory budget."""

from __future__ import annotations

import os
import signal
from collections import deque

from ..errors import BSSegmentError, MotionFileError
from .memory import estimate_memory
from .worker import one_line, segment_task

__all__ = ["run_pool", "refusal", "need_of"]


def _mb(n):
    return f"{n / (1 << 20):.0f} MB"


def refusal(task, need, budget):
    return (f"needs about {_mb(need)} of memory, more than the --max-memory budget of {_mb(budget)} "
            f"(raise --max-memory, or lower --analysis-fps or --block)")


def _child(conn, task):
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)    # the parent decides what Ctrl-C stops
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        outcome = segment_task(task)
        try:
            conn.send(outcome)
        except OSError:         # the parent is gone (killed): nobody to tell, end quietly
            pass
    finally:
        try:
            conn.close()
        except OSError:
            pass


def need_of(task, params):
    """``(bytes, None)``: the take's estimated need, or ``(None, error)`` when its file cannot be
    looked at any more (removed or replaced during the run): that take then fails alone."""
    try:
        return estimate_memory(task.path, params, fps=task.fps), None
    except BSSegmentError as exc:
        return None, one_line(exc)
    except OSError as exc:
        return None, one_line(MotionFileError(task.path, f"cannot read: {exc.strerror or exc}"))


#: Thread-count variables of the BLAS libraries numpy may use.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class _one_blas_thread:
    """Workers start with one BLAS thread (unless the user set a count): the pool's parallelism is
    one take per core, and threads started before a fork do not survive into the child."""

    def __enter__(self):
        self.old = {k: os.environ.get(k) for k in _BLAS_THREADS}
        for k in _BLAS_THREADS:
            os.environ.setdefault(k, "1")

    def __exit__(self, *exc):
        for k, v in self.old.items():
            if v is None:
                os.environ.pop(k, None)
        return False


def _context():
    """Workers are forked from a fork server that has imported the core once (fast starts, a
    fresh interpreter with the one-thread environment, not a copy of this process), else spawned."""
    import multiprocessing as mp

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload([f"{__package__}.forkserver_quiet", segment_task.__module__])
        _start_forkserver()
        return ctx
    return mp.get_context("spawn")


def _start_forkserver():
    """Start the fork server with Ctrl-C blocked (the mask a process inherits through its exec):
    a Ctrl-C at the terminal reaches every process of the group, and one that came while the
    server still imported its modules ended it with a KeyboardInterrupt, then the runner with an
    EOFError. The server and the workers it forks never act on Ctrl-C (the runner decides what
    it stops); here it stays pending and is delivered to the runner once the server runs."""
    from multiprocessing import forkserver, resource_tracker

    if not hasattr(signal, "pthread_sigmask"):
        forkserver.ensure_running()
        return
    resource_tracker.ensure_running()       # first: its own start unblocks Ctrl-C on the way out
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        forkserver.ensure_running()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def run_pool(tasks, on_result, check, jobs, budget, params):
    """One process per take, ``jobs`` at a time, within ``budget`` bytes (None: no limit)."""
    from multiprocessing.connection import wait

    ctx = _context()
    queue = deque()
    for task in tasks:
        need, error = need_of(task, params)
        if error is not None:
            on_result(task, "failed", error)
        elif budget is not None and need > budget:
            on_result(task, "refused", refusal(task, need, budget))
        else:
            queue.append((task, need))
    running = {}  # reader connection -> (process, task, need)
    try:
        while queue or running:
            check()
            used = sum(r[2] for r in running.values())
            while queue and len(running) < jobs and (budget is None or not running or used + queue[0][1] <= budget):
                task, need = queue.popleft()
                reader, writer = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(writer, task), daemon=True)
                with _one_blas_thread():
                    proc.start()
                writer.close()
                running[reader] = (proc, task, need)
                used += need
            ready = wait(list(running) + [r[0].sentinel for r in running.values()], timeout=0.2)
            check()
            for reader in list(running):
                proc, task, _ = running[reader]
                if reader in ready or proc.sentinel in ready:
                    try:
                        status, payload, sha = reader.recv()
                    except (EOFError, OSError):
                        proc.join()
                        code = proc.exitcode
                        why = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
                        status, payload, sha = "lost", f"the worker process died ({why}; out of memory?)", None
                    reader.close()
                    proc.join()
                    del running[reader]
                    on_result(task, status, payload, sha)
    finally:
        for reader, (proc, _, _) in running.items():
            proc.terminate()
        for reader, (proc, _, _) in running.items():
            proc.join(5.0)
            if proc.is_alive():
                proc.kill()
                proc.join()
            reader.close()
