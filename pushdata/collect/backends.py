"""Where trajectories are collected: local worker processes (default) or a Ray cluster.

Both backends yield :class:`~pushdata.format.records.TrajectoryRecord` objects **in the order of the requested
indices**, and each trajectory is a pure function of ``(shape, sim config, build seed, index)``, so the
data does not depend on the backend or the number of workers.

Local workers end with the build process, even when it is killed with SIGKILL (:func:`_follow_parent`);
an unreachable Ray address fails within seconds (:func:`check_ray_address`).
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from pushdata.collect.trajectory import CollectConfig, collect_trajectory
from pushdata.errors import ConfigError, MissingDependencyError, SimulationError
from pushdata.format.records import TrajectoryRecord
from pushdata.shapes.shape import Shape
from pushdata.sim.config import SimConfig
from pushdata.sim.simulator import PushSim

__all__ = ["BACKENDS", "RAY_CONNECT_TIMEOUT_S", "check_ray_address", "run_trajectories", "collect"]

BACKENDS = ("local", "ray")

_WORKER_SIM: Any = None
_PR_SET_PDEATHSIG = 1


def _init_worker(shape_dict: dict[str, Any], sim_config_dict: dict[str, Any], parent: int | None = None) -> None:
    global _WORKER_SIM

    if parent is not None:
        _follow_parent(parent)
    _WORKER_SIM = PushSim(Shape.from_dict(shape_dict), SimConfig.from_dict(sim_config_dict))


def _follow_parent(parent: int) -> None:
    """Make this worker process end when the build process ``parent`` ends, however it ends (SIGKILL too).

    On Linux the kernel delivers SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``); everywhere a
    daemon thread also checks twice a second that the parent is still ours and exits otherwise.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the thread below still watches
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="pushctl-parent-watch", daemon=True).start()


def _worker_collect(job: tuple[int, dict[str, Any]]) -> TrajectoryRecord:
    index, config_dict = job
    return collect_trajectory(_WORKER_SIM, index, CollectConfig.from_dict(config_dict))


def run_trajectories(
    shape: Shape,
    config: Any,
    sim_config: Any,
    indices: Sequence[int],
    *,
    backend: str = "local",
    address: str | None = None,
) -> Iterator[TrajectoryRecord]:
    """Collect trajectories ``indices`` of the build described by ``config`` (a ``CollectConfig``).

    Args:
        shape: the shape to push.
        config: the build's ``CollectConfig`` (``workers`` processes or Ray actors).
        sim_config: the ``SimConfig`` every worker's simulator uses.
        indices: trajectory indices, yielded in this order.
        backend: ``"local"`` (multiprocessing, one PyBullet client per process) or ``"ray"``.
        address: Ray cluster address (``"auto"``, ``"ray://host:10001"``); None starts a local Ray.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}.")
    if not indices:
        return iter(())
    if backend == "ray":
        return _run_ray(shape, config, sim_config, list(indices), address)
    if address is not None:
        raise ConfigError("--address only applies to --backend ray.")
    return _run_local(shape, config, sim_config, list(indices))


def _run_local(shape: Shape, config: Any, sim_config: Any, indices: list[int]) -> Iterator[TrajectoryRecord]:
    if config.workers == 1 or len(indices) == 1:
        with PushSim(shape, sim_config) as sim:
            for index in indices:
                yield collect_trajectory(sim, index, config)
        return
    context = mp.get_context("spawn")  # fresh interpreters: no PyBullet or torch state inherited
    jobs = [(index, config.to_dict()) for index in indices]
    try:
        with ProcessPoolExecutor(min(config.workers, len(indices)), mp_context=context, initializer=_init_worker,
                                 initargs=(shape.to_dict(), sim_config.to_dict(), os.getpid())) as pool:
            yield from pool.map(_worker_collect, jobs)
    except BrokenProcessPool as exc:  # a worker died (killed, out of memory): say so instead of hanging
        raise SimulationError("worker_died", f"a collection worker process died ({exc}); finished shards are "
                              "kept, rerun the same command to resume.") from exc


def _run_ray(shape: Shape, config: Any, sim_config: Any, indices: list[int],
             address: str | None) -> Iterator[TrajectoryRecord]:
    try:
        import ray
        from ray.util import ActorPool
    except ImportError as exc:
        raise MissingDependencyError(
            "the Ray backend needs ray: pip install 'pushctl[ray]' (or pip install -e '.[ray]' in a checkout)."
        ) from exc
    started_here = not ray.is_initialized()
    if started_here:
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "ERROR"}
        if address is None:
            options["num_cpus"] = config.workers
        else:
            check_ray_address(address)
        try:
            ray.init(address=address, **options)
        except (ConnectionError, RuntimeError, ValueError, TimeoutError) as exc:
            raise ConfigError(f"could not connect to Ray at {address!r} ({type(exc).__name__}: "
                              f"{str(exc).splitlines()[0][:200] if str(exc) else ''}); start the cluster "
                              "(`ray start --head`) or give its address with --address.") from exc

    @ray.remote(num_cpus=1)
    class _SimActor:
        """One PyBullet client per actor, created inside the worker process."""

        def __init__(self, shape_dict: dict[str, Any], sim_config_dict: dict[str, Any]) -> None:
            _init_worker(shape_dict, sim_config_dict)

        def collect(self, index: int, config_dict: dict[str, Any]) -> TrajectoryRecord:
            return _worker_collect((index, config_dict))

    actors = [_SimActor.remote(shape.to_dict(), sim_config.to_dict())  # type: ignore[attr-defined]
              for _ in range(min(config.workers, len(indices)))]
    config_dict = config.to_dict()
    try:
        pool = ActorPool(actors)
        yield from pool.map(lambda actor, index: actor.collect.remote(index, config_dict), indices)
    finally:
        for actor in actors:
            ray.kill(actor)
        if started_here:
            ray.shutdown()


RAY_CONNECT_TIMEOUT_S = 3.0
"""How long :func:`check_ray_address` waits for a Ray head to accept a connection."""


def check_ray_address(address: str, timeout: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Fail fast, with one line, when a ``host:port`` or ``ray://host:port`` Ray address does not answer.

    Ray itself retries an unreachable address for about two minutes; a TCP connection attempt answers in
    ``timeout`` seconds. ``"auto"`` and other forms are left to Ray.

    Raises:
        ConfigError: the address is malformed or nothing accepts connections there.
    """
    text = address[len("ray://"):] if address.startswith("ray://") else address
    if address == "auto" or ("://" in text):
        return
    host, sep, port_text = text.rpartition(":")
    if not sep or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise ConfigError(f"Ray address {address!r} is not 'auto', 'host:port' or 'ray://host:port'.")
    try:
        with socket.create_connection((host.strip("[]"), int(port_text)), timeout=timeout):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ConfigError(f"no Ray cluster answers at {address!r} ({reason}, waited at most {timeout:.0f} s); "
                          "start one with `ray start --head` or check --address.") from exc


def collect(
    shape: Shape,
    config: CollectConfig,
    sim_config: Any = None,
    *,
    indices: list[int] | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: Callable[[TrajectoryRecord], None] | None = None,
) -> Iterator[TrajectoryRecord]:
    """Yield the trajectories ``indices`` (default: all of the build) in order.

    Args:
        shape: the shape to push.
        config: the build's settings; ``config.workers`` processes (or Ray actors) run in parallel.
        sim_config: a :class:`pushdata.sim.SimConfig` (default settings when None).
        indices: which trajectories of the build to collect (for resuming and sharding).
        backend: ``"local"`` or ``"ray"`` (see :mod:`pushdata.collect.backends`).
        address: Ray cluster address; None starts a local Ray instance.
        progress: called with each finished trajectory.
    """
    sim_config = sim_config or SimConfig()
    indices = list(range(config.trajectories)) if indices is None else list(indices)
    for record in run_trajectories(shape, config, sim_config, indices, backend=backend, address=address):
        if progress:
            progress(record)
        yield record
