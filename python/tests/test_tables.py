"""The same table, every metric of every row, from --workers 1, the default
LocalCluster and a separately started `dask scheduler` + two `dask worker`s;
and each row holds what a plain `stochz run` of its point gives."""
import json
import os

from conftest import TINY, read_table, run_bare, sweep, write_spec

METRICS = ["frame.simulated_ns", "memory.bytes.total", "memory.bytes.depth_read+memory.bytes.depth_write",
           "cache.depth.misses", "hiz.culled_16", "depth_buffer.hash", "scene.effects.motion"]
SPEC = {
    "scenes": ["default"],
    "set": dict(TINY),
    "grid": {"cache.depth.size_kb": [4, 32], "codec.name": ["raw", "depth_offset"]},
    "zip": {"memory.latency_ns": [50, 400], "memory.bytes_per_cycle": [64, 16]},
    "seeds": [1, 2],
    "metrics": METRICS,
    "baseline": {"codec.name": "raw"},
}
SWEPT = ["cache.depth.size_kb", "codec.name", "memory.latency_ns", "memory.bytes_per_cycle", "scene.seed"]


def test_one_worker_local_cluster_and_external_cluster_give_the_same_table(tmp_path, external_cluster):
    spec = write_spec(tmp_path / "spec.json", SPEC)
    outs = [tmp_path / "w1", tmp_path / "local", tmp_path / "external"]
    sweep(spec, "--out", outs[0], "--workers", 1, check=True)
    sweep(spec, "--out", outs[1], check=True)
    p = sweep(spec, "--out", outs[2], "--scheduler", external_cluster.address, check=True)
    assert external_cluster.address in p.stderr
    tables = [read_table(o) for o in outs]
    t = tables[0]
    assert list(t.columns) == (["scene", "status", "exit_code", "error", "wall_s", "config_hash"] + SWEPT + METRICS
                               + [f"{m}/baseline" for m in METRICS] + ["baseline_hash"])
    assert len(t) == 16 and (t["status"] == "ok").all()
    assert t["config_hash"].is_unique
    for other in tables[1:]:
        a, b = t.drop(columns=["wall_s"]), other.drop(columns=["wall_s"])
        assert a.equals(b), (a.compare(b) if a.shape == b.shape else (a.shape, b.shape))
    # The CSV holds the same table as the Parquet file.
    import pandas as pd
    csv = pd.read_csv(outs[0] / "results.csv")
    assert list(csv.columns) == list(t.columns)
    assert list(csv["memory.bytes.total"]) == list(t["memory.bytes.total"])

    # Against plain `stochz run`s of a few points, and the ratios by hand.
    for i in (0, 5, 11, 14):
        row = t.iloc[i]
        sets = dict(TINY, **{k: (row[k].item() if hasattr(row[k], "item") else row[k]) for k in SWEPT})
        st = run_bare(sets, out=tmp_path / f"bare{i}")
        assert st["frame"]["simulated_ns"] == row["frame.simulated_ns"]
        assert st["memory"]["bytes"]["total"] == row["memory.bytes.total"]
        assert (st["memory"]["bytes"]["depth_read"] + st["memory"]["bytes"]["depth_write"]
                == row["memory.bytes.depth_read+memory.bytes.depth_write"])
        assert st["cache"]["depth"]["misses"] == row["cache.depth.misses"]
        assert st["depth_buffer"]["hash"] == row["depth_buffer.hash"]
        assert bool(row["scene.effects.motion"]) is st["scene"]["effects"]["motion"]
        with open(outs[0] / "runs" / row["config_hash"] / "stats.json") as f:
            kept = json.load(f)
        assert kept["config"] == st["config"]
        base = t[(t["codec.name"] == "raw") & (t["cache.depth.size_kb"] == row["cache.depth.size_kb"])
                 & (t["memory.latency_ns"] == row["memory.latency_ns"]) & (t["scene.seed"] == row["scene.seed"])]
        assert len(base) == 1 and base.iloc[0]["config_hash"] == row["baseline_hash"]
        assert row["memory.bytes.total/baseline"] == row["memory.bytes.total"] / base.iloc[0]["memory.bytes.total"]
    # The codec changes bytes, never the depth buffer.
    for _, g in t.groupby(["scene.seed"]):
        assert g["depth_buffer.hash"].nunique() == 1
    assert t["depth_buffer.hash"].nunique() == 2  # the seed changes the sample pattern
