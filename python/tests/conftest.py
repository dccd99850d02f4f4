"""Shared helpers of the sweep tests (run by ctest: python/CMakeLists.txt).

Every test drives `stochz sweep` as a user does, through the C++ binary
(STOCHZ_BINARY), on tiny frames of the embedded default scene.
"""
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time

import pytest

STOCHZ = os.environ.get("STOCHZ_BINARY") or os.path.join(
    os.path.dirname(__file__), "..", "..", "build", "stochz")
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
VENV_BIN = os.path.dirname(sys.executable)

# The default scene at 80x48: a frame takes a few tens of milliseconds.
TINY = {"scene.width": 80, "scene.height": 48}


def write_spec(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
    return str(path)


def sweep(*args, env=None, timeout=600, check=False):
    e = dict(os.environ)
    if env:
        e.update(env)
    p = subprocess.run([STOCHZ, "sweep", *map(str, args)], capture_output=True, text=True, env=e,
                       timeout=timeout, stdin=subprocess.DEVNULL)
    if check and p.returncode != 0:
        raise AssertionError(f"stochz sweep {args} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p


def run_bare(sets, scene=None, out=None):
    """One plain `stochz run` of a point, the independent reference for a row."""
    cmd = [STOCHZ, "run", "--quiet", "--out", str(out)]
    if scene:
        cmd += ["--scene", scene]
    for k, v in sets.items():
        cmd += ["--set", f"{k}={json.dumps(v)}"]
    subprocess.run(cmd, check=True, capture_output=True)
    with open(os.path.join(out, "stats.json")) as f:
        return json.load(f)


def make_wrapper(path, log, fail_flag=None):
    """A stand-in stochz that logs every `run` it starts, then runs the real one.
    With fail_flag present: a point with cache.depth.size_kb=8 crashes (SIGSEGV)
    and one with cache.depth.size_kb=16 hangs (for the per-point time-out)."""
    fail = ""
    if fail_flag:
        fail = f'''if [ "$1" = run ] && [ -e "{fail_flag}" ]; then
  case "$*" in
    *cache.depth.size_kb=8\\ *|*cache.depth.size_kb=8) kill -SEGV $$ ;;
    *cache.depth.size_kb=16\\ *|*cache.depth.size_kb=16) exec sleep 60 ;;
  esac
fi
'''
    with open(path, "w") as f:
        f.write(f'''#!/bin/sh
if [ "$1" = run ]; then echo "$*" >> "{log}"; fi
{fail}exec "{os.path.abspath(STOCHZ)}" "$@"
''')
    os.chmod(path, os.stat(path).st_mode | stat.S_IEXEC)
    return str(path)


def log_lines(log):
    if not os.path.exists(log):
        return []
    with open(log) as f:
        return [ln for ln in f.read().splitlines() if ln]


def read_table(out):
    import pandas as pd
    return pd.read_parquet(os.path.join(out, "results.parquet"))


class ExternalCluster:
    """A `dask scheduler` and N `dask worker` processes on loopback, started by hand."""

    def __init__(self, tmp, nworkers=2, nanny=True):
        self.file = os.path.join(tmp, "scheduler.json")
        self.procs, self.workers = [], []
        self.log = open(os.path.join(tmp, "cluster.log"), "w")
        dask = os.path.join(VENV_BIN, "dask")
        self.scheduler = subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", self.file], stdout=self.log, stderr=self.log, start_new_session=True)
        self.procs.append(self.scheduler)
        deadline = time.monotonic() + 60
        while not os.path.exists(self.file):
            if time.monotonic() > deadline or self.scheduler.poll() is not None:
                raise RuntimeError("dask scheduler did not start")
            time.sleep(0.1)
        time.sleep(0.2)  # the file is written whole before its rename? read until it parses
        while True:
            try:
                with open(self.file) as f:
                    self.address = json.load(f)["address"]
                break
            except (ValueError, KeyError):
                time.sleep(0.1)
        for _ in range(nworkers):
            w = subprocess.Popen([dask, "worker", "--scheduler-file", self.file, "--nthreads", "1",
                                  "--nworkers", "1", "--host", "127.0.0.1", "--no-dashboard"]
                                 + ([] if nanny else ["--no-nanny"]),
                                 stdout=self.log, stderr=self.log, start_new_session=True)
            self.procs.append(w)
            self.workers.append(w)
        self.wait_workers(nworkers)

    def wait_workers(self, n, timeout=90):
        from distributed import Client
        with Client(self.address, timeout="30s") as c:
            c.wait_for_workers(n, timeout=timeout)

    def close(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        self.log.close()


@pytest.fixture
def external_cluster(tmp_path):
    c = ExternalCluster(str(tmp_path))
    yield c
    c.close()


def copy_tree(src, dst):
    shutil.copytree(src, dst)
