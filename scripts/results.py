#!/usr/bin/env python3
"""Regenerates the tables of docs/RESULTS.md from the sweeps in docs/sweeps/.

    python3 scripts/results.py [--only paper1,paper2,paper3,paper4] [--out DIR] [--workers N]

Runs `build/stochz sweep docs/sweeps/<spec>.yaml --out DIR/<spec>` for each spec
the chosen papers need (every point its own `stochz run`, on Dask; a rerun only
runs what is missing), then prints Markdown tables made from each
DIR/<spec>/results.csv. Nothing is computed here but sums and ratios of the
stats.json figures the table holds. Standard library only.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STOCHZ = os.path.join(ROOT, "build", "stochz")
DB = "memory.bytes.depth_read+memory.bytes.depth_write"
SPECS = {
    "paper1": ["paper1_fig4", "paper1_cache"],
    "paper2": ["paper2"],
    "paper3": ["paper3"],
    "paper4": ["paper4_large_terrain", "paper4_motion", "paper4_render_states", "paper4_foliage"],
}


class Table:
    """A sweep's results.csv, looked up by scene file name, case and swept keys."""

    def __init__(self, out_dir):
        self.dir = out_dir
        with open(os.path.join(out_dir, "results.csv"), newline="") as f:
            self.rows = list(csv.DictReader(f))
        bad = [r for r in self.rows if r["status"] != "ok"]
        if bad:
            sys.exit(f"{out_dir}: {len(bad)} failed points, e.g. {bad[0]['case']}: {bad[0]['error']}")

    def get(self, scene=None, case=None, **keys):
        keys = {k.replace("__", "."): str(v) for k, v in keys.items()}
        hits = [r for r in self.rows
                if (scene is None or os.path.basename(r["scene"]) == scene)
                and (case is None or r.get("case") == case)
                and all(r.get(k) == v for k, v in keys.items())]
        if len(hits) != 1:
            sys.exit(f"{self.dir}: {len(hits)} rows for scene={scene} case={case} {keys}")
        return hits[0]

    def baseline_stats(self, row):
        with open(os.path.join(self.dir, "runs", row["baseline_hash"], "stats.json")) as f:
            return json.load(f)


def num(s):
    """A table cell as jq -r prints it: integral numbers without a fraction."""
    v = float(s)
    return str(int(v)) if v.is_integer() else s


def i(row, col):
    return int(float(row[col]))


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def pct(a, b):
    return f"{100.0 * a / b:.1f}%" if b else "-"


def mb(b):
    return f"{b / 1e6:.2f}"


def paper1(t):
    fig4, cache = t["paper1_fig4"], t["paper1_cache"]
    print("### Paper I Fig. 4: depth bandwidth relative to RAW (8x8-sample tiles, 32 kB cache)\n")
    cases = ["Post DO", "Pre DO", "Pre DO opportunistic", "Hybrid DO", "Pre DO, modulo index", "Post C", "Pre C"]
    rows = []
    for s in ["large_terrain.json", "engine.json", "clearcoat.json", "default.json"]:
        raw = i(fig4.get(s, "RAW"), DB)
        rows.append([s, f"{raw / 1e6:.2f} MB"] + [pct(i(fig4.get(s, c), DB), raw) for c in cases])
    print(table(["scene", "RAW bytes"] + cases, rows))
    print()

    print("### Paper I Fig. 6: depth bandwidth against depth cache size (large_terrain)\n")
    sweep = ["RAW", "Post DO", "Pre DO", "Post C", "Pre C"]
    rows = []
    for kb in [2, 4, 8, 16, 32, 64, 128]:
        rows.append([f"{kb} kB"] + [f"{i(cache.get(None, c, cache__depth__size_kb=kb), DB) / 1e6:.2f}" for c in sweep])
    print(table(["depth cache"] + [f"{n} (MB)" for n in sweep], rows))
    print()

    print("### Paper I Fig. 7: compress / decompress calls relative to post-cache DO (large_terrain)\n")
    freq = ["Pre DO", "Pre DO opportunistic"]
    rows = []
    for kb in [8, 16, 32, 64]:
        base = cache.get(None, "Post DO", cache__depth__size_kb=kb)
        bc, bd = i(base, "codec.compress_calls"), i(base, "codec.decompress_calls")
        row = [f"{kb} kB", f"{bc} / {bd}"]
        for c in freq:
            r = cache.get(None, c, cache__depth__size_kb=kb)
            row.append(f"{i(r, 'codec.compress_calls') / max(bc, 1):.2f}x / "
                       f"{i(r, 'codec.decompress_calls') / max(bd, 1):.2f}x")
        rows.append(row)
    print(table(["depth cache", "Post DO calls (compress / decompress)"] + freq, rows))
    print()


def paper2(t):
    p2 = t["paper2"]
    print("### Paper II: AHAM11 against depth offset, post-cache, relative to RAW\n")
    setups = [("4 spp, 8x8x4", 4), ("16 spp, 4x4x16", 16)]
    codecs = ["DO", "AHAM11", "AHAM11+DO"]
    rows = []
    for s in ["chess_motion.json", "spheres_motion.json", "camera_motion.json", "skinned_motion.json",
              "large_terrain.json"]:
        for tn, spp in setups:
            raw = i(p2.get(s, "RAW", scene__spp=spp), DB)
            wraw = i(p2.get(s, "RAW, whole tiles", scene__spp=spp), DB)
            row = [s, tn, f"{raw / 1e6:.2f} MB", pct(wraw, raw)]
            for c in codecs:
                b = i(p2.get(s, c, scene__spp=spp), DB)
                row.append(f"{pct(b, raw)} ({pct(b, wraw)})")
            rows.append(row)
    print("Each codec: bytes relative to RAW per line (our default organisation), and in parentheses")
    print("relative to RAW in the same whole-tile post-cache organisation.\n")
    print(table(["scene", "tiles", "RAW bytes (per line)", "RAW, whole tiles"] + codecs, rows))
    print()


def paper3(t):
    p3 = t["paper3"]
    print("### Paper III: GPE against RAW (one-line 4x4x1 tiles), DO and AHAM11, pre-cache\n")
    setups = [("4 spp, 16x16x1", 4), ("16 spp, 8x8x4", 16)]
    codecs = ["GPE", "GPE screen", "DO", "AHAM11+DO"]
    rows = []
    for s in ["chess_motion.json", "spheres_motion.json", "camera_motion.json", "skinned_motion.json",
              "chess_defocus.json", "chess_motion_defocus.json"]:
        for tn, spp in setups:
            first = p3.get(s, codecs[0], scene__spp=spp)
            b = p3.baseline_stats(first)["memory"]["bytes"]
            raw = b["depth_read"] + b["depth_write"]
            row = [s, tn, f"{raw / 1e6:.2f} MB"]
            for c in codecs:
                row.append(pct(i(p3.get(s, c, scene__spp=spp), DB), raw))
            rows.append(row)
    print(table(["scene", "tiles", "RAW 4x4x1 bytes"] + codecs, rows))
    print()


def _hiz_rows(t, scene):
    get = lambda case: t.get(scene, case)  # noqa: E731
    depth = lambda r: i(r, "memory.bytes.depth_read") + i(r, "memory.bytes.depth_write")  # noqa: E731
    hiz = lambda r: i(r, "memory.bytes.hiz_read") + i(r, "memory.bytes.hiz_write")  # noqa: E731

    def row(case, label, o="oracle", f="forward"):
        r, ro, rf = get(case), get(o), get(f)
        c = float(r["hiz.culled_16"])
        return (f"| {label} | {num(r['hiz.culled_16'])} | {pct(c, float(ro['hiz.culled_16']))} | {mb(depth(r))} | "
                f"{mb(hiz(r))} | {pct(depth(r) + hiz(r), depth(rf) + hiz(rf))} | {mb(i(r, 'memory.bytes.total'))} |")

    def prow(case, scene_label, label, o="oracle", f="forward"):
        r, ro, rf = get(case), get(o), get(f)
        return (f"| {scene_label} | {label} | {float(r['hiz.feedback_observed.delay_tiles_mean']):.1f} / "
                f"{num(r['hiz.feedback_observed.delay_tiles_p99'])} | "
                f"{float(r['hiz.feedback_observed.delay_ns_mean']):.0f} | "
                f"{pct(float(r['hiz.culled_16']), float(ro['hiz.culled_16']))} | "
                f"{pct(depth(r) + hiz(r), depth(rf) + hiz(rf))} |")
    return get, row, prow


HEADER = ("| configuration | culled (16-sample tiles) | of ORACLE | depth MB | HiZ MB | depth+HiZ vs FORWARD | total MB |\n"
          "|---|---:|---:|---:|---:|---:|---:|")


def paper4(t):
    lt = t["paper4_large_terrain"]
    get, row, prow = _hiz_rows(lt, "large_terrain.json")
    print("### large_terrain (1920x1080, 4 spp, 8x8-pixel depth tiles, 32 kB depth / 16 kB HiZ cache)\n")
    print(HEADER)
    for case, label in [("oracle", "`oracle`"), ("forward", "`forward`"), ("instant_feedback", "`instant_feedback`"),
                        ("zmask", "`zmask` (2 layers, 32-sample tiles)"), ("zmask 3 layers", "`zmask` (3 layers)"),
                        ("zmask 4 layers", "`zmask` (4 layers)"),
                        ("zmask 128 samples", "`zmask` (2 layers, 128-sample tiles, unpacked)"),
                        ("packed_zmask", "`packed_zmask`"), ("tzslice", "`tzslice`")]:
        print(row(case, label))
    p = get("packed_zmask")
    print()
    print(f"PACKED ZMASK: {num(p['hiz.packed_line_decodes'])} line decodes (HiZ cache misses), "
          f"{num(p['hiz.packed_writes_mask_forced'])} packed writes with forced mask blocks "
          f"({num(p['hiz.packed_blocks_forced'])} blocks); HiZ cache {num(p['config.cache.hiz.size_kb'])} kB configured -> "
          f"{num(p['cache.hiz.hits'])} hits / {num(p['cache.hiz.misses'])} misses.")
    print()

    mo = t["paper4_motion"]
    for sc in ["chess_motion", "spheres_motion"]:
        mget, mrow, _ = _hiz_rows(mo, sc + ".json")
        print(f"### {sc} (960x540, 4 spp, motion blur; culled counted in 4x4x1 = 16-sample tiles)\n")
        print(HEADER)
        for case, label in [("oracle", "`oracle`"), ("forward", "`forward`"),
                            ("tzslice", "`tzslice` (zmax per 4x4x1 slice)"),
                            ("zmask 64 samples", "`zmask` (2 layers, 64-sample tiles: Paper IV's motion setup)"),
                            ("zmask", "`zmask` (2 layers, 32-sample tiles)"), ("packed_zmask", "`packed_zmask`")]:
            print(mrow(case, label))
        print()
        print(f"ZMASK (64) / TZSLICE culled: "
              f"{pct(float(mget('zmask 64 samples')['hiz.culled_16']), float(mget('tzslice')['hiz.culled_16']))}")
        print()

    rs = t["paper4_render_states"]
    rget, rrow, _ = _hiz_rows(rs, "render_states.json")
    print("### render_states (256x160, 4 spp; draws with less_equal, greater, greater_equal, always, equal, not_equal, never)\n")
    print(HEADER)
    for a in ["oracle", "forward", "instant_feedback", "zmask", "packed_zmask", "tzslice"]:
        print(rrow(a, f"`{a}`"))
    print()
    print(f"Entries converted between the less and greater representations: ZMASK "
          f"{num(rget('zmask')['hiz.direction_switches'])}, PACKED ZMASK {num(rget('packed_zmask')['hiz.direction_switches'])}, "
          f"TZSLICE {num(rget('tzslice')['hiz.direction_switches'])}; feedback messages dropped after a raising write "
          f"(instant feedback): {num(rget('instant_feedback')['hiz.feedback_stale'])}.")
    print()

    print("### Feedback delay on large_terrain (Paper IV Fig. 7 style)\n")
    print("Delay in tiles: hiz.feedback_delay_tiles with hiz.feedback_latency_ns=0 (the pipeline's own latency remains);")
    print("delay in time: hiz.feedback_latency_ns with no tile delay. ZMASK for reference.\n")
    print(HEADER.replace("| configuration |", "| feedback delay |"))
    for d in [0, 10, 100, 1000, 10000, 100000]:
        print(row(f"feedback {d} tiles", f"{d} tiles"))
    for ns in [1000, 10000, 100000, 1000000]:
        print(row(f"feedback {ns} ns", f"{ns} ns"))
    print(row("forward", "FORWARD (infinite delay)"))
    print(row("zmask", "ZMASK"))
    print()

    print("### Feedback delay from the pipeline itself (hiz.algorithm=feedback, no added delay)\n")
    print("No FIFO or latency added (hiz.feedback_latency_ns=0): the delay is what the timed pipeline makes of")
    print("memory latency, depth-cache size, tiles in flight and (foliage) late-Z shading cost. Measured per")
    print("message from the tile's HiZ test to its feedback being applied (hiz.feedback_observed.*).\n")
    print("| scene | pipeline | observed delay, tiles (mean / p99) | ns (mean) | culled of ORACLE | depth+HiZ vs FORWARD |")
    print("|---|---|---:|---:|---:|---:|")
    for lat in [50, 400, 2000, 8000]:
        print(prow(f"pipeline memory.latency_ns={lat}", "large_terrain", f"memory.latency_ns={lat}"))
    for kb in [2, 8, 128]:
        print(prow(f"pipeline cache.depth.size_kb={kb}", "large_terrain", f"cache.depth.size_kb={kb}",
                   f"oracle cache.depth.size_kb={kb}", f"forward cache.depth.size_kb={kb}"))
    for tif in [1, 32]:
        print(prow(f"pipeline ztest.tiles_in_flight={tif}", "large_terrain", f"ztest.tiles_in_flight={tif}"))
    for fd in [64, 512, 4096]:
        print(prow(f"pipeline memory.latency_ns=2000, ztest.fifo_depth={fd}", "large_terrain",
                   f"memory.latency_ns=2000, ztest.fifo_depth={fd}"))
    fo = t["paper4_foliage"]
    _, _, fprow = _hiz_rows(fo, "foliage.json")
    for spc in [32, 4, 1]:
        print(fprow(f"feedback shader.samples_per_cycle={spc}", "foliage",
                    f"shader.samples_per_cycle={spc} (late-Z leaves)"))
    for kb in [32, 2]:
        for trig in ["update", "eviction"]:
            case = f"trigger {trig}, cache.depth.size_kb={kb}"
            f = "forward" if kb == 32 else f"forward cache.depth.size_kb={kb}"
            print(prow(case, "large_terrain", f"hiz.feedback_trigger={trig}, cache.depth.size_kb={kb} "
                                              f"({num(get(case)['hiz.feedback_messages'])} messages)", "oracle", f))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="paper1,paper2,paper3,paper4")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "results"))
    ap.add_argument("--workers", type=int)
    a = ap.parse_args()
    if not os.path.exists(STOCHZ):
        sys.exit("build/stochz not found: run scripts/build.sh first")
    parts = a.only.split(",")
    for p in parts:
        if p not in SPECS:
            sys.exit(f"--only: unknown part {p} (expected {', '.join(SPECS)})")
    tables = {}
    for p in parts:
        for name in SPECS[p]:
            out = os.path.join(a.out, name)
            cmd = [STOCHZ, "sweep", os.path.join("docs", "sweeps", name + ".yaml"), "--out", out]
            if a.workers:
                cmd += ["--workers", str(a.workers)]
            r = subprocess.run(cmd, cwd=ROOT, stdout=sys.stderr)
            if r.returncode != 0:
                sys.exit(f"{' '.join(cmd)} exited {r.returncode}")
            tables[name] = Table(out)
    for p in parts:
        {"paper1": paper1, "paper2": paper2, "paper3": paper3, "paper4": paper4}[p](tables)


if __name__ == "__main__":
    main()
