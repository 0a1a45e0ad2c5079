"""Where the chunks of a study run: in this process, on a local Dask cluster, or on a remote one.

Chunks of samples are the tasks; results come back in chunk order, so the outcome does not
depend on the number of workers. A local cluster (``workers=K``) listens on 127.0.0.1 only
and is closed with the runner.
"""

from __future__ import annotations

import contextlib
import logging
from typing import Callable, Optional, Sequence

from feeder_model.studies.errors import StudyError

#: Seconds to wait for a Dask scheduler to answer before giving up.
CONNECT_TIMEOUT_S = 3.0
MAX_WORKERS = 256
#: Dask settings of a local cluster: no statistical profiler in the workers (it samples every
#: task's stack every 10 ms), the event-loop tick and the system monitor at a slow pace. An
#: idle 2-worker cluster then costs 0.03 CPU seconds per second instead of 0.15 (measured),
#: CPU that a study's tasks would otherwise share with it.
LOCAL_CLUSTER_CONFIG = {"distributed.worker.profile.enabled": False,
                        "distributed.admin.tick.interval": "1s",
                        "distributed.admin.system-monitor.interval": "5s"}


class Runner:
    """Runs ``function(chunk, **shared)`` over chunks and returns the results in order.

    The base class runs them one after the other in this process.
    """

    workers = 1

    def map(self, function: Callable, chunks: Sequence, shared: dict,
            progress: Optional[Callable] = None,
            collect: Optional[Callable] = None) -> Optional[list]:
        """Results of every chunk, in order; ``progress(done, total)`` after each.

        With ``collect``, each result is handed to ``collect(index, result)`` as it comes
        (in any order) and not kept: the study stores it where it belongs, and ``None`` is
        returned.
        """
        results = []
        for i, chunk in enumerate(chunks):
            result = function(chunk, **shared)
            if collect is None:
                results.append(result)
            else:
                collect(i, result)
            if progress is not None:
                progress(i + 1, len(chunks))
        return results if collect is None else None


def _lost_cluster_errors() -> tuple:
    """The exceptions of a cluster that lost a study's tasks (not the tasks' own errors)."""
    from concurrent.futures import CancelledError

    from distributed import KilledWorker
    from distributed.comm.core import CommClosedError
    return CancelledError, KilledWorker, CommClosedError, OSError, TimeoutError


class DaskRunner(Runner):
    """Runs the chunks as tasks of a dask.distributed client.

    Parameters
    ----------
    client : object
        A ``distributed.Client``.
    label : str
        The option that chose the cluster (``--scheduler='tcp://...'``), for messages.
    """

    def __init__(self, client, label: str = "--scheduler"):
        self.client = client
        self.label = label
        self.workers = max(1, len(client.scheduler_info().get("workers", {})))

    def map(self, function, chunks, shared, progress=None, collect=None):
        done = [0]
        try:
            return self._map(function, chunks, shared, progress, collect, done)
        except _lost_cluster_errors() as exc:
            text = str(exc).splitlines()[0] if str(exc) else ""
            reason = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
            raise StudyError(f"{self.label}: the Dask cluster lost the study's tasks after "
                             f"{done[0]} of {len(chunks)} chunks ({reason}); did its last "
                             "worker leave? Start workers and run the study again") from None

    def _map(self, function, chunks, shared, progress, collect, done) -> Optional[list]:
        from distributed import as_completed
        # hash=False: a key of its own per call. A content-hashed key is the same on the
        # next call with the same data, whose scatter can race the release of the previous
        # call's futures ("lost dependencies").
        scattered = {k: self.client.scatter(v, broadcast=True, hash=False)
                     for k, v in shared.items()}
        futures = [self.client.submit(function, chunk, pure=False, **scattered)
                   for chunk in chunks]
        index = {future.key: i for i, future in enumerate(futures)}
        results = [None] * len(futures)
        for future, result in as_completed(futures, with_results=True):
            if future.status != "finished":
                # A cancelled future comes with its exception as the result; an erred one
                # raises the task's own (a FeederModelError: one line as in one process).
                if isinstance(result, BaseException):
                    raise result
                future.result()
            i = index[future.key]
            if collect is None:
                results[i] = result
            else:
                collect(i, result)
            futures[i] = None          # released: the worker frees the chunk's result
            future.release()
            done[0] += 1
            if progress is not None:
                progress(done[0], len(chunks))
        return results if collect is None else None


def _check_address(address: str) -> str:
    if not isinstance(address, str) or "://" not in address or address.endswith("://"):
        raise StudyError(f"--scheduler={address!r}: expected an address like "
                         "tcp://HOST:8786")
    return address


@contextlib.contextmanager
def runner(workers: Optional[int] = None, scheduler: Optional[str] = None):
    """The runner for ``--workers K`` (a local cluster), ``--scheduler ADDRESS`` or neither.

    Raises
    ------
    StudyError
        For both options, a worker count outside 1..256, or a scheduler that does not
        answer within :data:`CONNECT_TIMEOUT_S`.
    """
    if workers is not None and scheduler is not None:
        raise StudyError("--workers and --scheduler: give one or the other")
    if workers is None and scheduler is None:
        yield Runner()
        return
    from distributed import Client, LocalCluster
    if scheduler is not None:
        address = _check_address(scheduler)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise StudyError(f"--scheduler={address!r}: no Dask scheduler answers within "
                             f"{CONNECT_TIMEOUT_S:g} s ({reason})") from None
        try:
            if not client.scheduler_info().get("workers"):
                raise StudyError(f"--scheduler={address!r}: the scheduler has no workers; "
                                 f"start some (dask worker {address})")
            yield DaskRunner(client, f"--scheduler={address!r}")
        finally:
            client.close()
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or not \
            1 <= workers <= MAX_WORKERS:
        raise StudyError(f"--workers={workers!r}: must be an integer in [1, {MAX_WORKERS}]")
    import dask
    with dask.config.set(LOCAL_CLUSTER_CONFIG):   # the workers' nannies pass it on
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               silence_logs=logging.CRITICAL)
        try:
            client = Client(cluster)
            try:
                yield DaskRunner(client, f"--workers={workers}")
            finally:
                client.close()
        finally:
            cluster.close()
