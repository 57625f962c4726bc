"""The one sweep engine: benchmark runs, identity verdicts and random trees alike.

A sweep is a list of *tasks* and a :class:`TaskDefinition` saying what a task is. The engine
owns everything the three sweeps share:

* the results file: one writer at a time (:func:`csgbench.harness.records.exclusive_records`), records
  appended as they end, each completed to the definition's schema (``fields``) with the
  environment columns (:data:`ENV_FIELDS`: the machine, library versions and commit of the
  client, replaced by a Dask worker's own) and a ``timestamp``;
* ``--resume``: the definition says which old records count (:meth:`TaskDefinition.resume`),
  the tasks whose key is among them are not run again;
* where the work runs: ``jobs`` at once on this machine, or on a Dask cluster, through one
  :class:`csgbench.harness.executors.Executor` (the sweep code is the same for both);
* batching with split-on-failure: tasks grouped by :meth:`TaskDefinition.batches` are judged
  by one isolated call (:meth:`TaskDefinition.batch_call`, whose result is
  ``{"records": [...]}``). A batch whose worker crashes, hangs or runs out of memory is
  judged again task by task, so the culprit is pinned on its task: by
  :meth:`TaskDefinition.alone` (a plain function on the executor, which makes its own
  isolated calls) or, without one, by a batch of one, whose failure becomes
  :meth:`TaskDefinition.failed`'s record;
* tasks the definition runs itself in a client thread (:meth:`TaskDefinition.run_task`, when
  ``batch_call`` gives None), making isolated calls with :meth:`Sweep.call` - the benchmark
  runs, whose references are shared between tasks;
* the failure folders' root (``<out dir>/failures``, :func:`failure_folder`) and the
  progress bar.
"""
from __future__ import annotations

import datetime as _dt
import logging
import shutil
import sys
import threading
from concurrent.futures import CancelledError, ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

from .executors import Completed, Executor, make_executor
from .isolation import IsolatedOutcome
from .machine import environment
from .records import SCHEMA, append_record, complete_record, exclusive_records, read_records

__all__ = ["Sweep", "SweepOptions", "TaskDefinition", "Call", "ENV_FIELDS", "failure_folder",
           "interleave", "say", "now"]

log = logging.getLogger("csgbench")

#: The fields of a record that say which machine ran it; a Dask worker's replace the client's.
ENV_FIELDS = ("host", "worker", "machine", "libs", "git_commit")


def now() -> str:
    """A record's timestamp: ISO 8601 UTC, to the second."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def say(msg: str) -> None:
    """A line for the user while a progress bar may be drawn."""
    try:
        from tqdm import tqdm
        tqdm.write(msg, file=sys.stderr)
    except ImportError:
        print(msg, file=sys.stderr)


def failure_folder(root: str | Path, name: str) -> Path:
    """``root/name``, emptied: the folder of one failure (a rerun replaces the old one)."""
    folder = Path(root) / name
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    return folder


@dataclass
class Call:
    """An isolated call: ``"module:function"``, its keyword arguments and its limits
    (:meth:`csgbench.harness.executors.Executor.submit`)."""
    call: str
    kwargs: dict
    timeout_s: float | None = None
    mem_limit_mb: float | None = None
    cpus: list[int] | None = None
    in_files: tuple[str, ...] = ()
    out_files: tuple[str, ...] = ()


@dataclass
class SweepOptions:
    """Where and how a sweep runs (the CLI's shared options)."""
    out: Path
    jobs: int = 1
    executor: str = "local"             # "local" or "dask"
    scheduler: str | None = None        # the Dask scheduler's address
    resume: bool = False
    progress: bool = True


class TaskDefinition:
    """What the tasks of one kind of sweep are. Subclasses set :attr:`kind`, :attr:`fields`
    and :meth:`key`, and either :meth:`batch_call` (tasks judged in isolated calls) or
    :meth:`run_task` (tasks run by the client)."""
    kind: str = "?"                     # the records' "kind"
    fields: dict = {}                   # the records' schema (csgbench.harness.records)
    unit: str = "task"                  # the progress bar's
    desc: str = "csgbench"
    #: the isolated calls read and write the client's files by path (a cluster then needs a
    #: file system shared with the client); False: files travel as bytes
    shared_fs: bool = False

    def key(self, item: dict) -> tuple:
        """What identifies a task, or the record of one, for ``--resume``."""
        raise NotImplementedError

    def resume(self, old: list[dict]) -> set:
        """The keys of the tasks done by the old records (of this kind) of the results file."""
        return {self.key(r) for r in old}

    def batches(self, todo: list) -> list[list]:
        """The tasks in the order and groups they run (default: one task at a time)."""
        return [[t] for t in todo]

    def batch_call(self, tasks: list) -> Call | None:
        """The isolated call judging ``tasks`` (its result ``{"records": [...]}``), or None
        when the client runs each task itself (:meth:`run_task`)."""
        return None

    def alone(self, task) -> tuple[Callable, tuple] | None:
        """``(function, args)``: the task of a failed batch judged on its own by a plain
        top-level function on the executor (it returns the record and makes its own isolated
        calls); None: by a batch of one."""
        return None

    def failed(self, task, outcome: IsolatedOutcome) -> dict:
        """The record of a task whose own call failed (a crash, hang or memory cap)."""
        raise NotImplementedError

    def run_task(self, task, sweep: "Sweep") -> dict | None:
        """Run one task in a client thread; its record, or None when it is not to run."""
        raise NotImplementedError

    def postfix(self, rec: dict) -> str:
        """The progress bar's text for a record."""
        return str(rec.get("status") or rec.get("verdict") or "")


class Sweep:
    """Runs a :class:`TaskDefinition`'s tasks (:meth:`run`) and writes their records."""

    def __init__(self, definition: TaskDefinition, options: SweepOptions,
                 on_record: Callable[[dict], None] | None = None) -> None:
        self.d = definition
        self.o = options
        self.out = Path(options.out)
        self.failures = self.out.parent / "failures"
        self.env = environment()
        self.executor: Executor | None = None
        self.on_record = on_record
        self.new: list[dict] = []
        self._lock = threading.Lock()
        self._bar = None

    # -- records
    def old_records(self) -> list[dict]:
        """The records of this kind already in the results file (``--resume``; else none)."""
        if not self.o.resume:
            return []
        return [r for r in read_records(self.out) if r.get("kind", "run") == self.d.kind]

    def write(self, rec: dict, where: dict | None = None) -> dict:
        """Complete ``rec`` (environment, timestamp, schema) and append it."""
        for k, v in self.env.items():
            if rec.get(k) is None:
                rec[k] = v
        for k in ENV_FIELDS:  # the Dask worker that ran it
            if (where or {}).get(k) is not None:
                rec[k] = where[k]
        rec["timestamp"] = now()
        rec["schema"] = SCHEMA
        complete_record(rec, self.d.fields)
        with self._lock:
            append_record(self.out, rec)
            self.new.append(rec)
            if self.on_record is not None:
                self.on_record(rec)
            if self._bar is not None:
                self._bar.set_postfix_str(self.d.postfix(rec))
                self._bar.update(1)
        return rec

    def skipped(self) -> None:
        """A task that was not run after all (counted by the progress bar)."""
        if self._bar is not None:
            with self._lock:
                self._bar.update(1)

    # -- isolated calls
    def call(self, c: Call) -> Completed:
        """One isolated call on the sweep's executor, waiting for its end (thread-safe)."""
        return self.executor.run(c.call, c.kwargs, timeout_s=c.timeout_s,
                                 mem_limit_mb=c.mem_limit_mb, cpus=c.cpus,
                                 in_files=c.in_files, out_files=c.out_files)

    # -- the sweep
    def run(self, tasks: Iterable) -> list[dict]:
        """Run the tasks not yet done; return the new records (also appended to ``out``)."""
        tasks = list(tasks)
        with exclusive_records(self.out):
            done = self.d.resume(self.old_records())
            todo = [t for t in tasks if self.d.key(t) not in done]
            if len(todo) != len(tasks):
                print(f"{self.d.desc}: resuming, {len(tasks) - len(todo)} of {len(tasks)} "
                      f"{self.d.unit}s already in {self.out}")
            with self._executor() as ex:
                self.executor = ex
                self._run_batches(self.d.batches(todo), ex)
        return self.new

    def _executor(self) -> Executor:
        if self.o.executor != "dask":
            return make_executor("local", jobs=self.o.jobs)
        ex = make_executor("dask", scheduler=self.o.scheduler, shared_fs=self.d.shared_fs)
        ws = ex.workers()
        log.info("dask: %d workers on %s (%d isolated calls at once)", len(ws),
                 ", ".join(sorted({str(w.get("host")) for w in ws.values()})), ex.slots)
        if not ws:
            log.warning("dask scheduler %s has no workers yet: tasks wait for one", ex.address)
        return ex

    def _run_batches(self, batches: list[list], ex: Executor) -> None:
        n_tasks = sum(len(b) for b in batches)
        if not batches:
            return
        if self.o.progress:
            from tqdm import tqdm
            self._bar = tqdm(total=n_tasks, unit=self.d.unit, dynamic_ncols=True,
                             desc=self.d.desc)
        # Client threads wait for the isolated calls: ``jobs`` locally; on a cluster twice its
        # slots, so that the extra calls wait in the scheduler's queue for a free worker.
        n = self.o.jobs if ex.kind == "local" else max(int(self.o.jobs or 1), 2 * ex.slots)
        n = max(1, min(int(n or 1), len(batches), 256))
        pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="csgbench-sweep")
        try:
            futs = [pool.submit(self._batch, b) for b in batches]
            for f in as_completed(futs):
                f.result()
        except (CancelledError, OSError, TimeoutError) as exc:
            pool.shutdown(wait=False, cancel_futures=True)
            ex.close()
            if ex.kind != "dask":
                raise
            raise RuntimeError(f"lost the Dask scheduler {ex.address} ({type(exc).__name__}: "
                               f"{exc}); what ended is in {self.out}: run the same command "
                               "with --resume to do the rest") from exc
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            ex.close()  # waiting threads get CancelledError instead of hanging
            raise
        finally:
            pool.shutdown(wait=True)
            if self._bar is not None:
                self._bar.close()
                self._bar = None

    def _batch(self, batch: list) -> None:
        if len(batch) == 1 and self.d.alone(batch[0]) is not None:
            return self._alone(batch[0], None)  # a worker for a batch of one saves nothing
        call = self.d.batch_call(batch)
        if call is None:
            for t in batch:
                rec = self.d.run_task(t, self)
                if rec is None:
                    self.skipped()
                else:
                    self.write(rec)
            return
        done = self.call(call)
        out = done.isolated()
        if out.status == "ok":
            for rec in out.result["records"]:
                self.write(rec, done.where)
            return
        if len(batch) > 1:
            log.warning("%s: a batch of %d %ss ended %s (%s); judging them one by one",
                        self.d.desc, len(batch), self.d.unit, out.status, out.error)
        for t in batch:
            self._alone(t, out if len(batch) == 1 else None)

    def _alone(self, task, outcome: IsolatedOutcome | None) -> None:
        """One task of a failed batch (``outcome``: its own call already failed so)."""
        fn = self.d.alone(task)
        if fn is None:
            if outcome is None:
                return self._batch([task])
            return self.write(self.d.failed(task, outcome))
        p = self.executor.submit_function(fn[0], fn[1])
        done = next(iter(self.executor.as_completed([p])))
        o = done.outcome
        if o["status"] == "ok" and isinstance(o.get("result"), dict):
            return self.write(o["result"], done.where)
        self.write(self.d.failed(task, done.isolated()), done.where)


def interleave(tasks: list, group: Callable[[Any], Any]) -> list:
    """Round-robin over the groups of ``tasks`` (order kept within a group)."""
    groups: dict[Any, list] = {}
    for t in tasks:
        groups.setdefault(group(t), []).append(t)
    out, queues = [], list(groups.values())
    while queues:
        for q in queues:
            out.append(q.pop(0))
        queues = [q for q in queues if q]
    return out
