"""A vectorized env that steps its envs on several cores at once.

Stable-baselines3 offers two vectorized envs: ``DummyVecEnv`` steps every env
in the training process, one after the other, so the simulation uses one core;
``SubprocVecEnv`` gives every env its own process, and with 16 envs on two
cores the pipes and context switches cost more than the parallelism gains.
:class:`WorkerVecEnv` sits between them. It splits the envs into ``n_workers``
contiguous shares, each stepped by a ``DummyVecEnv`` of its own: the first in
the training process itself, the others in worker processes, all at the same
time. With two cores that is one worker process beside the training process.
The policy update still runs in the training process alone.

The envs are the same objects, seeded the same way and reset on the same steps
as in one ``DummyVecEnv``, so training with it gives the same numbers, bit for
bit (``tests/test_vecenv.py`` checks it step by step and on a short training
run); only the wall time differs (``benchmarks/bench_train.py --vec-env
dummy,workers``).
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnv

from go1study._validate import check_int


def _serve(venv: DummyVecEnv, cmd: str, data):
    """Run one command on a share of the envs and return the reply."""
    if cmd == "step":
        venv.step_async(data)
        return venv.step_wait()
    if cmd == "reset":
        seeds, options = data
        venv._seeds, venv._options = list(seeds), list(options)
        obs = venv.reset()
        return obs, list(venv.reset_infos)
    if cmd == "get_spaces":
        return venv.observation_space, venv.action_space, venv.metadata
    if cmd == "get_attr":
        return venv.get_attr(data[0], data[1])
    if cmd == "set_attr":
        return venv.set_attr(data[0], data[1], data[2])
    if cmd == "env_method":
        name, args, kwargs, idx = data
        return venv.env_method(name, *args, indices=idx, **kwargs)
    if cmd == "is_wrapped":
        return venv.env_is_wrapped(data[0], data[1])
    if cmd == "render":
        return venv.get_images()
    if cmd == "close":
        return venv.close()
    if cmd == "call":
        name, args = data
        return getattr(venv, name)(*args)
    raise NotImplementedError(f"WorkerVecEnv: unknown command {cmd!r}")


#: How long a process polls a pipe before it blocks on it (s). A blocked process that is woken
#: by the other side's message costs a wake-up on every control step, which on a small virtual
#: machine is as long as the step itself; polling through one step avoids it and costs a core only
#: while a reply is due (``benchmarks/bench_train.py`` measures the whole).
SPIN_S = 0.005


def _spin(conn, seconds: float = SPIN_S) -> None:
    """Poll ``conn`` until a message is there or ``seconds`` have passed (then ``recv`` blocks)."""
    end = time.perf_counter() + seconds
    while not conn.poll(0) and time.perf_counter() < end:
        pass


def _worker(remote, parent_remote, env_fns_wrapper) -> None:
    parent_remote.close()
    share_cls, env_fns, spin_s = env_fns_wrapper.var
    venv = share_cls(env_fns)
    try:
        while True:
            try:
                _spin(remote, spin_s)
                cmd, data = remote.recv()
            except EOFError:
                break
            remote.send(_serve(venv, cmd, data))
            if cmd == "close":
                break
    except KeyboardInterrupt:
        pass
    finally:
        remote.close()


class _Here:
    """The share stepped in the training process itself, behind the same send/recv as a pipe:
    ``send`` keeps the command, ``recv`` runs it. Receiving from it first lets the training
    process step its own share while the workers step theirs."""

    def __init__(self, env_fns, share_cls=DummyVecEnv):
        self.venv = share_cls(env_fns)
        self._pending = None

    def send(self, message) -> None:
        self._pending = message

    def recv(self):
        cmd, data = self._pending
        self._pending = None
        return _serve(self.venv, cmd, data)

    def close(self) -> None:
        pass


def split(n_envs: int, n_workers: int) -> list[range]:
    """Contiguous shares of ``range(n_envs)`` for ``n_workers`` workers, sizes differing by at most 1."""
    check_int("n_envs", n_envs, min_value=1)
    check_int("n_workers", n_workers, min_value=1, max_value=n_envs)
    base, extra = divmod(n_envs, n_workers)
    out, start = [], 0
    for w in range(n_workers):
        size = base + (1 if w < extra else 0)
        out.append(range(start, start + size))
        start += size
    return out


class WorkerVecEnv(VecEnv):
    """The envs split into ``n_workers`` contiguous shares, each stepped by its own ``DummyVecEnv``:
    the first in this process, the others in worker processes, all at once.

    Use it as ``vec_env_cls`` of ``stable_baselines3.common.env_util.make_vec_env`` with
    ``vec_env_kwargs={"n_workers": k}``, or directly with a list of env factories. Under the
    ``forkserver`` and ``spawn`` start methods a script that makes one needs the usual
    ``if __name__ == "__main__":`` guard (notebooks and ``python -m go1study.rl`` have it).

    Args:
        env_fns: one callable per env, each returning a new ``gymnasium.Env``.
        n_workers: how many shares, this process included (1 to ``len(env_fns)``; 1 is a plain
            ``DummyVecEnv``); one per core is the point.
        start_method: multiprocessing start method; ``forkserver`` where available (safe
            beside torch's threads), else ``spawn``.
        share_cls: builds one share's vectorized env from its slice of ``env_fns`` (default
            ``DummyVecEnv``; :func:`go1study.batchenv.make` passes one that steps the share in C).
        spin_s: how long a worker polls for the next command before it blocks (:data:`SPIN_S`).
    """

    def __init__(self, env_fns, n_workers=2, start_method=None, share_cls=DummyVecEnv, spin_s=SPIN_S):
        env_fns = list(env_fns)
        if not env_fns:
            raise ValueError("WorkerVecEnv needs at least one env factory, got an empty list")
        self.shares = split(len(env_fns), n_workers)
        self.waiting, self.closed = False, False
        self.processes = []
        self.remotes: list = [_Here([env_fns[i] for i in self.shares[0]], share_cls)]
        if len(self.shares) > 1:
            if start_method is None:
                start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
            ctx = mp.get_context(start_method)
            for share in self.shares[1:]:
                remote, work_remote = ctx.Pipe()
                fns = CloudpickleWrapper((share_cls, [env_fns[i] for i in share], spin_s))
                proc = ctx.Process(target=_worker, args=(work_remote, remote, fns), daemon=True)
                proc.start()
                work_remote.close()
                self.remotes.append(remote)
                self.processes.append(proc)
        for remote, proc in zip(self.remotes[1:], self.processes):
            try:
                remote.send(("get_spaces", None))
                remote.recv()
            except (EOFError, ConnectionResetError, BrokenPipeError) as err:
                self.close()
                raise RuntimeError(
                    f"WorkerVecEnv: a worker process exited while starting (exit code {proc.exitcode}). "
                    f"Under the {start_method!r} start method each worker imports the main script again, so a "
                    "script that trains with vec_env='workers' must do so under `if __name__ == \"__main__\":`; "
                    "or train with vec_env='dummy', which gives the same numbers on one core.") from err
        here = self.remotes[0].venv
        super().__init__(len(env_fns), here.observation_space, here.action_space)
        self.metadata = here.metadata

    # -- stepping ---------------------------------------------------------
    def step_async(self, actions: np.ndarray) -> None:
        # The workers start at once; this process's own share steps when step_wait receives from it.
        for remote, share in zip(self.remotes, self.shares):
            remote.send(("step", actions[share.start:share.stop]))
        self.waiting = True

    def step_wait(self):
        results = [self.remotes[0].recv()]
        for remote in self.remotes[1:]:
            _spin(remote)
            results.append(remote.recv())
        self.waiting = False
        obs = np.concatenate([r[0] for r in results])
        rews = np.concatenate([r[1] for r in results])
        dones = np.concatenate([r[2] for r in results])
        infos = [info for r in results for info in r[3]]
        return obs, rews, dones, infos

    def call_shares(self, method_name: str, args_per_share: Sequence[tuple], *,
                    meanwhile: Callable[[], None] | None = None) -> list[Any]:
        """Call ``method_name(*args)`` on every share's vectorized env at once; the replies in share order.

        The workers start first; this process then calls ``meanwhile()`` (if given) and runs its
        own share, as a step does."""
        if len(args_per_share) != len(self.remotes):
            raise ValueError(f"call_shares needs one argument tuple per share ({len(self.remotes)}), "
                             f"got {len(args_per_share)}")
        for remote, args in zip(self.remotes[1:], args_per_share[1:]):
            remote.send(("call", (method_name, tuple(args))))
        if meanwhile is not None:
            meanwhile()
        replies = [getattr(self.remotes[0].venv, method_name)(*args_per_share[0])]
        for remote in self.remotes[1:]:
            _spin(remote)
            replies.append(remote.recv())
        return replies

    def reset(self):
        for remote, share in zip(self.remotes, self.shares):
            remote.send(("reset", ([self._seeds[i] for i in share], [self._options[i] for i in share])))
        results = [remote.recv() for remote in self.remotes]
        self.reset_infos = [info for r in results for info in r[1]]
        self._reset_seeds()
        self._reset_options()
        return np.concatenate([r[0] for r in results])

    def close(self) -> None:
        if self.closed:
            return
        if self.waiting:
            for remote in self.remotes:
                remote.recv()
        for remote in self.remotes:
            try:
                remote.send(("close", None))
                remote.recv()
            except (BrokenPipeError, EOFError, ConnectionResetError):
                pass
        for proc in self.processes:
            proc.join(timeout=10)
        for remote in self.remotes:
            remote.close()
        self.closed = True

    # -- attribute access, routed to the worker that holds each env -----------
    def _route(self, indices) -> list[tuple[int, list[int]]]:
        """(worker, local indices) pairs for global ``indices``, in the order given."""
        routes: list[tuple[int, list[int]]] = []
        for i in self._get_indices(indices):
            w = next(k for k, share in enumerate(self.shares) if i in share)
            local = i - self.shares[w].start
            if routes and routes[-1][0] == w:
                routes[-1][1].append(local)
            else:
                routes.append((w, [local]))
        return routes

    def _ask(self, cmd: str, make_data, indices) -> list[Any]:
        out: list[Any] = []
        for w, local in self._route(indices):
            self.remotes[w].send((cmd, make_data(local)))
            out.extend(self.remotes[w].recv())
        return out

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return self._ask("get_attr", lambda idx: (attr_name, idx), indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for w, local in self._route(indices):
            self.remotes[w].send(("set_attr", (attr_name, value, local)))
            self.remotes[w].recv()

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return self._ask("env_method", lambda idx: (method_name, method_args, method_kwargs, idx), indices)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return self._ask("is_wrapped", lambda idx: (wrapper_class, idx), indices)

    def get_images(self) -> Sequence[np.ndarray | None]:
        out: list = []
        for remote in self.remotes:
            remote.send(("render", None))
            out.extend(remote.recv())
        return out

