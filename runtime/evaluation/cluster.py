"""``vlbc eval --cluster ADDRESS``: the episodes on a Dask distributed cluster.

The cluster only replaces the local process pool: :func:`connect_cluster` connects to
the scheduler, waits for a worker and checks every worker (one thread each, the same
vlbc version, commit and pinned versions as this process), and
:meth:`ClusterSession.results` yields the episodes' results in the order of the jobs,
as the local pool does, whatever order the workers finish them in. Progress, the
episode stream, ``--resume`` and the eval JSON stay :func:`.evaluate.evaluate_many`'s.
Each episode depends only on its own seed, so a cluster run equals the local run seed
for seed.

``distributed`` is the optional extra ``cluster`` and is imported only here, when a
cluster is asked for: ``import vlbc`` never needs it.
"""

from __future__ import annotations

import asyncio
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from vlbc.compiler.errors import VlbcError
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime.evaluation.environment import environment

if TYPE_CHECKING:
    from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult

CONNECT_TIMEOUT_S = 10.0
"""How long :func:`connect_cluster` waits for the scheduler, then for a first worker."""

INSTALL_HINT = "pip install -c constraints.txt -e '.[cluster]'"
"""The command that installs the optional extra ``cluster`` (dask and distributed)."""

MACHINE_KEYS = ("platform", "machine", "cpu", "cpus")
"""The keys of :func:`.environment.environment` that may differ between the client and a worker;
every other one (vlbc's version, the source commit, Python, the pinned distributions' versions,
the numeric kernels) and ``MUJOCO_GL`` must be the same."""


class ClusterExtraMissingError(VlbcError):
    """``--cluster`` without the optional extra ``cluster`` (``distributed`` not importable).

    Args:
        problem: the import error.
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        super().__init__(
            f"--cluster needs the optional extra 'cluster' (dask and distributed; {problem}):"
            f" install it with `{INSTALL_HINT}`, or run without --cluster (the local pool, --workers N)"
        )


class ClusterUnreachableError(VlbcError):
    """No Dask scheduler answered at the address within the timeout.

    Args:
        address: the scheduler's address as given.
        timeout_s: how long the connection was tried.
        problem: what the connection attempt said.
    """

    def __init__(self, address: str, timeout_s: float, problem: str) -> None:
        self.address = address
        self.timeout_s = timeout_s
        self.problem = problem
        super().__init__(
            f"no Dask scheduler reachable at {address!r} within {timeout_s:g} s ({problem}); start one with"
            " `dask scheduler` and give its address as tcp://HOST:8786 (docs/cluster.md)"
        )


class ClusterNoWorkersError(VlbcError):
    """The scheduler answered but has no worker to run episodes on.

    Args:
        address: the scheduler's address.
        timeout_s: how long a first worker was waited for.
    """

    def __init__(self, address: str, timeout_s: float) -> None:
        self.address = address
        self.timeout_s = timeout_s
        super().__init__(
            f"the Dask scheduler at {address!r} has no worker after {timeout_s:g} s; start workers with"
            f" `MUJOCO_GL=egl dask worker {address} --nthreads 1 --nworkers N` (docs/cluster.md)"
        )


class ClusterThreadsError(VlbcError):
    """Workers with more than one thread (episodes in one process must run one at a time).

    Args:
        address: the scheduler's address.
        threads: each offending worker's address and its thread count.
    """

    def __init__(self, address: str, threads: Mapping[str, int]) -> None:
        self.address = address
        self.threads = dict(threads)
        listed = ", ".join(f"{worker} ({n} threads)" for worker, n in sorted(self.threads.items()))
        super().__init__(
            f"workers of the Dask cluster at {address!r} run several threads: {listed}; vlbc runs one"
            " episode per worker process: start them with `dask worker ... --nthreads 1 --nworkers N`"
        )


@dataclass(frozen=True)
class Mismatch:
    """One value of a worker's :func:`worker_identity` that differs from the client's."""

    worker: str
    key: str
    worker_value: str
    client_value: str

    def __str__(self) -> str:
        return f"{self.worker}: {self.key} {self.worker_value!r} (client: {self.client_value!r})"


class ClusterVersionMismatchError(VlbcError):
    """Workers that run another vlbc (version, commit, pinned packages or renderer) than the client.

    Args:
        address: the scheduler's address.
        mismatches: every differing value of every worker.
    """

    def __init__(self, address: str, mismatches: Sequence[Mismatch]) -> None:
        self.address = address
        self.mismatches = tuple(mismatches)
        listed = "; ".join(str(m) for m in self.mismatches)
        super().__init__(
            f"workers of the Dask cluster at {address!r} differ from this process: {listed}; every worker"
            f" needs the same vlbc checkout and `{INSTALL_HINT}` as the client, and MUJOCO_GL=egl"
        )


class ClusterArgumentError(VlbcError):
    """``--cluster`` with an option it cannot go with.

    Args:
        option: the option given with ``--cluster``.
        reason: why they do not go together.
    """

    def __init__(self, option: str, reason: str) -> None:
        self.option = option
        self.reason = reason
        super().__init__(f"--cluster with {option}: {reason}")


def worker_identity() -> dict[str, str]:
    """What must be the same on a worker as on the client: :func:`.environment.environment` less
    :data:`MACHINE_KEYS`, and ``MUJOCO_GL`` (run on each worker and on the client)."""
    identity = {key: value for key, value in environment().items() if key not in MACHINE_KEYS}
    identity["MUJOCO_GL"] = os.environ.get("MUJOCO_GL", "")
    return identity


def _identity_on_worker() -> dict[str, str]:
    # sent by reference: the worker runs its own module's worker_identity
    return worker_identity()


def mismatches(worker: str, identity: Mapping[str, str], client: Mapping[str, str]) -> list[Mismatch]:
    """Where a worker's identity differs from the client's (a key one side lacks counts as differing)."""
    keys = [*client, *(key for key in identity if key not in client)]
    return [
        Mismatch(worker, key, identity.get(key, "missing"), client.get(key, "missing"))
        for key in keys
        if identity.get(key, "missing") != client.get(key, "missing")
    ]


def run_checked(
    tree: TreeIR, config: EpisodeConfig, client: Mapping[str, str], address: str
) -> EpisodeResult:
    """One episode on a worker, refused if this worker is not the client's vlbc (a late joiner).

    Raises:
        ClusterVersionMismatchError: this worker differs from the client.
    """
    from vlbc.runtime.evaluation.episode import run_episode

    differing = mismatches(_this_worker(), worker_identity(), client)
    if differing:
        raise ClusterVersionMismatchError(address, differing)
    return run_episode(tree, config)


def _this_worker() -> str:
    from distributed import get_worker

    try:
        return str(get_worker().address)
    except ValueError:  # not on a worker (called directly)
        return "this process"


@dataclass(frozen=True)
class ClusterInfo:
    """What an eval JSON records of the cluster that ran it (``environment.cluster``).

    Attributes:
        address: the scheduler's address as given.
        workers: the worker processes connected when the evaluation started.
        hosts: the machines they ran on (their hosts, sorted, each once).
    """

    address: str
    workers: int
    hosts: tuple[str, ...]

    def to_json(self) -> dict[str, object]:
        """``{"address": ..., "workers": N, "hosts": [...]}``."""
        return {"address": self.address, "workers": self.workers, "hosts": list(self.hosts)}


class ClusterSession:
    """A connected and checked Dask client; :func:`connect_cluster` makes one.

    Args:
        client: the ``distributed.Client``.
        info: the scheduler's address and the number of workers it had when checked.
        identity: the client's :func:`worker_identity`, which every task checks again.
    """

    def __init__(self, client: Any, info: ClusterInfo, identity: Mapping[str, str]) -> None:
        self.client = client
        self.info = info
        self.identity = dict(identity)

    def results(self, jobs: Sequence[tuple[TreeIR, EpisodeConfig]]) -> Iterator[EpisodeResult]:
        """Submit every job, then yield their results in the jobs' order (as the local pool does).

        An episode's exception is raised here as the local pool raises it; on any exit
        before the end (an error, Ctrl-C, the caller stopping) the episodes not yet
        yielded are cancelled.
        """
        futures = [
            self.client.submit(
                run_checked,
                tree,
                config,
                self.identity,
                self.info.address,
                pure=False,
                priority=len(jobs) - index,  # the earliest job first, as the local pool starts them
            )
            for index, (tree, config) in enumerate(jobs)
        ]
        try:
            for future in futures:
                yield future.result()
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster keeps running)."""
        self.client.close()


def connect_cluster(address: str, timeout_s: float | None = None) -> ClusterSession:
    """Connect to the Dask scheduler at ``address`` and check its workers.

    Args:
        address: the scheduler, e.g. ``tcp://HOST:8786``.
        timeout_s: how long to wait for the scheduler, then for a first worker
            (None: :data:`CONNECT_TIMEOUT_S`).

    Raises:
        ClusterExtraMissingError: ``distributed`` is not installed.
        ClusterUnreachableError: no scheduler answered in time (or the address is not one).
        ClusterNoWorkersError: the scheduler has no worker after ``timeout_s``.
        ClusterThreadsError: a worker runs more than one thread.
        ClusterVersionMismatchError: a worker differs from this process (:func:`worker_identity`).
    """
    try:
        import distributed
    except ImportError as exc:
        raise ClusterExtraMissingError(str(exc)) from None
    timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
    try:
        if not _in_event_loop():  # (a notebook's: the Client itself then says what is wrong)
            # probe first: a Client whose start failed leaves a thread that prints a traceback at exit
            asyncio.run(_probe(address, timeout_s))
        client = distributed.Client(address, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ClusterUnreachableError(address, timeout_s, _one_line(exc)) from None
    try:
        return _checked(client, address, timeout_s)
    except BaseException:
        client.close()
        raise


def _in_event_loop() -> bool:
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return False
    return True


async def _probe(address: str, timeout_s: float) -> None:
    from distributed.comm import connect

    comm = await connect(address, timeout=timeout_s)
    await comm.close()


def _checked(client: Any, address: str, timeout_s: float) -> ClusterSession:
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        raise ClusterNoWorkersError(address, timeout_s) from None
    threads = {str(worker): int(n) for worker, n in client.nthreads().items()}
    several = {worker: n for worker, n in threads.items() if n != 1}
    if several:
        raise ClusterThreadsError(address, several)
    identity = worker_identity()
    differing: list[Mismatch] = []
    for worker, theirs in sorted(client.run(_identity_on_worker, on_error="return").items()):
        if isinstance(theirs, BaseException):
            problem = f"cannot run vlbc: {_one_line(theirs)}"
            differing.append(Mismatch(str(worker), "vlbc", problem, identity.get("vlbc", "")))
        else:
            differing += mismatches(str(worker), theirs, identity)
    if differing:
        raise ClusterVersionMismatchError(address, differing)
    from distributed.comm import get_address_host

    hosts = tuple(sorted({str(get_address_host(worker)) for worker in threads}))
    return ClusterSession(client, ClusterInfo(address, len(threads), hosts), identity)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return f"{type(exc).__name__}: {text}"
