"""Running independent tasks in parallel: local processes, or Ray tasks on a cluster.

Used by the seed portfolio of the designer (dissect.solver.design.portfolio)
and by batch builds (dissect.batch); it lives in the core because both the
solver stage and the batch above the pipeline run on it. A task is a module-level function
`fn(report, *args) -> value` (picklable by reference); `report(dict)` sends a
progress message to the driver. The driver submits tasks under keys and reads
events:

    ("start", key, {"pid", "host"})     the task started (again, after a retry)
    ("progress", key, dict)             what the task reported
    ("done", key, value)                its return value
    ("error", key, message)             it raised (the message ends with the traceback's last line)
    ("lost", key, message)              its worker died (after the retry) or overran `task_timeout`
    ("retry", key, message)             its worker died; it runs again

Two engines, one interface:
- `ProcessPool(workers)`: at most `workers` tasks at a time, each in its own
  process (fork where available) with its own pipe to the driver, so that
  terminating one cannot disturb the others. A process that dies without an
  answer is restarted once, then reported lost.
- `RayPool(address)`: tasks on an existing Ray cluster (`ray start --head`).
  Ray schedules, retries a task whose worker died (`max_retries=1`) and
  cancels (`ray.cancel(force=True)`); progress goes through one small actor.
  Ray is imported only here, so everything else runs without it.

`cancel(key)` stops a task (its events stop); `close()` cancels what is left.
Both pools are context managers; leaving one by an exception (Ctrl-C)
cancels every task.
"""

from __future__ import annotations

import os
import socket
import time
import traceback

RAY_MISSING = "running on a cluster needs Ray: pip install 'dissect[cluster]'"


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _error_text(exc: BaseException) -> str:
    last = traceback.format_exception_only(type(exc), exc)[-1].strip()
    return last


# ------------------------------------------------------------------ processes
def _process_main(conn, fn, args, min_interval):
    """A worker process: run fn, send its progress and its answer on conn."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    last = [0.0]

    def report(msg, force=False):
        now = time.monotonic()
        if force or now - last[0] >= min_interval:
            last[0] = now
            conn.send(("progress", msg))

    conn.send(("start", {"pid": os.getpid(), "host": socket.gethostname()}))
    try:
        value = fn(report, *args)
    except BaseException as exc:  # noqa: BLE001 - everything goes back to the driver
        conn.send(("error", _error_text(exc)))
    else:
        conn.send(("done", value))
    conn.close()


class _Task:
    def __init__(self, key, fn, args):
        self.key, self.fn, self.args = key, fn, args
        self.proc = None
        self.conn = None
        self.tries = 0
        self.started = None


class ProcessPool:
    """Tasks in local processes, at most `workers` at a time (see the module doc)."""

    def __init__(
        self,
        workers: int,
        task_timeout: float | None = None,
        retries: int = 1,
        min_interval: float = 0.25,
    ):
        import multiprocessing as mp

        methods = mp.get_all_start_methods()
        self._ctx = mp.get_context("fork" if "fork" in methods else "spawn")
        self.workers = max(1, int(workers))
        self.task_timeout = task_timeout
        self.retries = retries
        self.min_interval = min_interval
        self._waiting: list[_Task] = []
        self._running: dict[object, _Task] = {}
        self._events: list[tuple] = []
        self.engine = "processes"

    def put(self, obj):
        """An argument shared by many tasks (a Ray object on a cluster)."""
        return obj

    def capacity(self) -> int:
        return self.workers

    def submit(self, key, fn, *args) -> None:
        self._waiting.append(_Task(key, fn, args))
        self._fill()

    def _launch(self, task: _Task) -> None:
        recv, send = self._ctx.Pipe(duplex=False)
        task.proc = self._ctx.Process(
            target=_process_main, args=(send, task.fn, task.args, self.min_interval), daemon=True
        )
        task.tries += 1
        task.proc.start()
        send.close()
        task.conn = recv
        task.started = time.monotonic()
        self._running[task.key] = task

    def _fill(self) -> None:
        while self._waiting and len(self._running) < self.workers:
            self._launch(self._waiting.pop(0))

    def _stop(self, task: _Task) -> None:
        p = task.proc
        if p is not None and p.is_alive():
            p.terminate()
            p.join(2)
            if p.is_alive():
                p.kill()
                p.join(2)
        if task.conn is not None:
            task.conn.close()
            task.conn = None

    def _finish(self, task: _Task, kind: str, value) -> None:
        self._running.pop(task.key, None)
        self._stop(task)
        self._events.append((kind, task.key, value))

    def _read(self, task: _Task) -> None:
        try:
            while task.conn is not None and task.conn.poll():
                kind, value = task.conn.recv()
                if kind in ("done", "error"):
                    self._finish(task, kind, value)
                    return
                self._events.append((kind, task.key, value))
        except (EOFError, OSError):
            self._lost(task, "its worker process died")

    def _lost(self, task: _Task, why: str) -> None:
        self._running.pop(task.key, None)
        self._stop(task)
        code = task.proc.exitcode if task.proc is not None else None
        why = why + (f" (exit status {code})" if code not in (None, 0) else "")
        if task.tries <= self.retries:
            self._events.append(("retry", task.key, why))
            self._waiting.insert(0, task)
        else:
            self._events.append(("lost", task.key, why))

    def events(self, timeout: float = 0.25) -> list[tuple]:
        """Events since the last call, waiting up to `timeout` s for one."""
        from multiprocessing.connection import wait

        if not self._events and self._running:
            conns = [t.conn for t in self._running.values() if t.conn is not None]
            sentinels = [t.proc.sentinel for t in self._running.values()]
            wait(conns + sentinels, timeout)
        for task in list(self._running.values()):
            self._read(task)
            if task.key not in self._running:
                continue
            if not task.proc.is_alive():
                self._read(task)  # its last words may still be in the pipe
                if task.key in self._running:
                    self._lost(task, "its worker process died")
            elif self.task_timeout and time.monotonic() - task.started > self.task_timeout:
                self._running.pop(task.key, None)
                self._stop(task)
                self._events.append(
                    ("lost", task.key, f"no answer within {self.task_timeout:.0f} s")
                )
        self._fill()
        out, self._events = self._events, []
        return out

    def pending(self) -> int:
        return len(self._waiting) + len(self._running)

    def cancel(self, key) -> None:
        self._waiting = [t for t in self._waiting if t.key != key]
        task = self._running.pop(key, None)
        if task is not None:
            self._stop(task)

    def close(self) -> None:
        self._waiting = []
        for key in list(self._running):
            self.cancel(key)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


# ------------------------------------------------------------------ Ray
def _ray():
    try:
        import ray
    except ImportError:
        from .errors import InputError

        raise InputError(RAY_MISSING) from None
    return ray


def _ray_board_class(ray):
    @ray.remote(num_cpus=0)
    class Board:
        """Where the tasks leave their progress messages for the driver."""

        def __init__(self):
            self.msgs = []

        def post(self, kind, key, value):
            self.msgs.append((kind, key, value))

        def take(self):
            out, self.msgs = self.msgs, []
            return out

    return Board


def _ray_task(fn, key, board, min_interval, *args):
    """The body of every Ray task: fn with a report() that posts to the board."""
    last = [0.0]

    def report(msg, force=False):
        now = time.monotonic()
        if force or now - last[0] >= min_interval:
            last[0] = now
            board.post.remote("progress", key, msg)

    board.post.remote("start", key, {"pid": os.getpid(), "host": socket.gethostname()})
    return fn(report, *args)


class RayPool:
    """Tasks on an existing Ray cluster at `address` ("HOST:PORT" of its head,
    or "auto"); see the module doc. Needs Ray (`pip install 'dissect[cluster]'`)."""

    def __init__(
        self,
        address: str,
        task_timeout: float | None = None,
        retries: int = 1,
        min_interval: float = 0.5,
        num_cpus: float = 1,
    ):
        ray = self.ray = _ray()
        self._owns = not ray.is_initialized()
        if self._owns:
            try:
                ray.init(
                    address=address,
                    log_to_driver=False,
                    logging_level="ERROR",
                    configure_logging=False,
                )
            except (ConnectionError, RuntimeError, ValueError) as exc:
                from .errors import InputError

                raise InputError(
                    f"cannot reach the Ray cluster at {address}: {_error_text(exc)} "
                    "(is a Ray head running there? docs/cluster.md)"
                ) from None
        self.task_timeout = task_timeout
        self.min_interval = min_interval
        self._board = _ray_board_class(ray).remote()
        self._remote = ray.remote(max_retries=retries, num_cpus=num_cpus, retry_exceptions=False)(
            _ray_task
        )
        self._refs: dict = {}  # ObjectRef -> key
        self._keys: dict = {}  # key -> ObjectRef
        self._started: dict = {}
        self.engine = "ray"
        self.address = address

    def put(self, obj):
        return self.ray.put(obj)

    def capacity(self) -> int:
        return max(1, int(self.ray.cluster_resources().get("CPU", 1)))

    def submit(self, key, fn, *args) -> None:
        ref = self._remote.remote(fn, key, self._board, self.min_interval, *args)
        self._refs[ref] = key
        self._keys[key] = ref

    def events(self, timeout: float = 0.25) -> list[tuple]:
        ray = self.ray
        out = []
        if self._refs:
            ready, _ = ray.wait(list(self._refs), num_returns=len(self._refs), timeout=timeout)
        else:
            ready = []
        try:
            msgs = ray.get(self._board.take.remote(), timeout=30)
        except Exception:  # noqa: BLE001 - a lost board only costs progress messages
            msgs = []
        for kind, key, value in msgs:
            if key not in self._keys:
                continue
            if kind == "start":
                if key in self._started:
                    out.append(("retry", key, "its worker died"))
                self._started[key] = time.monotonic()
            out.append((kind, key, value))
        for ref in ready:
            key = self._refs.pop(ref)
            del self._keys[key]
            try:
                out.append(("done", key, ray.get(ref)))
            except ray.exceptions.TaskCancelledError:
                continue
            except ray.exceptions.RayTaskError as exc:
                cause = getattr(exc, "cause", None)
                out.append(
                    (
                        "error",
                        key,
                        _error_text(cause) if cause is not None else str(exc).splitlines()[-1],
                    )
                )
            except (
                ray.exceptions.RayError
            ) as exc:  # worker or node died after the retry, object lost, ...
                out.append(("lost", key, type(exc).__name__))
        if self.task_timeout:
            now = time.monotonic()
            for key, t in list(self._started.items()):
                if key in self._keys and now - t > self.task_timeout:
                    self.cancel(key)
                    out.append(("lost", key, f"no answer within {self.task_timeout:.0f} s"))
        return out

    def pending(self) -> int:
        return len(self._refs)

    def cancel(self, key) -> None:
        ref = self._keys.pop(key, None)
        if ref is not None:
            self._refs.pop(ref, None)
            try:
                self.ray.cancel(ref, force=True)
            except Exception:  # noqa: BLE001 - already finished or gone
                pass

    def close(self) -> None:
        for key in list(self._keys):
            self.cancel(key)
        try:
            self.ray.kill(self._board)
        except Exception:  # noqa: BLE001
            pass
        if self._owns:
            self.ray.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def open_pool(workers: int, cluster: str | None = None, task_timeout: float | None = None):
    """A RayPool on `cluster` when given, else a ProcessPool of `workers` processes."""
    if cluster:
        return RayPool(cluster, task_timeout=task_timeout)
    return ProcessPool(workers, task_timeout=task_timeout)
