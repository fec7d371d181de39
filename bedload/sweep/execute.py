"""A sweep's runs executed: each Task run (or kept, or resumed) and analysed, in local
worker processes that live only as long as the sweep, or on a Dask distributed cluster."""

from __future__ import annotations

import signal
import time as wallclock
from pathlib import Path

from ..engines import NATIVE
from ..errors import BedloadError
from ..scene import Scene
from .tasks import SweepError, Task, read_meta


def run_task(task: Task) -> dict:
    """Run (or keep, or resume) one run of the sweep and analyse it; returns its row of
    runs.csv. Errors of the run (a blow-up, an engine failure) are recorded, not raised."""
    from ..engines import run
    from ..results import open_result

    scene = Scene.from_dict(task.scene)
    run_dir = Path(task.run_dir)
    record = dict(engine=task.engine, case=task.case, shields=scene.fluid.shields,
                  seed=task.seed, run_dir=str(Path(*run_dir.parts[-4:])), error="")
    meta = read_meta(run_dir)
    try:
        if meta.get("status") != "finished" and meta.get("status") != "blown-up":
            resume = (task.engine == NATIVE and (run_dir / "checkpoint.npz").is_file()
                      and meta.get("status") in ("running", "interrupted"))
            options = dict(resume=True) if resume else dict(overwrite=True)
            run(scene, engine=task.engine, out=run_dir, **options)
        meta = read_meta(run_dir)
        if meta.get("status") == "finished":
            record.update(_analysis(open_result(run_dir), task))
    except BedloadError as exc:  # a blow-up, an engine's failure, an interruption
        record["error"] = str(exc)
    meta = read_meta(run_dir)
    record.update(status=meta.get("status", "not run"), wall_time_s=meta.get("wall_time_s"),
                  resumed=meta.get("resumed", 0))
    return record


def _analysis(result, task: Task) -> dict:
    """The run's analysis (kept where one of this very run and window exists)."""
    import json

    from ..analysis import analyze, write
    from ..analysis.window import SPIN_UP
    out = result.dir / "analysis"
    done = out / "analysis.json"
    if done.is_file():
        record = json.loads(done.read_text())
        meta = result.meta
        rule = "data" if task.t_from is None else "given"
        if (record.get("scene_hash"), record.get("run_wall_time_s"), record.get("t_from_asked"),
                record.get("window_rule")) == (meta.get("scene_hash"), meta.get("wall_time_s"),
                                               task.t_from, rule):
            return json.loads((out / "transport.json").read_text())
    analysis = analyze(result, t_from=SPIN_UP if task.t_from is None else task.t_from)
    write(analysis, out, figures=False, extra=dict(t_from_asked=task.t_from))
    return analysis.transport


def local(tasks, jobs):
    """Runs in `jobs` local processes (spawned: no state of this process is shared). When
    the sweep stops early, the workers get SIGTERM: a native run writes its checkpoint."""
    if jobs < 1:
        raise SweepError(f"--jobs {jobs}: one job at least")
    if jobs == 1:
        yield from map(run_task, tasks)
        return
    import multiprocessing
    import os
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool
    context = multiprocessing.get_context("spawn")
    # set when the sweep stops: the pool hands each worker a task more than it runs, which
    # cancelling its future does not take back; a worker that finds this set runs nothing
    stop = context.Event()
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                               initializer=_worker_start, initargs=(os.getpid(), stop))
    futures = [pool.submit(_worker_task, t) for t in tasks]
    try:
        for future in as_completed(futures):
            try:
                yield future.result()
            except BrokenProcessPool:
                raise SweepError("a worker of the sweep ended without its result (killed "
                                 "from outside?); run the same command again to continue "
                                 "(finished runs are kept)") from None
    except BaseException:
        stop.set()
        for future in futures:
            future.cancel()
        for pid in list(pool._processes or {}):
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        raise
    finally:
        pool.shutdown(wait=True)


# -- a local worker's lifetime ----------------------------------------------------------
# A worker lives only as long as the sweep that started it: were the sweep killed (SIGKILL
# leaves it no time to stop them), its workers would go on holding their runs' locks.
ORPHAN_POLL = 0.2  # s between a worker's looks at its parent
_worker = dict(parent=None, busy=False, stop=None)


def _orphaned() -> bool:
    import os
    return _worker["parent"] is not None and os.getppid() != _worker["parent"]


def _worker_start(parent: int, stop):
    """A local worker's start. SIGTERM and SIGINT (the sweep stopping it, Ctrl-C in the
    terminal) end an idle worker at once and interrupt a busy one: an engine run ends
    its engine, a native run checkpoints (its own handler taking over while it runs).
    A thread watches the parent and, once it is gone, sends the worker SIGTERM. `stop`
    is the sweep's Event, set when it stops."""
    import os
    import threading
    _worker["parent"], _worker["stop"] = parent, stop
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, _worker_stop)
    if _orphaned():  # the parent died before this worker was up
        os._exit(130)

    def watch():
        while not _orphaned():
            wallclock.sleep(ORPHAN_POLL)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, daemon=True, name="bedload-parent-watch").start()


def _worker_stop(signum, frame):
    import os
    if not _worker["busy"]:
        os._exit(130)  # waiting for a task: nothing to save, no traceback to print
    raise KeyboardInterrupt


def _worker_task(task: Task) -> dict:
    import os
    if _worker["stop"].is_set():  # the sweep stopped after handing this task out
        return dict(engine=task.engine, case=task.case, seed=task.seed, status="not run",
                    error="the sweep stopped before this run started")
    _worker["busy"] = True
    try:
        return run_task(task)
    finally:
        _worker["busy"] = False
        if _orphaned():  # no one to report to: end here, not wait for the next task
            os._exit(130)


def dask(tasks, address):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SweepError("--scheduler needs Dask distributed, the optional extra 'cluster': "
                         "pip install 'bedload[cluster]'") from None
    try:
        client = Client(address, timeout=30)
    except (OSError, TimeoutError) as exc:
        raise SweepError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        futures = client.map(run_task, tasks, pure=False)
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.close()
