"""`stochz sweep plot`: one line per --by value, the Pareto front against a
brute-force reference, PNG + SVG; bad columns exit 2."""
import random
import xml.etree.ElementTree as ET

import pandas as pd

from conftest import STOCHZ, sweep
from stochz_sweep.plot import pareto_front


def brute_front(pts):
    """Points no other point dominates (<= in both, < in one), by definition."""
    return sorted(i for i, p in enumerate(pts)
                  if not any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in pts))


def test_pareto_front_matches_the_definition():
    rng = random.Random(7)
    for n in range(1, 60):
        pts = [(rng.randint(0, 12), rng.randint(0, 12)) for _ in range(n)]  # many ties
        assert sorted(pareto_front(pts)) == brute_front(pts), pts


def _table(tmp_path):
    rows = []
    for codec, scale in (("raw", 1.0), ("depth_offset", 0.7), ("plane", 0.8)):
        for kb in (4, 8, 16, 32):
            rows.append({"scene": "default", "status": "ok", "cache.depth.size_kb": kb, "codec.name": codec,
                         "memory.bytes.total": int(scale * 1e6 / kb ** 0.5),
                         "frame.simulated_ns": 1000.0 * kb ** 0.3 / scale})
    rows.append({"scene": "default", "status": "failed", "cache.depth.size_kb": 64, "codec.name": "raw",
                 "memory.bytes.total": None, "frame.simulated_ns": None})
    df = pd.DataFrame(rows)
    df["memory.bytes.total"] = df["memory.bytes.total"].astype("Int64")
    df.to_parquet(tmp_path / "results.parquet", index=False)
    return df


def test_plot_writes_png_and_svg_with_a_line_per_by_value_and_the_front(tmp_path):
    df = _table(tmp_path)
    p = sweep("plot", tmp_path, "--x", "cache.depth.size_kb", "--y", "memory.bytes.total", "--by", "codec.name",
              "--pareto", "frame.simulated_ns", "--logx")
    assert p.returncode == 0, p.stderr
    png, svg = p.stdout.split()
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    ids = {e.get("id") for e in ET.parse(svg).iter() if e.get("id")}
    assert {"series:raw", "series:depth_offset", "series:plane"} <= ids
    assert not any(i.startswith("series:") and i.split(":", 1)[1] not in ("raw", "depth_offset", "plane") for i in ids)
    assert {"pareto:front", "pareto:points"} <= ids
    ok = df[df["status"] == "ok"]
    pts = list(zip(ok["frame.simulated_ns"], ok["memory.bytes.total"].astype(float)))
    assert len(pareto_front(pts)) >= 2  # bytes and time pull in opposite directions here


def test_plot_names_an_unknown_column(tmp_path):
    _table(tmp_path)
    p = sweep("plot", tmp_path, "--x", "cache.depth.size_kb", "--y", "memory.bytes.totl")
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "--y" in p.stderr and "memory.bytes.totl" in p.stderr


def test_plot_without_results_exits_2(tmp_path):
    p = sweep("plot", tmp_path / "nothing", "--x", "a", "--y", "b")
    assert p.returncode == 2 and "no results.parquet" in p.stderr
