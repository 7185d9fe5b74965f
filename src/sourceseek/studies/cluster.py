"""Batches of runs on a ``dask.distributed`` cluster, for sweeps and tuning beyond one machine.

A batch goes out as plain data: the scenario as the TOML text :meth:`Scenario.to_toml` writes,
and per run the design's name, its parameter overrides, the seed and the label. A worker reads
the scenario back, makes each run with :func:`sourceseek.studies.records.run_one` (the call a
local batch makes) and returns plain data: the metrics, the start distance, the straight-line bound
and any coarse signals asked for. Same seeds, same metrics, bit for bit, here or on the cluster.

Runs travel in chunks of a few per task, so that a batch keeps every worker thread busy without
paying a round trip per run. A worker that dies mid-batch loses nothing: the scheduler gives its
tasks to another worker (dask's own resilience; each task is a pure function of its data).

The workers need sourceseek installed (the same version) and, for a scenario with a map field,
the map file at the same path.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import TYPE_CHECKING, Any
from urllib.parse import urlsplit

from ..errors import SourceseekError
from ..sim.metrics import Metrics
from ..world.sensors import MeasurementNoise
from .records import RunSpec, RunSummary, run_one

if TYPE_CHECKING:
    from ..scenarios.scenario import Scenario

CONNECT_TIMEOUT = 3.0  # s: a silent scheduler is an error this soon (the command within 5 s)
TASKS_PER_THREAD = 4  # chunks per worker thread in a batch: load balance vs round trips
MAX_CHUNK = 64  # runs per task at most
ENV_VAR = "SOURCESEEK_SCHEDULER"

_clients: dict[str, Any] = {}


def scheduler_from_env(address: str | None) -> str | None:
    """The scheduler to use: ``address`` if given, else ``$SOURCESEEK_SCHEDULER`` (if set and
    not empty), else None (this machine).
    """
    if address:
        return address
    return os.environ.get(ENV_VAR) or None


def connect(address: str, timeout: float = CONNECT_TIMEOUT) -> Any:
    """A client of the scheduler at ``address`` (one per address and process, reused).

    Raises SourceseekError, naming the address and the fix, if dask.distributed is not installed
    or the scheduler does not answer within ``timeout`` seconds.
    """
    if address in _clients:
        return _clients[address]
    host, port = scheduler_address(address)
    try:
        from distributed import Client
    except ImportError:
        raise SourceseekError(
            f'--scheduler needs dask.distributed: pip install "sourceseek[dask]" '
            f"(or drop --scheduler / unset {ENV_VAR} to run on this machine)"
        ) from None
    try:
        _probe(address, timeout)
        client = Client(f"tcp://{host}:{port}", timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SourceseekError(
            f"cannot reach the dask scheduler at {address} within {timeout:g} s ({exc}); start "
            f"one with `dask scheduler` and workers with `dask worker {address}`, or drop "
            f"--scheduler / unset {ENV_VAR} to run on this machine"
        ) from None
    _clients[address] = client
    return client


def scheduler_address(address: str) -> tuple[str, int]:
    """``(host, port)`` of a ``tcp://HOST:PORT`` address, the one form supported (what
    ``dask scheduler`` prints); anything else is refused naming the form.
    """
    url = urlsplit(address)
    try:
        port = url.port
    except ValueError:
        port = None
    if url.scheme != "tcp" or not url.hostname or port is None or port == 0:
        what = (
            f"the {url.scheme}:// protocol is not supported"
            if url.scheme and url.scheme != "tcp"
            else "not a scheduler address"
        )
        raise SourceseekError(
            f"--scheduler {address!r}: {what}; give tcp://HOST:PORT (what `dask scheduler` prints)"
        )
    if url.path not in ("", "/") or url.query or url.fragment or url.username:
        raise SourceseekError(
            f"--scheduler {address!r}: tcp://HOST:PORT and nothing more (what `dask scheduler` "
            "prints)"
        )
    return url.hostname, port


# the first thing a dask scheduler sends on a connection is a message's length (8 bytes, little
# endian), and its handshake is small: anything else there is not a scheduler
_HANDSHAKE_MAX = 1 << 20


def _probe(address: str, timeout: float) -> None:
    """Check the address before dask's client does: a refused connection fails at once (the
    client retries it until its timeout); a port that accepts but stays silent fails after
    ``timeout`` (the client would wait for its handshake for ever); and a port that speaks
    but not as a scheduler fails at once (dask would read its first bytes as a length and try
    to allocate it).
    """
    host, port = scheduler_address(address)
    with socket.create_connection((host, port), timeout=timeout) as sock:
        first = b""
        try:
            while len(first) < 8:
                chunk = sock.recv(8 - len(first))
                if not chunk:
                    break
                first += chunk
        except TimeoutError:
            if not first:
                raise TimeoutError(
                    "a connection is accepted there but nothing answers as a dask scheduler"
                ) from None
        if not first:
            raise ConnectionError("the connection is closed at once: not a dask scheduler")
        if len(first) < 8 or int.from_bytes(first, "little") > _HANDSHAKE_MAX:
            raise ConnectionError("something answers there, but not as a dask scheduler")


def close_all() -> None:
    """Close every client this process opened."""
    while _clients:
        _, client = _clients.popitem()
        client.close()


def chunk_size(n_runs: int, n_threads: int) -> int:
    """Runs per task: about TASKS_PER_THREAD tasks per worker thread, 1 to MAX_CHUNK runs."""
    return max(1, min(MAX_CHUNK, -(-n_runs // max(1, TASKS_PER_THREAD * n_threads))))


@lru_cache(maxsize=16)
def _scenario_from_text(text: str) -> Scenario:
    import tomllib

    from ..scenarios.scenario import parse_scenario

    return parse_scenario(tomllib.loads(text), "<cluster work item>")


def run_items(
    scenario_toml: str,
    items: list[tuple[str, dict[str, Any], int, str]],
    noise: tuple[float, float] | None,
    duration: float | None,
    keep: tuple[str, ...],
    keep_every: float,
) -> list[dict[str, Any]]:
    """A worker's task: each item ``(design, params, seed, label)`` run on the scenario; plain
    data back (see the module's docstring).
    """
    sc = _scenario_from_text(scenario_toml)
    nz = None if noise is None else MeasurementNoise(*noise)
    out = []
    for design, params, seed, label in items:
        r = run_one(sc, RunSpec(design, seed, params, label), nz, duration, keep, keep_every)
        out.append(
            {
                "metrics": r.metrics.as_dict(),
                "signals": r.signals,
                "start_distance_m": r.start_distance_m,
                "bound_s": r.bound_s,
                "family": r.family,
                "redraws": r.redraws,
            }
        )
    return out


def run_on_cluster(
    address: str,
    scenario: Scenario,
    specs: Sequence[RunSpec],
    noise: MeasurementNoise | None,
    duration: float | None,
    keep: tuple[str, ...],
    keep_every: float,
    progress: Callable[[int], None] | None = None,
) -> list[RunSummary]:
    """:func:`sourceseek.studies.batch.run_batch` on the cluster at ``address``; results in the
    order of ``specs``.
    """
    from distributed import as_completed

    client = connect(address)
    text = scenario.to_toml()
    nz = None if noise is None else (noise.std, noise.dropout_probability)
    n_threads = sum(client.nthreads().values())
    if n_threads == 0:
        raise SourceseekError(
            f"the dask scheduler at {address} has no workers; start some with "
            f"`dask worker {address}`"
        )
    size = chunk_size(len(specs), n_threads)
    # each batch's keys are its own: a batch rerun with the same data is run again (not served
    # from a previous batch's results that the scheduler may still hold)
    token = os.urandom(6).hex()
    futures = {}
    for start in range(0, len(specs), size):
        chunk = specs[start : start + size]
        items = [(s.controller, dict(s.params), int(s.seed), s.label) for s in chunk]
        fut = client.submit(
            run_items,
            text,
            items,
            nz,
            duration,
            keep,
            keep_every,
            key=f"sourceseek-runs-{token}-{start}",
            pure=False,
        )
        futures[fut] = start
    results: list[RunSummary | None] = [None] * len(specs)
    try:
        for fut in as_completed(list(futures), loop=client.loop):
            start = futures[fut]
            for i, d in enumerate(fut.result()):
                spec = specs[start + i]
                results[start + i] = RunSummary(
                    spec,
                    Metrics(**d["metrics"]),
                    d["signals"],
                    d["start_distance_m"],
                    d["bound_s"],
                    d["family"],
                    d["redraws"],
                )
            if progress is not None:
                progress(min(size, len(specs) - start))
    finally:
        client.cancel(list(futures))
    return [r for r in results if r is not None]
