"""What a Dask worker runs for one point: one `stochz run` process.

Standard library only: the engine ships this module to the workers by value
(cloudpickle), so a worker of any Dask cluster can run points without this
package installed, as long as it sees the stochz binary and the scene files at
the same paths.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time

_SETPRIV = shutil.which("setpriv")


def _signal_name(n):
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


def run_point(task):
    """task: {"hash", "argv" (a stochz run command without --out), "timeout_s", "config"}.

    Returns a plain dict: status "ok"/"failed", exit_code, error (one line),
    wall_s, stats (the stats.json text, when ok), worker.
    """
    argv = list(task["argv"])
    # The run dies with the worker: if the worker process is killed, the kernel
    # kills its child (PR_SET_PDEATHSIG via util-linux setpriv, kept over exec).
    prefix = [_SETPRIV, "--pdeathsig", "KILL", "--"] if _SETPRIV else []
    res = {"hash": task["hash"], "worker": f"{socket.gethostname()}:{os.getpid()}", "stats": None}
    with tempfile.TemporaryDirectory(prefix=f"stochz-point-{task['hash']}-") as out:
        t0 = time.monotonic()
        try:
            p = subprocess.run(prefix + argv + ["--out", out], stdin=subprocess.DEVNULL, capture_output=True,
                               start_new_session=True,  # a Ctrl-C at the terminal is the client's to handle
                               timeout=task.get("timeout_s"))
            rc, err = p.returncode, p.stderr.decode("utf-8", "replace")
            timed_out = False
        except subprocess.TimeoutExpired as e:
            rc, err, timed_out = -signal.SIGKILL, (e.stderr or b"").decode("utf-8", "replace"), True
        res["wall_s"] = time.monotonic() - t0
        res["exit_code"] = rc
        lines = [ln.strip() for ln in err.splitlines() if ln.strip()]
        last = lines[-1] if lines else ""
        if last.startswith("stochz: "):
            last = last[len("stochz: "):]
        if timed_out:
            res.update(status="failed", error=f"time-out after {task['timeout_s']} s (timeout_s)")
        elif rc < 0:
            res.update(status="failed", error=f"killed by {_signal_name(-rc)}" + (f": {last}" if last else ""))
        elif rc != 0:
            res.update(status="failed", error=last or f"exit code {rc} and no message")
        else:
            try:
                with open(os.path.join(out, "stats.json"), encoding="utf-8") as f:
                    text = f.read()
                stats = json.loads(text)
            except (OSError, ValueError) as e:
                res.update(status="failed", error=f"exit code 0 but no readable stats.json ({e})")
                return res
            if stats.get("config") != task["config"]:
                # The configuration validated and hashed is not the one that ran.
                res.update(status="failed", error="stats.json's config differs from the validated one "
                                                  "(another stochz build on this worker?)")
                return res
            res.update(status="ok", error="", stats=text)
    return res
