"""A finished spec reruns nothing; deleted run folders rerun exactly; failed
points are rows, and a rerun runs only them."""
import os
import shutil

from conftest import TINY, log_lines, make_wrapper, read_table, sweep, write_spec


def test_rerun_starts_no_simulation_and_three_deleted_runs_rerun_exactly(tmp_path):
    log = str(tmp_path / "runs.log")
    wrapper = make_wrapper(tmp_path / "stochz-logged", log)
    spec = write_spec(tmp_path / "spec.json", {"set": dict(TINY),
                                                "grid": {"cache.depth.size_kb": [4, 32, 64], "codec.name": ["raw", "plane"]},
                                                "seeds": [1, 2]})
    out = tmp_path / "out"
    sweep(spec, "--out", out, "--stochz", wrapper, "--workers", 2, check=True)
    assert len(log_lines(log)) == 12
    first = read_table(out)
    assert len(first) == 12 and (first["status"] == "ok").all()

    p = sweep(spec, "--out", out, "--stochz", wrapper, check=True)
    assert len(log_lines(log)) == 12  # nothing started
    assert "ran 0 now" in p.stdout
    assert read_table(out).equals(first)

    gone = list(first["config_hash"][[1, 6, 10]])
    for h in gone:
        shutil.rmtree(out / "runs" / h)
    sweep(spec, "--out", out, "--stochz", wrapper, "--workers", 2, check=True)
    new = log_lines(log)[12:]
    assert len(new) == 3
    again = read_table(out)
    assert len(again) == 12 and again["config_hash"].is_unique
    for h in gone:
        assert (out / "runs" / h / "stats.json").exists()
    cols = [c for c in first.columns if c != "wall_s"]
    assert again[cols].equals(first[cols])


def test_failed_points_are_rows_and_a_rerun_runs_only_them(tmp_path):
    log = str(tmp_path / "runs.log")
    flag = tmp_path / "fail"
    flag.write_text("")
    wrapper = make_wrapper(tmp_path / "stochz-failing", log, fail_flag=str(flag))
    spec = write_spec(tmp_path / "spec.json", {"set": dict(TINY), "grid": {"cache.depth.size_kb": [4, 8, 16, 32]},
                                                "timeout_s": 3})
    out = tmp_path / "out"
    p = sweep(spec, "--out", out, "--stochz", wrapper, "--workers", 2, check=True)
    assert "2 ok, 2 failed" in p.stdout
    t = read_table(out).set_index("cache.depth.size_kb")
    assert list(t["status"]) == ["ok", "failed", "failed", "ok"]
    assert t.loc[8, "exit_code"] == -11 and t.loc[8, "error"] == "killed by SIGSEGV"
    assert t.loc[16, "error"] == "time-out after 3 s (timeout_s)"
    assert t.loc[[8, 16], "memory.bytes.total"].isna().all()
    assert t.loc[[4, 32], "memory.bytes.total"].notna().all()
    assert not (out / "runs" / t.loc[8, "config_hash"] / "stats.json").exists()

    flag.unlink()
    n = len(log_lines(log))
    p = sweep(spec, "--out", out, "--stochz", wrapper, "--workers", 2, check=True)
    assert len(log_lines(log)) == n + 2
    t2 = read_table(out).set_index("cache.depth.size_kb")
    assert (t2["status"] == "ok").all()
    assert list(t2.loc[[4, 32], "wall_s"]) == list(t.loc[[4, 32], "wall_s"])  # kept, not rerun
