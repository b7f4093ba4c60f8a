"""Running the takes on a Dask cluster (``dask.distributed``, imported only here and only then)."""

from __future__ import annotations

import hashlib
import logging
import time

from ..errors import BSSegmentError
from .pool import need_of, refusal
from .worker import one_line, segment_task

__all__ = ["DaskClient", "run_dask"]


class DaskClient:
    """A ``dask.distributed`` client (``"local"``: on a LocalCluster of ``jobs`` one-thread
    workers), opened before anything is written so that a bad address changes nothing; a
    scheduler that does not answer within ``timeout`` seconds is an error."""

    def __init__(self, address, jobs, timeout=10.0):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise BSSegmentError("--dask needs dask.distributed: pip install 'bs_segment[dask]' "
                                 "(or: pip install 'dask[distributed]')") from None
        self.cluster = None
        if address == "local":
            # the workers' own logs stay quiet: a worker whose scheduler closes first (Ctrl-C)
            # would print its heartbeat's traceback; a take that fails is recorded anyway
            self.cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None,
                                        silence_logs=logging.CRITICAL)
            self.client = Client(self.cluster)
        else:
            import time
            t0 = time.monotonic()
            try:
                self.client = Client(address, timeout=f"{timeout:g}s")
            except Exception as exc:  # noqa: BLE001 - an address, a protocol or a connector that fails: one line
                # refused at once (a scheme no connector knows): not "within the timeout", which did not pass
                waited = time.monotonic() - t0 >= 0.9 * timeout
                when = f"within {timeout:g} s" if waited else "(refused at once, before the timeout)"
                raise BSSegmentError(f"--dask {address}: cannot reach the scheduler {when} "
                                     f"({one_line(exc)})") from None

    def close(self):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


def _tag(rel):
    """A short tag of a take for its task key (the take is hashed by the worker, not here)."""
    return hashlib.sha256(rel.encode("utf-8", "surrogateescape")).hexdigest()[:12]


def run_dask(tasks, on_result, check, dask, budget, params):
    """The same per-take function on the cluster of ``dask`` (a :class:`DaskClient`)."""
    from dask.distributed import as_completed

    todo = []
    for task in tasks:
        need, error = need_of(task, params) if budget is not None else (0, None)
        if error is not None:
            on_result(task, "failed", error)
        elif budget is not None and need > budget:
            on_result(task, "refused", refusal(task, need, budget))
        else:
            todo.append(task)
    client = dask.client
    futures = {client.submit(segment_task, t, pure=False, key=f"bs_segment-{i}-{_tag(t.rel)}"): t
               for i, t in enumerate(todo)}
    try:
        waiting = as_completed(futures)
        while not waiting.is_empty():
            check()
            batch = waiting.next_batch(block=False)
            if not batch:
                time.sleep(0.1)
            for fut in batch:
                check()
                try:
                    status, payload, sha = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker: recorded, tried again next run
                    status, payload, sha = "lost", f"on the cluster: {one_line(exc)}", None
                on_result(futures[fut], status, payload, sha)
    finally:
        client.cancel(list(futures))
