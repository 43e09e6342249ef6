"""Sweep runs as Ray tasks: ``fleet sweep --backend ray [--address ADDR]``.

Without an address the sweep starts a Ray instance on this machine for itself (``jobs``
CPUs, no dashboard, usage statistics off) and stops it at the end; with one it joins
that cluster (``auto``, ``host:6379``, ``ray://host:10001``) and leaves it running; an
address whose port does not answer is refused within :data:`CONNECT_TIMEOUT_S`, before
any folder is made.

Each run is one task of one CPU. The task runs in a temporary folder on whichever node
Ray places it and sends the folder's files back; the driver writes them to
``<sweep>/runs/s<seed>/`` as the local backend would, so no shared filesystem is needed
and a sweep folder looks the same whoever ran it. The one path inside a run folder,
``summary.json``'s ``run_dir``, is set to the driver's. A world given as a file must be
at the same absolute path on every node (its run fails, saying so, where it is not).

Same seed, same result holds only for the same code: every task compares a fingerprint
of the package's sources on its node with the driver's, and a node that differs fails
its run with both versions named rather than give different numbers for that seed.
At most ``jobs`` tasks are in flight (default: the cluster's CPUs when the sweep starts,
so give ``jobs`` on an autoscaling cluster, which grows only for work queued beyond it),
so a sweep of thousands of seeds does not queue thousands of tasks at once. A task whose
own run raises is a ``failed`` row; one lost to the machinery (its worker or node died,
its result was lost, after Ray's own retries) is a ``lost: ...`` row, which ``--resume``
runs again.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import logging
import os
import shutil
import socket
import tempfile
from collections import deque
from contextlib import suppress
from functools import lru_cache
from importlib import metadata
from pathlib import Path, PurePosixPath
from typing import Any

from fleet.config import config_from_toml
from fleet.run.outputs import write_json
from fleet.run.runner import one_line
from fleet.sweep import Emit, check_jobs, failed_row, run_one

#: The packages whose sources make up the fingerprint.
PACKAGES = ("fleet", "sim", "perception", "planning", "worlds")
#: Source files of those packages that can change a run's numbers.
SOURCE_SUFFIXES = (".py", ".toml")


def source_digest(roots: dict[str, Path]) -> str:
    """SHA-256 (hex) of the :data:`SOURCE_SUFFIXES` files under each root, keyed by the
    root's name and the path relative to it (so the same tree hashes the same wherever
    it is installed); other files (byte code, caches) do not count."""
    digest = hashlib.sha256()
    for name in sorted(roots):
        root = Path(roots[name])
        for path in sorted(p for p in root.rglob("*") if p.suffix in SOURCE_SUFFIXES and p.is_file()):
            digest.update(f"{name}/{path.relative_to(root).as_posix()}\0".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """``<version>+<12 hex digits>``: the installed version and the
    :func:`source_digest` of the installed :data:`PACKAGES`."""
    roots = {name: Path(importlib.import_module(name).__file__).parent for name in PACKAGES}
    try:
        version = metadata.version("horizon-fleet")
    except metadata.PackageNotFoundError:
        version = "unknown"
    return f"{version}+{source_digest(roots)[:12]}"


def run_packed(config_text: str, record: bool, fingerprint: str) -> tuple[dict[str, Any], dict[str, bytes]]:
    """Task body: one run in a temporary folder; returns its row and its files (path
    relative to the run folder -> bytes). A node whose code differs from the driver's
    (``fingerprint``) returns a failed row and no files."""
    here = code_fingerprint()
    if here != fingerprint:
        seed = config_from_toml(config_text, source="sweep").seed
        return failed_row(seed, f"node {socket.gethostname()} runs horizon-fleet {here}, "
                                f"the driver {fingerprint}"), {}
    with tempfile.TemporaryDirectory(prefix="horizon-fleet-sweep-") as tmp:
        row = run_one(config_text, tmp, record)
        folder = Path(tmp) / row["run_id"]
        files = {p.relative_to(folder).as_posix(): p.read_bytes()
                 for p in sorted(folder.rglob("*")) if p.is_file()}
    return row, files


def unpack_run(runs_dir: Path, run_id: str, files: dict[str, bytes]) -> Path:
    """Write a task's files to ``runs_dir/run_id/`` and point its summary's ``run_dir``
    there; returns the folder. The files go to a hidden folder first, renamed into place
    when complete, so that a sweep killed half-way never leaves a summary beside missing
    files. Names that would leave the folder are refused."""
    dest = Path(runs_dir) / run_id
    part = Path(runs_dir) / f".{run_id}.partial"
    shutil.rmtree(part, ignore_errors=True)
    part.mkdir(parents=True)
    try:
        for rel, data in files.items():
            parts = PurePosixPath(rel).parts
            if not parts or PurePosixPath(rel).is_absolute() or ".." in parts:
                raise ValueError(f"run {run_id}: a worker sent the file name {rel!r}, outside its folder")
            path = part.joinpath(*parts)
            path.parent.mkdir(parents=True, exist_ok=True)
            if rel == "summary.json":
                write_json(path, {**json.loads(data), "run_dir": str(dest)})
            else:
                path.write_bytes(data)
        shutil.rmtree(dest, ignore_errors=True)  # a folder an interrupted attempt left
        os.replace(part, dest)
    except BaseException:
        shutil.rmtree(part, ignore_errors=True)
        raise
    return dest


#: Seconds to wait for a cluster's port to answer before giving up on the address.
CONNECT_TIMEOUT_S = 5.0
#: The port of a ``ray://host`` address that names none.
RAY_CLIENT_PORT = 10001


def check_reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse, fast, a ``host:port`` or ``ray://host:port`` address whose port does not
    answer (``ray.init`` itself retries such an address for minutes). ``auto`` is left to
    Ray, which answers at once when no cluster runs here."""
    if address == "auto":
        return
    hostport = address.removeprefix("ray://")
    if hostport != address and ":" not in hostport.rpartition("]")[2]:
        hostport += f":{RAY_CLIENT_PORT}"  # Ray Client's default port
    host, sep, port_text = hostport.rpartition(":")
    try:
        port = int(port_text)
    except ValueError:
        port = -1
    if not sep or not host or not 0 < port < 65536:
        raise ValueError(f"Ray address {address!r}: use auto, host:port or ray://host:port")
    try:
        socket.create_connection((host.strip("[]"), port), timeout=timeout_s).close()
    except OSError as exc:
        raise ValueError(f"cannot reach the Ray cluster at {address}: "
                         f"{exc.strerror or type(exc).__name__}") from None


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ValueError("the ray backend needs Ray: pip install 'horizon-fleet[ray]'") from None
    return ray


class RayBackend:
    """Runs as Ray tasks; a context manager that joins (or starts) Ray on entry."""

    def __init__(self, jobs: int | None = None, address: str | None = None) -> None:
        check_jobs(jobs)
        if address is not None and not str(address).strip():
            raise ValueError("the Ray address is empty (use auto, host:6379 or ray://host:10001)")
        self.jobs = jobs
        self.address = address
        self._ray = _import_ray()
        self._started = False

    def __enter__(self) -> RayBackend:
        ray = self._ray
        if ray.is_initialized():  # a caller's own Ray session: use it, leave it open
            if self.address is not None:
                raise ValueError("Ray is already initialised in this process: leave out the "
                                 "address to use that session")
            return self
        # Ray's notices about an instance it starts for us (token authentication is on,
        # ...) are not the user's to act on: only its errors reach the terminal then.
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                   "logging_level": logging.WARNING if self.address else logging.ERROR}
        if self.address is not None:
            check_reachable(self.address)
        else:
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            options["num_cpus"] = self.jobs or os.cpu_count() or 1
        try:
            # "local": always a new instance of our own, even where RAY_ADDRESS or a
            # `ray start` on this machine would make a bare ray.init() join that cluster.
            ray.init(address=self.address or "local", **options)
        except Exception as exc:  # a bad or unreachable address, a cluster of another version
            where = f"at {self.address}" if self.address else "on this machine"
            raise ValueError(f"cannot start or join Ray {where}: {one_line(exc)}") from None
        self._started = True
        return self

    def __exit__(self, *exc: object) -> None:
        if self._started:
            self._ray.shutdown()
            self._started = False

    def run(self, texts: dict[int, str], runs_dir: Path, record: bool, emit: Emit) -> None:
        """Run every config text (by seed) as a task, calling ``emit`` as each finishes."""
        ray = self._ray
        task = ray.remote(num_cpus=1)(run_packed)
        window = self.jobs or max(1, int(ray.cluster_resources().get("CPU", 1)))
        fingerprint = code_fingerprint()
        queue = deque(texts.items())
        pending: dict[Any, int] = {}

        def take(ref: Any, unwinding: bool = False) -> None:
            seed = pending.pop(ref)
            try:
                row, files = ray.get(ref)
            except ray.exceptions.RayTaskError as exc:  # the run's own error
                row = failed_row(seed, one_line(getattr(exc, "cause", None) or exc))
            except ray.exceptions.RayError as exc:  # a worker or node died, a result lost
                if unwinding:  # most likely the interrupt's doing: left 'interrupted'
                    return
                row = failed_row(seed, one_line(exc), lost=True)
            else:
                if files:
                    unpack_run(runs_dir, row["run_id"], files)
            emit(seed, row)

        try:
            while queue or pending:
                while queue and len(pending) < window:
                    seed, text = queue.popleft()
                    pending[task.remote(text, record, fingerprint)] = seed
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    take(ref)
        finally:  # on an interrupt: finished runs count, the others are stopped
            if pending:
                # fetch_local=False: a result finished on another node counts as ready
                # before it has been copied here.
                ready, rest = ray.wait(list(pending), num_returns=len(pending), timeout=0,
                                       fetch_local=False)
                for ref in rest:
                    ray.cancel(ref, force=True)
                    pending.pop(ref)
                for ref in ready:  # we are unwinding already: a second error must not
                    with suppress(Exception, KeyboardInterrupt):  # drop the other rows
                        take(ref, unwinding=True)
