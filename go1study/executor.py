"""Where batches of independent trials run: in this process, on a local process pool, or on Dask.

One setting picks the back-end, the keyword ``executor=`` of the functions that run trials, or
else the environment variable ``GO1STUDY_EXECUTOR`` (read beside ``GO1STUDY_FAST``):

* ``inline`` (the default): one trial after the other, in this process;
* ``processes`` or ``processes:N``: N worker processes on this machine (default one per core);
* ``dask`` or ``dask:N``: a Dask ``LocalCluster`` of N single-threaded worker processes;
  ``dask:ADDRESS`` (e.g. ``dask:tcp://10.0.0.5:8786``): the scheduler at that address, for
  instance one started by ``dask-jobqueue`` on a SLURM cluster. Needs the ``[cluster]`` extra.

:func:`run` hands the results back in the caller's order, and calls ``on_result`` in this
process as each one finishes, so the caller can store it (the trial cache writes it atomically)
and a tqdm bar counts trials as they finish, whatever the back-end. A trial that raises, or
whose worker process dies, becomes a :class:`TrialFailure` in its place; the others go on.

Workers × rollout threads never exceed the cores: each worker runs its trials with
:data:`THREADS_ENV` set to ``cores // workers`` (at least 1), which :func:`rollout_threads`
reads (the MPC planner's thread count; its plans do not depend on it), and with torch limited
to as many threads.
"""

from __future__ import annotations

import atexit
import multiprocessing as mp
import os
import sys
import traceback
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from go1study._validate import check_choice, check_int

#: The environment variable that picks the back-end when no ``executor=`` is given.
ENV_VAR = "GO1STUDY_EXECUTOR"
#: Rollout threads a trial may use; set by the executor in each worker (see :func:`rollout_threads`).
THREADS_ENV = "GO1STUDY_ROLLOUT_THREADS"
KINDS = ("inline", "processes", "dask")


@dataclass(frozen=True)
class ExecutorConfig:
    """Which back-end runs a batch of trials, and how many workers it has."""

    kind: str = "inline"
    """``inline`` (this process, in order), ``processes`` (a local pool) or ``dask``."""
    workers: int = 0
    """Worker processes of ``processes`` or of a Dask ``LocalCluster``; 0: one per core."""
    address: str | None = None
    """Dask only: a scheduler address to connect to; None starts a ``LocalCluster``."""

    def __post_init__(self):
        check_choice("ExecutorConfig.kind", self.kind, KINDS)
        check_int("ExecutorConfig.workers", self.workers, min_value=0, max_value=4096)
        if self.address is not None and self.kind != "dask":
            raise ValueError(f"ExecutorConfig.address is for kind='dask' only, got kind={self.kind!r} "
                             f"with address={self.address!r}")

    @property
    def n_workers(self) -> int:
        """Workers of a local back-end (1 for ``inline``)."""
        if self.kind == "inline":
            return 1
        return self.workers or (os.cpu_count() or 1)


def parse(text: str) -> ExecutorConfig:
    """An :class:`ExecutorConfig` from ``inline``, ``processes[:N]`` or ``dask[:N|:ADDRESS]``."""
    if not isinstance(text, str):
        raise TypeError(f"{ENV_VAR} must be a string, got {text!r}")
    kind, _, arg = text.strip().partition(":")
    kind = kind.strip().lower() or "inline"
    allowed = "inline, processes, processes:N, dask, dask:N or dask:ADDRESS"
    if kind not in KINDS:
        raise ValueError(f"{ENV_VAR} must be {allowed}, got {text!r}")
    if not arg:
        return ExecutorConfig(kind=kind)
    if arg.isdigit() and kind != "inline" and int(arg) >= 1:
        return ExecutorConfig(kind=kind, workers=int(arg))
    if kind == "dask" and not arg.isdigit():
        return ExecutorConfig(kind=kind, address=arg)
    raise ValueError(f"{ENV_VAR} must be {allowed} (N a positive worker count), got {text!r}")


def from_env() -> ExecutorConfig:
    """The back-end :data:`ENV_VAR` asks for (``inline`` when it is unset or empty)."""
    return parse(os.environ.get(ENV_VAR, ""))


def resolve(executor: str | ExecutorConfig | None = None) -> ExecutorConfig:
    """The back-end for ``executor``: a config, a setting string, or None (the environment's)."""
    if executor is None:
        return from_env()
    if isinstance(executor, ExecutorConfig):
        return executor
    if isinstance(executor, str):
        return parse(executor)
    raise TypeError(f"executor must be an ExecutorConfig, a string such as 'dask:2', or None, got {executor!r}")


def rollout_threads() -> int:
    """Threads a trial may use for rollouts here: :data:`THREADS_ENV` if set, else every core."""
    value = os.environ.get(THREADS_ENV, "").strip()
    if value:
        if not value.isdigit() or int(value) < 1:
            raise ValueError(f"{THREADS_ENV} must be a positive integer, got {value!r}")
        return int(value)
    return os.cpu_count() or 1


def threads_per_worker(n_workers: int, cores: int | None = None) -> int:
    """Rollout threads for each of ``n_workers`` sharing ``cores``: ``cores // n_workers``, at least 1."""
    cores = cores or os.cpu_count() or 1
    return max(1, cores // max(1, n_workers))


@dataclass(frozen=True)
class TrialFailure:
    """Stands in the results for a trial that raised or whose worker died."""

    index: int
    """Position of the trial in the batch."""
    error: str
    """What happened: the traceback, or how the worker died."""

    def __str__(self) -> str:
        return f"trial {self.index} failed: {self.error.strip().splitlines()[-1] if self.error.strip() else '?'}"


def _limit_threads(threads: int) -> None:
    """Cap the thread pools a trial may start in this worker process."""
    for name in (THREADS_ENV, "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[name] = str(threads)
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)


def _call(fn: Callable, item: Any, threads: int) -> Any:
    """Run one trial in a worker with its thread budget."""
    _limit_threads(threads)
    return fn(item)


# --------------------------------------------------------------------------------------
# Back-ends: each yields (index, ok, value or error text) as trials finish
# --------------------------------------------------------------------------------------
def _run_inline(fn, items):
    for i, item in enumerate(items):
        try:
            yield i, True, fn(item)
        except Exception:  # noqa: BLE001 - recorded as the trial's failure, as on the other back-ends
            yield i, False, traceback.format_exc()


def _pool_worker(conn, threads: int) -> None:
    import cloudpickle

    _limit_threads(threads)
    while True:
        try:
            message = conn.recv_bytes()
        except (EOFError, OSError):
            break
        index, fn, item = cloudpickle.loads(message)
        try:
            reply = cloudpickle.dumps((index, True, fn(item)))
        except Exception:  # noqa: BLE001
            reply = cloudpickle.dumps((index, False, traceback.format_exc()))
        conn.send_bytes(reply)


class _Worker:
    def __init__(self, ctx, threads: int):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_pool_worker, args=(child, threads), daemon=True)
        self.proc.start()
        child.close()
        self.index: int | None = None

    def give(self, index: int, payload: bytes) -> None:
        self.index = index
        self.conn.send_bytes(payload)

    def stop(self) -> None:
        self.conn.close()
        self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()


def _run_processes(fn, items, n_workers: int, threads: int):
    """A pool that knows which trial each worker holds, so a dead worker fails only that trial."""
    import cloudpickle
    from multiprocessing.connection import wait

    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    todo = deque((i, cloudpickle.dumps((i, fn, item))) for i, item in enumerate(items))
    workers = [_Worker(ctx, threads) for _ in range(min(n_workers, len(todo)))]
    try:
        for w in workers:
            w.give(*todo.popleft())
        while any(w.index is not None for w in workers):
            busy = [w for w in workers if w.index is not None]
            ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
            for w in busy:
                if w.conn not in ready and w.proc.sentinel not in ready:
                    continue
                try:
                    reply = cloudpickle.loads(w.conn.recv_bytes())
                except (EOFError, OSError):  # the worker died with its trial: replace it
                    w.proc.join()
                    reply = (w.index, False, f"the worker process died (exit code {w.proc.exitcode})")
                    slot = workers.index(w)
                    w = workers[slot] = _Worker(ctx, threads)
                w.index = None
                yield reply
                if todo:
                    w.give(*todo.popleft())
    finally:
        for w in workers:
            w.stop()


_CLIENTS: dict[ExecutorConfig, Any] = {}


def dask_client(cfg: ExecutorConfig):
    """The Dask client for ``cfg`` (kept open for the next batch; closed at exit).

    A ``LocalCluster`` has single-threaded worker processes; its scheduler gives each worker one
    trial at a time and retries a trial whose worker died once before calling it failed.
    """
    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError as err:
        raise ImportError("the dask executor needs the cluster extra: pip install -e '.[cluster]'") from err
    client = _CLIENTS.get(cfg)
    if client is not None and client.status == "running":
        return client
    if cfg.address is not None:
        client = Client(cfg.address)
    else:
        n = cfg.n_workers
        with dask.config.set({"distributed.scheduler.worker-saturation": 1.0,
                              "distributed.scheduler.allowed-failures": 1}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   env={THREADS_ENV: str(threads_per_worker(n))})
            client = Client(cluster)
    _CLIENTS[cfg] = client
    return client


def _dask_threads(client) -> int:
    """Rollout threads per trial on a running cluster: the fewest cores per task slot of any host."""
    info = client.scheduler_info(n_workers=-1)["workers"]
    if not info:
        return 1
    cores = client.run(os.cpu_count)
    slots: dict[str, int] = {}
    host_cores: dict[str, int] = {}
    for addr, w in info.items():
        slots[w["host"]] = slots.get(w["host"], 0) + w["nthreads"]
        host_cores[w["host"]] = cores.get(addr) or 1
    return min(threads_per_worker(slots[h], host_cores[h]) for h in slots)


def _run_dask(fn, items, cfg: ExecutorConfig):
    from distributed import as_completed

    client = dask_client(cfg)
    threads = threads_per_worker(cfg.n_workers) if cfg.address is None else _dask_threads(client)
    futures = [client.submit(_call, fn, item, threads, pure=False, key=f"go1study-trial-{i}-{os.urandom(6).hex()}")
               for i, item in enumerate(items)]
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for future in as_completed(futures):
            i = index[future.key]
            try:
                value = future.result()
            except Exception as err:  # noqa: BLE001 - a raising trial or a KilledWorker
                yield i, False, "".join(traceback.format_exception_only(type(err), err))
            else:
                yield i, True, value
            future.release()
    finally:
        client.cancel([f for f in futures if not f.done()])


@atexit.register
def close() -> None:
    """Close the Dask clients (and their local clusters) this process opened."""
    while _CLIENTS:
        _, client = _CLIENTS.popitem()
        cluster = client.cluster
        client.close()
        if cluster is not None:
            cluster.close()


# --------------------------------------------------------------------------------------
# The interface
# --------------------------------------------------------------------------------------
def run(fn: Callable[[Any], Any], items: Iterable[Any], *, executor: str | ExecutorConfig | None = None,
        on_result: Callable[[int, Any], None] | None = None, progress: bool = False,
        desc: str = "trials") -> list:
    """``[fn(item) for item in items]`` on the chosen back-end.

    Args:
        fn: the trial; picklable (a module-level function or a ``functools.partial`` of one) for
            the process back-ends. The same items give the same results on every back-end.
        items: one per trial.
        executor: an :class:`ExecutorConfig`, a setting such as ``"dask:2"``, or None for
            :data:`ENV_VAR`'s.
        on_result: called here as ``on_result(index, value)`` as each trial finishes, in the order
            they finish (store results there, so an interrupted batch loses none).
        progress: a tqdm bar that counts finished trials.
        desc: the bar's label.

    Returns:
        One entry per item, in order: ``fn(item)``, or a :class:`TrialFailure` where the trial
        raised or its worker died (``on_result`` is not called for those).
    """
    cfg = resolve(executor)
    items = list(items)
    if not items:
        return []
    if cfg.kind == "inline":
        stream = _run_inline(fn, items)
    elif cfg.kind == "processes":
        n = min(cfg.n_workers, len(items))
        stream = _run_processes(fn, items, n, threads_per_worker(cfg.n_workers))
    else:
        stream = _run_dask(fn, items, cfg)
    bar = None
    if progress:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # tqdm.auto warns where ipywidgets is missing
            from tqdm.auto import tqdm

            bar = tqdm(total=len(items), desc=desc, unit="trial")
    results: list = [None] * len(items)
    try:
        for i, ok, value in stream:
            if ok:
                results[i] = value
                if on_result is not None:
                    on_result(i, value)
            else:
                results[i] = TrialFailure(index=i, error=value)
            if bar is not None:
                bar.update(1)
    finally:
        stream.close()
        if bar is not None:
            bar.close()
    return results


def failures(results: list) -> list[TrialFailure]:
    """The :class:`TrialFailure` entries of ``run``'s results."""
    return [r for r in results if isinstance(r, TrialFailure)]
