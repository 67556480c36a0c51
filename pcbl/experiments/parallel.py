"""Independent jobs of an experiment or a sweep, run in this process, over local
processes or over a Ray cluster.

A :class:`Runner` maps a job function over job descriptions and returns the
results in job order, whatever the backend:

* ``inline`` -- one after the other in this process (``--workers 1``);
* ``processes`` -- a :class:`concurrent.futures.ProcessPoolExecutor` of ``workers``
  processes (``--workers N``);
* ``ray`` -- Ray tasks of one CPU each (``--ray [ADDRESS]``; the optional extra
  ``pcbl[ray]``).

The job function must be a top-level function (the processes and Ray import it by
name) and a pure function of its job: every job of the experiments draws its
randomness only from seeds in its own description, so the results, and the report
made of them, are the same whatever the backend and the number of workers (only
measured times differ: :data:`pcbl.experiments.TIMINGS`).

The processes start with the ``forkserver`` method where the platform has it
(Linux, macOS), else ``spawn`` (Windows): not ``fork``, which copies a process that
may hold threads (BLAS, Ray's, matplotlib's) and locks taken by them, and is no
longer Python's default from 3.14 on.  The fork server imports the experiment
modules once (:data:`PRELOAD`) and forks each worker from itself, so a worker starts
in milliseconds with numpy and the learners loaded, where ``spawn`` would import
them again in every worker.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from pcbl.core.limits import MAX_WORKERS
from sim2d.options import OptionError, Range, shown

WORKERS = Range(int, 1, MAX_WORKERS)
"""The valid ``--workers``."""
BACKENDS = ("inline", "processes", "ray")
PRELOAD = ("numpy", "pcbl.experiments", "pcbl.experiments.gait_learning",
           "pcbl.experiments.gait_speed", "pcbl.experiments.landmarks",
           "pcbl.experiments.tree_vs_brute", "pcbl.experiments.sweep")
"""Modules the fork server imports before it forks the workers."""
RAY_HINT = "pip install 'pcbl[ray]'"


def cores() -> int:
    """The cores this process may run on (its CPU affinity where the system says it,
    else the machine's): the default of ``--workers``."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                    # macOS, Windows
        return os.cpu_count() or 1


@dataclass(frozen=True)
class Runner:
    """How to run independent jobs: ``backend`` (:data:`BACKENDS`), the processes
    of ``processes``, the cluster ``address`` of ``ray`` (None: the one
    ``ray.init()`` finds, else a new local one)."""

    backend: str = "inline"
    workers: int = 1
    address: str | None = None

    def map(self, function: Callable[[Any], Any], jobs: Sequence[Any],
            progress: Callable[[str], None] | None = None, label: str = "",
            each: Callable[[int, Any], None] | None = None) -> list[Any]:
        """``[function(job) for job in jobs]``, run by the backend; as each job
        finishes (in any order), ``each(index, result)`` is called in this process
        and ``progress`` gets ``f"{label}{done}/{total}"``."""
        jobs = list(jobs)
        finished = 0

        def done(i: int, result: Any) -> None:
            nonlocal finished
            finished += 1
            if each is not None:
                each(i, result)
            if progress is not None:
                progress(f"{label}{finished}/{len(jobs)}")

        if self.backend == "ray":
            return _ray_map(function, jobs, self.address, done)
        if self.backend == "processes" and self.workers > 1 and len(jobs) > 1:
            return _process_map(function, jobs, min(self.workers, len(jobs)), done)
        results = []
        for i, job in enumerate(jobs):
            results.append(function(job))
            done(i, results[-1])
        return results


INLINE = Runner()
"""One job after the other, in this process."""


def runner(workers: int | None = None, ray: str | None = None) -> Runner:
    """The runner of ``--workers`` (None: :func:`cores`) or ``--ray`` (``ray``: an
    address, or ``"auto"`` for the cluster ``ray.init()`` finds or starts);
    OptionError for a count out of range or Ray not installed."""
    if ray is not None:
        if workers is not None:
            raise OptionError("--workers and --ray exclude each other: Ray runs as many "
                              "jobs at a time as its cluster has CPUs")
        if not ray.strip():
            raise OptionError("--ray ADDRESS: the address is empty (give none, or auto, for "
                              "the cluster ray.init() finds or starts)")
        require_ray()
        return Runner("ray", address=None if ray == "auto" else ray)
    if workers is None:
        workers = min(cores(), MAX_WORKERS)
    else:
        try:
            WORKERS.convert(workers)
        except ValueError as exc:
            raise OptionError(f"--workers {exc}") from None
    return Runner("processes" if workers > 1 else "inline", workers=workers)


def require_ray() -> None:
    """OptionError naming the extra to install when Ray is missing."""
    try:
        import ray  # noqa: F401
    except ImportError:
        raise OptionError(f"--ray needs Ray, which is not installed: {RAY_HINT}") from None


def _context():
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    context = multiprocessing.get_context(method)
    if method == "forkserver":
        context.set_forkserver_preload(list(PRELOAD))
    return context


def _process_map(function, jobs: list, workers: int, done: Callable[[int, Any], None]) -> list:
    results: list[Any] = [None] * len(jobs)
    with ProcessPoolExecutor(max_workers=workers, mp_context=_context(),
                             initializer=_worker_started) as pool:
        pending = {pool.submit(function, job): i for i, job in enumerate(jobs)}
        try:
            while pending:
                ready, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in ready:
                    i = pending.pop(future)
                    results[i] = future.result()          # a job's exception, raised here
                    done(i, results[i])
        except BaseException:                 # an error or Ctrl-C: drop the jobs not started
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return results


def _worker_started() -> None:
    """Ctrl-C, which the terminal sends to the workers too, ends a worker at once and
    quietly (no traceback of the job it was in); this process reports the interrupt.
    Where SIGINT is ignored (a job started with ``&`` by a shell script) it stays so,
    as in this process."""
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _interrupted)


def _interrupted(signum, frame) -> None:
    os._exit(130)


def _ray_map(function, jobs: list, address: str | None, done: Callable[[int, Any], None]) -> list:
    import ray

    started = not ray.is_initialized()
    if started:
        try:
            ray.init(address=address, include_dashboard=False, logging_level="warning",
                     log_to_driver=False)
        except ConnectionError as exc:          # no cluster at that address
            raise OptionError(f"--ray {shown(address)}: cannot join the cluster: {exc}") from None
    try:
        task = ray.remote(num_cpus=1)(function)
        refs = [task.remote(job) for job in jobs]
        index = {ref: i for i, ref in enumerate(refs)}
        results: list[Any] = [None] * len(jobs)
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                i = index[ref]
                results[i] = ray.get(ref)
                done(i, results[i])
        return results
    finally:
        if started:
            ray.shutdown()


__all__ = ["BACKENDS", "INLINE", "RAY_HINT", "Runner", "WORKERS", "cores", "require_ray",
           "runner"]
