"""Runs a plan's missing points on Dask distributed and keeps DIR consistent.

Every point is one task that runs one `stochz run` process (point.py) on a
Dask worker: a LocalCluster of single-threaded worker processes, one per core
by default, or an existing cluster (--scheduler). Scheduling, retries after a
lost worker and the dashboard are Dask's; this module only submits, records
each finished run into its own folder (written aside, then renamed) and
rewrites the table from the folders.
"""
import fcntl
import json
import logging
import os
import shlex
import shutil
import signal
import sys
import time
import warnings

from . import point as point_module
from .spec import SpecError
from .table import Results

TABLE_EVERY_S = 5.0  # the table is rewritten at most this often while points finish


def _fmt_eta(s):
    s = int(round(s))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """One line on stderr, redrawn in place, only when stderr is a terminal."""

    def __init__(self, total, enabled):
        self.total, self.enabled = total, enabled
        self.t0 = time.monotonic()
        self.last = ""

    def show(self, done, failed, running):
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.t0
        finished = done + failed
        eta = _fmt_eta((self.total - finished) * elapsed / finished) if finished else "-"
        width = 30
        fill = int(width * finished / self.total) if self.total else width
        run = "?" if running is None else str(min(running, self.total - finished))
        line = (f"sweep [{'#' * fill}{'.' * (width - fill)}] {finished}/{self.total}: {done} ok, {failed} failed, "
                f"{run} running, ETA {eta}")
        if line != self.last:
            sys.stderr.write("\r" + line.ljust(len(self.last)))
            sys.stderr.flush()
            self.last = line

    def close(self):
        if self.enabled and self.last:
            sys.stderr.write("\n")
            sys.stderr.flush()


def write_run(runs_dir, res, command):
    """DIR/runs/<hash>/: result.json (+ stats.json when ok), written aside and renamed in,
    so a folder is either whole or absent."""
    h = res["hash"]
    tmp = os.path.join(runs_dir, f".{h}.partial-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    if res["status"] == "ok":
        with open(os.path.join(tmp, "stats.json"), "w", encoding="utf-8") as f:
            f.write(res["stats"])
    result = {k: res.get(k) for k in ("hash", "status", "exit_code", "error", "wall_s", "worker")}
    result["command"] = command
    with open(os.path.join(tmp, "result.json"), "w", encoding="utf-8") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    final = os.path.join(runs_dir, h)
    if os.path.exists(final):
        old = os.path.join(runs_dir, f".{h}.old-{os.getpid()}")
        shutil.rmtree(old, ignore_errors=True)
        os.rename(final, old)
        os.rename(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(tmp, final)


def _interrupt(signum, frame):
    raise KeyboardInterrupt  # SIGTERM stops a sweep as Ctrl-C does


def _running(client):
    """Points executing right now, as the scheduler sees them (None if it cannot say)."""
    try:
        return client.run_on_scheduler(
            lambda dask_scheduler: sum(len(ws.executing) for ws in dask_scheduler.workers.values()))
    except Exception:  # noqa: BLE001 - a progress figure is not worth failing a sweep
        return None


def _start_cluster(workers, scheduler):
    import dask
    from dask.distributed import Client, LocalCluster
    logging.getLogger("distributed").setLevel(logging.ERROR)
    if scheduler:
        return None, Client(scheduler, timeout="30s")
    # One task at a time on a single-threaded worker: no point waits in a busy
    # worker's queue while another worker is idle.
    # Less bookkeeping while a worker only waits for its stochz process: no
    # statistical profiler (it samples the waiting thread every 10 ms) and
    # slower system and memory monitors (docs/PERFORMANCE.md, "Sweeps").
    dask.config.set({"distributed.scheduler.worker-saturation": 1.0,
                     "distributed.worker.profile.enabled": False,
                     "distributed.admin.system-monitor.interval": "2s",
                     "distributed.worker.memory.monitor-interval": "1s"})
    # A taken dashboard port moves to another one; the start line says which.
    warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:8787", silence_logs=logging.ERROR)
    return cluster, Client(cluster)


def run(plan, out, workers, scheduler, stochz):
    runs_dir = os.path.join(out, "runs")
    os.makedirs(runs_dir, exist_ok=True)
    lock = open(os.path.join(out, ".lock"), "w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise SpecError(out, "", "another sweep is writing to this folder")
    for name in os.listdir(runs_dir):  # leftovers of a sweep that was killed while writing
        if name.startswith(".") and (".partial-" in name or ".old-" in name):
            shutil.rmtree(os.path.join(runs_dir, name), ignore_errors=True)
    spec = plan.spec
    with open(os.path.join(out, "sweep.json.partial"), "w", encoding="utf-8") as f:
        json.dump({"spec_file": os.path.abspath(spec.path), "spec": spec.doc, "stochz": plan.identity,
                   "points": len(plan.points), "runs": len(plan.runs)}, f, indent=1)
        f.write("\n")
    os.replace(os.path.join(out, "sweep.json.partial"), os.path.join(out, "sweep.json"))

    results = Results(plan, runs_dir)
    todo = [h for h in plan.runs if not results.is_done(h)]
    already = len(plan.runs) - len(todo)
    t0 = time.monotonic()
    counts = {"ok": 0, "failed": 0}
    interrupted = False
    where = ""
    if todo:
        cluster = client = None
        futures = {}
        finished = False
        old_term = signal.signal(signal.SIGTERM, _interrupt)
        try:
            cluster, client = _start_cluster(workers, scheduler)
            nworkers = len(client.scheduler_info(n_workers=-1)["workers"]) if scheduler else workers
            where = f"on {scheduler}" if scheduler else f"on a LocalCluster of {workers} worker{'s' if workers > 1 else ''}"
            print(f"sweep: {len(plan.points)} points, {len(plan.runs)} runs ({already} done already, "
                  f"{len(todo)} to run) {where}"
                  + (f" ({nworkers} workers now)" if scheduler else "")
                  + f"; dashboard {client.dashboard_link}", file=sys.stderr, flush=True)
            import cloudpickle
            from dask.distributed import wait
            cloudpickle.register_pickle_by_value(point_module)
            for h in todo:
                r = plan.runs[h]
                task = {"hash": h, "argv": r.argv(stochz), "timeout_s": spec.timeout_s, "config": r.config}
                futures[client.submit(point_module.run_point, task, key=f"stochz-point-{h}", pure=False)] = h
            progress = Progress(len(todo), sys.stderr.isatty())
            pending = set(futures)
            last_table = time.monotonic()
            running, last_poll = None, 0.0
            while pending:
                try:
                    done, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for fut in done:
                    h = futures[fut]
                    try:
                        res = fut.result()
                    except Exception as e:  # noqa: BLE001 - KilledWorker and the like: the point failed
                        res = {"hash": h, "status": "failed", "exit_code": None, "wall_s": None,
                               "error": f"{type(e).__name__}: {e}".replace("\n", " "), "worker": None}
                    command = shlex.join(plan.runs[h].argv(stochz) + ["--out", "OUT"])
                    write_run(runs_dir, res, command)
                    results.forget(h)
                    counts[res["status"]] += 1
                if progress.enabled and time.monotonic() - last_poll >= 1.0:  # only the bar shows it
                    running, last_poll = _running(client), time.monotonic()
                progress.show(counts["ok"], counts["failed"], running)
                if done and time.monotonic() - last_table >= TABLE_EVERY_S:
                    results.write(out)
                    last_table = time.monotonic()
            progress.close()
            finished = True
        except KeyboardInterrupt:
            interrupted = True
        finally:
            signal.signal(signal.SIGTERM, old_term)
            if client is not None:
                try:
                    if interrupted:
                        client.cancel(list(futures), force=True)
                    client.close(timeout=10)
                except Exception:  # noqa: BLE001 - shutting down; the table below is what matters
                    pass
            if cluster is not None:
                try:
                    cluster.close(timeout=10)
                except Exception:  # noqa: BLE001
                    pass
            if not finished and not interrupted:
                results.write(out)  # e.g. the scheduler went away: the table still matches the run folders
    df = results.write(out)
    elapsed = time.monotonic() - t0
    ok = int((df["status"] == "ok").sum()) if len(df) else 0
    failed = int((df["status"] == "failed").sum()) if len(df) else 0
    if interrupted:
        sys.stderr.write(f"\nsweep: interrupted; {len(df)} of {len(plan.points)} points in the table "
                         f"({ok} ok, {failed} failed); the same command resumes\n")
        return 130
    for m in spec.metrics:
        if ok and df.loc[df["status"] == "ok", m].isna().all():
            print(f"sweep: warning: metric {m} is in no run's stats.json", file=sys.stderr)
    print(f"sweep: {len(plan.points)} points: {ok} ok, {failed} failed; ran {counts['ok'] + counts['failed']} "
          f"now{' ' + where if where else ''} in {elapsed:.1f} s ({already} done already); "
          f"{os.path.join(out, 'results.csv')}, {os.path.join(out, 'results.parquet')}")
    return 0
