"""A worker killed mid-sweep loses no point and duplicates none; Ctrl-C leaves a
consistent table that the same command completes."""
import json
import os
import signal
import subprocess
import time

import psutil

from conftest import STOCHZ, log_lines, make_wrapper, read_table, run_bare, write_spec

# The default scene at its own 320x180 with 16 spp: long enough a frame to be caught running.
SLOW = {"set": {"scene.spp": 16}, "grid": {"cache.depth.size_kb": [4, 8, 16, 32, 64, 128]}, "seeds": [1, 2]}


def _stochz_children(pids):
    """(stochz run process, its parent) under the given process trees."""
    found = []
    for pid in pids:
        try:
            for c in psutil.Process(pid).children(recursive=True):
                if c.name() == "stochz" and "run" in c.cmdline():
                    found.append((c, c.parent()))
        except psutil.NoSuchProcess:
            pass
    return found


def _runs_done(out):
    d = out / "runs"
    return [n for n in os.listdir(d) if not n.startswith(".")] if d.exists() else []


def test_killed_worker_loses_no_point_and_duplicates_none(tmp_path, external_cluster):
    spec = write_spec(tmp_path / "spec.json", SLOW)
    out = tmp_path / "out"
    proc = subprocess.Popen([STOCHZ, "sweep", spec, "--out", str(out), "--scheduler", external_cluster.address],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    victim = None
    deadline = time.monotonic() + 120
    while victim is None and time.monotonic() < deadline and proc.poll() is None:
        running = _stochz_children([w.pid for w in external_cluster.workers])
        if running and len(_runs_done(out)) >= 1:
            victim = running[0]
            break
        time.sleep(0.02)
    assert victim is not None, "no point caught running"
    run_proc, worker_proc = victim
    killed_point = run_proc.cmdline()
    worker_pid = worker_proc.pid
    worker_proc.kill()  # SIGKILL the worker process in the middle of a point
    # Its stochz run dies with it (PR_SET_PDEATHSIG).
    psutil.wait_procs([run_proc], timeout=10)
    assert not run_proc.is_running() or run_proc.status() == psutil.STATUS_ZOMBIE
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    t = read_table(out)
    assert len(t) == 12 and t["config_hash"].is_unique and (t["status"] == "ok").all()
    pairs = set(zip(t["cache.depth.size_kb"], t["scene.seed"]))
    assert pairs == {(kb, s) for kb in SLOW["grid"]["cache.depth.size_kb"] for s in SLOW["seeds"]}
    assert sorted(_runs_done(out)) == sorted(t["config_hash"])
    # The killed point ran again elsewhere, and its row is the plain run's.
    kv = dict(killed_point[i + 1].split("=", 1) for i, a in enumerate(killed_point) if a == "--set")
    kb, seed = int(kv["cache.depth.size_kb"]), int(kv["scene.seed"])
    row = t[(t["cache.depth.size_kb"] == kb) & (t["scene.seed"] == seed)].iloc[0]

    with open(out / "runs" / row["config_hash"] / "result.json") as f:
        assert not json.load(f)["worker"].endswith(f":{worker_pid}")
    st = run_bare({"scene.spp": 16, "cache.depth.size_kb": kb, "scene.seed": seed}, out=tmp_path / "bare")
    assert row["memory.bytes.total"] == st["memory"]["bytes"]["total"]
    assert row["frame.simulated_ns"] == st["frame"]["simulated_ns"]


def test_ctrl_c_leaves_a_consistent_table_and_the_same_command_completes_it(tmp_path):
    log = str(tmp_path / "runs.log")
    wrapper = make_wrapper(tmp_path / "stochz-logged", log)
    spec = write_spec(tmp_path / "spec.json", SLOW)
    out = tmp_path / "out"
    cmd = [STOCHZ, "sweep", spec, "--out", str(out), "--workers", "2", "--stochz", wrapper]
    mark = {**os.environ, "STOCHZ_TEST_MARK": str(tmp_path)}  # inherited by every process of this sweep
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
                            env=mark)
    deadline = time.monotonic() + 120
    while len(_runs_done(out)) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "the same command resumes" in stderr
    t = read_table(out)
    done = _runs_done(out)
    assert 3 <= len(t) < 12 and t["config_hash"].is_unique and (t["status"] == "ok").all()
    assert sorted(t["config_hash"]) == sorted(done)
    time.sleep(1)
    leftovers = []
    for q in psutil.process_iter():
        try:
            if q.environ().get("STOCHZ_TEST_MARK") == str(tmp_path) and q.status() != psutil.STATUS_ZOMBIE:
                leftovers.append(q.cmdline())
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            pass
    assert leftovers == []  # no worker and no stochz run outlives the interrupted sweep
    started = len(log_lines(log))
    p = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr
    assert len(log_lines(log)) - started == 12 - len(t)  # only the missing points ran
    t2 = read_table(out)
    assert len(t2) == 12 and t2["config_hash"].is_unique and (t2["status"] == "ok").all()
    kept = t2.set_index("config_hash").loc[list(t["config_hash"])]
    assert list(kept["wall_s"]) == list(t["wall_s"])
