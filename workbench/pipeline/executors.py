"""One executor interface: ``map_unordered(fn, items)`` yields results as jobs complete.

* :class:`LocalPool`: a process pool on this machine (the default); ``jobs x np`` may not
  exceed the usable cores.
* :class:`DaskExecutor`: an existing Dask distributed scheduler (``--scheduler
  tcp://HOST:PORT``), a ``dask.distributed.LocalCluster``, or a ``dask-jobqueue`` cluster
  described in a TOML file (``--cluster slurm.toml``). Dask is the optional extra
  ``pip install granular-workbench[cluster]``; the runs directory must be on a file system
  the workers share.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import signal
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from workbench.core.fields import Refusal

from .worker import die_with_parent


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity; ``os.cpu_count()`` where affinity is not
    available, at least 1)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def default_jobs(np: int = 1) -> int:
    """As many concurrent jobs as fit the cores with ``np`` ranks each.

    >>> default_jobs(10**6)
    1
    """
    return max(1, usable_cores() // max(1, np))


def check_slots(jobs: int, np: int, cores: int | None = None) -> None:
    """Refuse ``jobs x np`` above the core count (oversubscribed LIGGGHTS ranks crawl).

    >>> check_slots(2, 2, cores=2)
    Traceback (most recent call last):
    ...
    workbench.core.fields.Refusal: --jobs 2 x --np 2 = 4 ranks on 2 cores; allowed jobs x np <= 2
    """
    cores = usable_cores() if cores is None else cores
    if jobs < 1 or np < 1:
        raise Refusal(f"--jobs and --np must be >= 1, got --jobs {jobs} --np {np}")
    if jobs * np > cores:
        raise Refusal(f"--jobs {jobs} x --np {np} = {jobs * np} ranks on {cores} cores; "
                         f"allowed jobs x np <= {cores}")


def _child(fn: Callable[[Any], Any], item: Any, results: Any, index: int) -> None:
    """One job in its own process: dies with the sweep; the first SIGINT interrupts the job
    (its engine is killed and its status marked interrupted), later ones are ignored so that
    the clean-up finishes."""
    die_with_parent()
    fired = []

    def on_sigint(signum, frame):
        if fired:
            return
        fired.append(True)
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_sigint)
    try:
        record = fn(item)
    except KeyboardInterrupt:
        record = {"path": item.get("path") if isinstance(item, dict) else None,
                  "state": "interrupted", "error": "interrupted (SIGINT)"}
    except BaseException as exc:  # noqa: BLE001 - reported to the sweep, never lost
        record = {"path": item.get("path") if isinstance(item, dict) else None,
                  "state": "failed", "error": f"{type(exc).__name__}: {exc}"[:2000]}
    results.put((index, record))


class LocalPool:
    """Up to ``jobs`` jobs at once on this machine, each in a process of its own that dies
    with the sweep.

    Ctrl-C (SIGINT to the sweep, or to its process group as a shell sends it) starts no new
    job: the running ones are interrupted (their engines killed, their status marked
    ``interrupted``), their records collected, and ``KeyboardInterrupt`` goes on to the caller.
    """

    name = "local"
    #: how long interrupted jobs get to clean up before they are killed (s)
    grace_s = 30.0

    def __init__(self, jobs: int, np: int = 1):
        check_slots(jobs, np)
        self.jobs = jobs
        self._ctx = multiprocessing.get_context("fork")
        self.interrupted: list[Any] = []

    def map_unordered(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        """Run ``fn(item)`` for every item, each in a forked process of its own, at most ``jobs`` at
        once (items started in order), and yield the results as they complete. A process that dies
        without a result yields a ``{"path": None, "state": "failed", "error": ...}`` record; an
        exception in ``fn`` yields a failed record with its message. On Ctrl-C (or when the caller
        stops iterating) the running jobs are interrupted and their records kept in ``interrupted``.
        """
        todo = list(enumerate(items))[::-1]
        results = self._ctx.Queue()
        running: dict[int, Any] = {}
        done = False
        try:
            while todo or running:
                while todo and len(running) < self.jobs:
                    index, item = todo.pop()
                    proc = self._ctx.Process(target=_child, args=(fn, item, results, index),
                                             daemon=True)
                    proc.start()
                    running[index] = proc
                try:
                    index, record = results.get(timeout=0.5)
                except queue.Empty:
                    for index, proc in list(running.items()):
                        if not proc.is_alive() and proc.exitcode not in (0, None):
                            running.pop(index)  # died without a record (killed)
                            yield {"path": None, "state": "failed",
                                   "error": f"job process died with exit code {proc.exitcode}"}
                    continue
                running.pop(index).join()
                yield record
            done = True
        finally:
            if not done:
                self._stop(running, results)

    def _stop(self, running: dict[int, Any], results: Any) -> None:
        """Interrupt the running jobs, wait for their records, kill what outlives the grace."""
        for proc in running.values():
            if proc.is_alive():
                os.kill(proc.pid, signal.SIGINT)
        deadline = time.monotonic() + self.grace_s
        while running and time.monotonic() < deadline:
            try:
                index, record = results.get(timeout=0.2)
            except queue.Empty:
                for index, proc in list(running.items()):
                    if not proc.is_alive():
                        running.pop(index)
                continue
            except KeyboardInterrupt:  # another Ctrl-C: stop waiting
                break
            self.interrupted.append(record)
            proc = running.pop(index, None)
            if proc is not None:
                proc.join(timeout=5)
        for proc in running.values():
            if proc.is_alive():
                proc.kill()
            proc.join(timeout=5)

    def close(self) -> None:
        """Nothing to release (each job's process ends with it)."""
        pass


#: how long a Dask client waits for its scheduler
CONNECT_TIMEOUT_S = 8.0


def scheduler_address(address: Any) -> Any:
    """A ``--scheduler`` address as Dask takes it: ``tcp://HOST:PORT`` (``HOST:PORT`` gets the
    ``tcp://``); anything else that is a string is refused naming the form (a Dask object,
    e.g. a ``LocalCluster``, passes through).

    >>> scheduler_address("127.0.0.1:8786")
    'tcp://127.0.0.1:8786'
    >>> scheduler_address("notaurl")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    workbench.core.fields.Refusal: --scheduler notaurl: not a scheduler address; allowed ...
    """
    from urllib.parse import urlsplit

    if not isinstance(address, str):
        return address
    text = address if "://" in address else f"tcp://{address}"
    why = (f"--scheduler {address}: not a scheduler address; allowed tcp://HOST:PORT (or "
           "HOST:PORT), PORT 1-65535")
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        raise Refusal(why) from None
    if parts.scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss") or not parts.hostname \
            or not port:
        raise Refusal(why)
    return text


def _probe(address: Any) -> None:
    """Refuse a ``tcp://host:port`` address that is no Dask scheduler, in seconds: one whose
    host refuses the connection (nothing listens; Dask's client would retry until its
    timeout), or one that accepts it but sends no handshake within
    :data:`CONNECT_TIMEOUT_S` (a scheduler greets at once; Dask's client would wait for ever,
    its ``timeout`` notwithstanding: measured with distributed 2025 on a bare listening
    socket). A host that cannot be reached at all is left to the client's timeout."""
    import socket
    from urllib.parse import urlsplit

    if not isinstance(address, str) or not address.startswith("tcp://"):
        return
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        return  # the client says what is wrong with it
    if not host or not port:
        return
    advice = "start one with 'dask scheduler' or check the address"
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S) as conn:
            conn.settimeout(CONNECT_TIMEOUT_S)
            greeting = conn.recv(1)
    except ConnectionRefusedError:
        raise Refusal(f"--scheduler {address}: no Dask scheduler answered (connection "
                      f"refused: nothing listens there); {advice}") from None
    except TimeoutError:
        greeting = None
    except OSError:
        return  # unreachable or unresolvable: the client's timeout gives its own line
    if not greeting:
        raise Refusal(f"--scheduler {address}: no Dask scheduler answered within "
                      f"{CONNECT_TIMEOUT_S:g} s (something listens there but sent no Dask "
                      f"handshake); {advice}")


class DaskExecutor:
    """Jobs as Dask tasks (one task = one LIGGGHTS job; give each worker one thread per job
    slot, e.g. ``dask worker --nthreads 1`` for serial jobs)."""

    name = "dask"

    def __init__(self, address: Any = None, cluster_file: str | Path | None = None):
        try:
            from distributed import Client
        except ImportError as exc:
            raise Refusal("--scheduler/--cluster need Dask: pip install "
                             "'granular-workbench[cluster]'") from exc
        self._cluster = None
        if cluster_file is not None:
            self._cluster = jobqueue_cluster(cluster_file)
            address = self._cluster
        if self._cluster is None:
            address = scheduler_address(address)
            _probe(address)
        try:  # an unreachable scheduler is one line within seconds, not a raw OSError at 30 s
            self.client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            if self._cluster is not None:
                self._cluster.close()
            raise Refusal(f"--scheduler {address}: no Dask scheduler answered within "
                          f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}); start one with "
                          "'dask scheduler' or check the address") from None
        self.jobs = max(1, sum(self.client.nthreads().values()))

    def map_unordered(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        """Submit ``fn(item)`` for every item as a Dask task (``pure=False``) and yield the results
        as they complete; a task's exception is raised here."""
        from distributed import as_completed as dask_completed

        futures = [self.client.submit(fn, item, pure=False) for item in items]
        for fut in dask_completed(futures):
            yield fut.result()

    def close(self) -> None:
        """Close the client, and the jobqueue cluster when this executor started one."""
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


JOBQUEUE_TYPES = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "sge": "SGECluster",
                  "lsf": "LSFCluster"}


def jobqueue_config(path: str | Path) -> tuple[str, int, dict[str, Any]]:
    """``(class name, number of batch jobs, keyword arguments)`` from a cluster TOML file::

        type = "slurm"          # slurm, pbs, sge or lsf
        jobs = 4                # batch jobs to start (cluster.scale(jobs=...))
        [options]               # passed to dask_jobqueue.<Type>Cluster(...)
        cores = 16
        processes = 16
        memory = "64GB"
        walltime = "02:00:00"
    """
    try:
        raw = tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise Refusal(f"--cluster {path}: no such cluster file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise Refusal(f"--cluster {path}: not a TOML cluster file ({exc})") from None
    kind = raw.get("type")
    if kind not in JOBQUEUE_TYPES:
        raise Refusal(f"{path}: type = {kind!r}; allowed one of "
                         + ", ".join(repr(k) for k in JOBQUEUE_TYPES))
    jobs = raw.get("jobs", 1)
    if not isinstance(jobs, int) or jobs < 1:
        raise Refusal(f"{path}: jobs = {jobs!r}; allowed an integer >= 1")
    unknown = set(raw) - {"type", "jobs", "options"}
    if unknown:
        raise Refusal(f"{path}: unknown key(s) {sorted(unknown)}; allowed type, jobs, "
                         "options")
    return JOBQUEUE_TYPES[kind], jobs, dict(raw.get("options", {}))


def jobqueue_cluster(path: str | Path):
    """A ``dask-jobqueue`` cluster from the cluster file ``path`` (:func:`jobqueue_config`), scaled
    to its ``jobs`` batch jobs; refused (:class:`~workbench.core.fields.Refusal`) without
    ``dask-jobqueue``."""
    cls_name, jobs, options = jobqueue_config(path)
    try:
        import dask_jobqueue
    except ImportError as exc:
        raise Refusal(f"{path}: a {cls_name} needs dask-jobqueue: pip install "
                         "'granular-workbench[jobqueue]' (or dask-jobqueue)") from exc
    cluster = getattr(dask_jobqueue, cls_name)(**options)
    cluster.scale(jobs=jobs)
    return cluster


def make_executor(jobs: int | None = None, np: int = 1, scheduler: Any = None,
                  cluster_file: str | Path | None = None):
    """The executor for the command-line options (local pool unless a scheduler is named)."""
    if scheduler is not None or cluster_file is not None:
        return DaskExecutor(scheduler, cluster_file)
    return LocalPool(jobs or default_jobs(np), np)
