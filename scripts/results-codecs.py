#!/usr/bin/env python3
"""Regenerates the codec tables of docs/RESULTS.md (Papers I-III).

Runs build/stochz on our scenes for every codec and placement and prints
markdown tables: depth bandwidth relative to RAW, the cache-size sweep of
Paper I Fig. 6 and the compress/decompress frequencies of Paper I Fig. 7.

    python3 scripts/results-codecs.py [--jobs 2] [--only paper1,paper2,paper3]

Every figure is read from the run's stats.json; nothing is computed here but
ratios. The runs are independent processes (two at a time by default).
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STOCHZ = os.path.join(ROOT, "build", "stochz")


def run(scene, sets, preset=None):
    with tempfile.TemporaryDirectory() as out:
        cmd = [STOCHZ, "run", "--quiet", "--scene", os.path.join(ROOT, scene), "--out", out]
        if preset:
            cmd += ["--preset", preset]
        for s in sets:
            cmd += ["--set", s]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)}: {p.stderr.strip()}")
        with open(os.path.join(out, "stats.json")) as f:
            return json.load(f)


def depth_bytes(st):
    b = st["memory"]["bytes"]
    return b["depth_read"] + b["depth_write"]


def get(st, dotted, default=0):
    v = st
    for k in dotted.split("."):
        if not isinstance(v, dict) or k not in v:
            return default
        v = v[k]
    return v


class Runner:
    def __init__(self, jobs):
        self.pool = cf.ThreadPoolExecutor(max_workers=jobs)
        self.cache = {}

    def submit(self, scene, sets, preset=None):
        key = (scene, tuple(sets), preset)
        if key not in self.cache:
            self.cache[key] = self.pool.submit(run, scene, list(sets), preset)
        return self.cache[key]

    def get(self, scene, sets, preset=None):
        return self.submit(scene, sets, preset).result()


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def pct(a, b):
    return f"{100.0 * a / b:.1f}%" if b else "-"


# Paper I: 8x8-sample tiles, 512-bit lines (4 lines a raw tile): 4x4 pixels at 4 spp.
# A hashed set index (cache.depth.set_index=xor) for every placement: with the
# modulo index a pre-cache codec's compressed tiles crowd into a fraction of
# the sets (docs/ARCHITECTURE.md); the "modulo" column shows what that costs.
P1_TILE = ["raster.tile_width=4", "raster.tile_height=4", "scene.spp=4", "cache.depth.set_index=xor"]
# Paper I's depth offset has the 25% and 50% modes only (6- and 14-bit residuals).
DO50 = "codec.depth_offset.max_percent=50"
P1_CONFIGS = [
    ("RAW", ["codec.name=raw"]),
    ("Post DO", ["codec.name=depth_offset", "codec.placement=post", DO50]),
    ("Pre DO", ["codec.name=depth_offset", "codec.placement=pre", DO50]),
    ("Pre DO opportunistic", ["codec.name=depth_offset", "codec.placement=pre",
                              "codec.depth_offset.update=opportunistic", DO50]),
    ("Hybrid DO", ["codec.name=depth_offset", "codec.placement=hybrid", DO50]),
    ("Pre DO, modulo index", ["codec.name=depth_offset", "codec.placement=pre", DO50,
                              "cache.depth.set_index=modulo"]),
    ("Post C", ["codec.name=combined", "codec.placement=post"]),
    ("Pre C", ["codec.name=combined", "codec.placement=pre"]),
]
P1_SCENES = ["scenes/large_terrain.json", "scenes/engine.json", "scenes/clearcoat.json", "scenes/default.json"]


def paper1(r):
    print("### Paper I Fig. 4: depth bandwidth relative to RAW (8x8-sample tiles, 32 kB cache)\n")
    for s in P1_SCENES:
        for _, c in P1_CONFIGS:
            r.submit(s, P1_TILE + c)
    rows = []
    for s in P1_SCENES:
        raw = depth_bytes(r.get(s, P1_TILE + P1_CONFIGS[0][1]))
        row = [os.path.basename(s), f"{raw / 1e6:.2f} MB"]
        for _, c in P1_CONFIGS[1:]:
            row.append(pct(depth_bytes(r.get(s, P1_TILE + c)), raw))
        rows.append(row)
    print(table(["scene", "RAW bytes"] + [n for n, _ in P1_CONFIGS[1:]], rows))
    print()

    print("### Paper I Fig. 6: depth bandwidth against depth cache size (large_terrain)\n")
    sizes = [2, 4, 8, 16, 32, 64, 128]
    s = "scenes/large_terrain.json"
    sweep = [c for c in P1_CONFIGS if c[0] in ("RAW", "Post DO", "Pre DO", "Post C", "Pre C")]
    for kb in sizes:
        for _, c in sweep:
            r.submit(s, P1_TILE + c + [f"cache.depth.size_kb={kb}"])
    rows = []
    for kb in sizes:
        row = [f"{kb} kB"]
        for _, c in sweep:
            row.append(f"{depth_bytes(r.get(s, P1_TILE + c + [f'cache.depth.size_kb={kb}'])) / 1e6:.2f}")
        rows.append(row)
    print(table(["depth cache"] + [f"{n} (MB)" for n, _ in sweep], rows))
    print()

    print("### Paper I Fig. 7: compress / decompress calls relative to post-cache DO (large_terrain)\n")
    freq = [c for c in P1_CONFIGS if c[0] in ("Post DO", "Pre DO", "Pre DO opportunistic")]
    rows = []
    for kb in [8, 16, 32, 64]:
        base = r.get(s, P1_TILE + freq[0][1] + [f"cache.depth.size_kb={kb}"])
        bc, bd = get(base, "codec.compress_calls"), get(base, "codec.decompress_calls")
        row = [f"{kb} kB", f"{bc} / {bd}"]
        for _, c in freq[1:]:
            st = r.get(s, P1_TILE + c + [f"cache.depth.size_kb={kb}"])
            row.append(f"{get(st, 'codec.compress_calls') / max(bc, 1):.2f}x / "
                       f"{get(st, 'codec.decompress_calls') / max(bd, 1):.2f}x")
        rows.append(row)
    print(table(["depth cache", "Post DO calls (compress / decompress)"] + [n for n, _ in freq[1:]], rows))
    print()


P2_SCENES = ["scenes/chess_motion.json", "scenes/spheres_motion.json", "scenes/camera_motion.json",
             "scenes/skinned_motion.json", "scenes/large_terrain.json"]


def paper2(r):
    print("### Paper II: AHAM11 against depth offset, post-cache, relative to RAW\n")
    setups = [("4 spp, 8x8x4", ["scene.spp=4", "raster.tile_width=8", "raster.tile_height=8"]),
              ("16 spp, 4x4x16", ["scene.spp=16", "raster.tile_width=4", "raster.tile_height=4"])]
    codecs = [("DO", "depth_offset"), ("AHAM11", "aham11"), ("AHAM11+DO", "aham11_do")]
    for s in P2_SCENES:
        for _, t in setups:
            for c in [("RAW", "raw")] + codecs:
                r.submit(s, t + [f"codec.name={c[1]}", "codec.placement=post"])
    # Post-cache RAW: the same whole-tile cache organisation with a codec that
    # never compresses (depth offset capped at 1% of the lines), the baseline
    # Paper II's post-cache codecs are measured against.
    whole = ["codec.name=depth_offset", "codec.placement=post", "codec.depth_offset.max_percent=1"]
    rows = []
    for s in P2_SCENES:
        for tn, t in setups:
            raw = depth_bytes(r.get(s, t + ["codec.name=raw", "codec.placement=post"]))
            wraw = depth_bytes(r.get(s, t + whole))
            row = [os.path.basename(s), tn, f"{raw / 1e6:.2f} MB", pct(wraw, raw)]
            for _, c in codecs:
                b = depth_bytes(r.get(s, t + [f"codec.name={c}", "codec.placement=post"]))
                row.append(f"{pct(b, raw)} ({pct(b, wraw)})")
            rows.append(row)
    print("Each codec: bytes relative to RAW per line (our default organisation), and in parentheses")
    print("relative to RAW in the same whole-tile post-cache organisation.\n")
    print(table(["scene", "tiles", "RAW bytes (per line)", "RAW, whole tiles"] + [n for n, _ in codecs], rows))
    print()


P3_SCENES = ["scenes/chess_motion.json", "scenes/spheres_motion.json", "scenes/camera_motion.json",
             "scenes/skinned_motion.json", "scenes/chess_defocus.json", "scenes/chess_motion_defocus.json"]


def paper3(r):
    print("### Paper III: GPE against RAW (one-line 4x4x1 tiles), DO and AHAM11, pre-cache\n")
    base = ["scene.spp=4", "raster.tile_width=4", "raster.tile_height=4", "raster.tile_samples=1",
            "codec.name=raw"]
    setups = [("4 spp, 16x16x1", ["scene.spp=4", "raster.tile_width=16", "raster.tile_height=16",
                                   "raster.tile_samples=1"]),
              ("16 spp, 8x8x4", ["scene.spp=16", "raster.tile_width=8", "raster.tile_height=8",
                                  "raster.tile_samples=4"])]
    # GPE with the default local descriptors (one per 8x8 block a triangle writes,
    # with its expansion point) and with Paper III's screen form (one per tile).
    codecs = [("GPE", ["codec.name=gpe", "codec.placement=pre"]),
              ("GPE, screen form", ["codec.name=gpe", "codec.placement=pre", "raster.descriptor_origin=screen"]),
              ("DO", ["codec.name=depth_offset", "codec.placement=pre"]),
              ("AHAM11+DO", ["codec.name=aham11_do", "codec.placement=post"])]
    for s in P3_SCENES:  # queue every run first, so --jobs runs them side by side
        for tn, t in setups:
            spp = [x for x in t if x.startswith("scene.spp")]
            r.submit(s, spp + [x for x in base if not x.startswith("scene.spp")])
            for _, c in codecs:
                r.submit(s, t + c)
    rows = []
    for s in P3_SCENES:
        for tn, t in setups:
            spp = [x for x in t if x.startswith("scene.spp")]
            rb = spp + [x for x in base if not x.startswith("scene.spp")]
            raw = depth_bytes(r.get(s, rb))
            row = [os.path.basename(s), tn, f"{raw / 1e6:.2f} MB"]
            for _, c in codecs:
                row.append(pct(depth_bytes(r.get(s, t + c)), raw))
            rows.append(row)
    print(table(["scene", "tiles", "RAW 4x4x1 bytes"] + [n for n, _ in codecs], rows))
    print()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default="paper1,paper2,paper3")
    a = ap.parse_args()
    if not os.path.exists(STOCHZ):
        sys.exit("build/stochz not found: run scripts/build.sh first")
    r = Runner(a.jobs)
    for part in a.only.split(","):
        {"paper1": paper1, "paper2": paper2, "paper3": paper3}[part](r)


if __name__ == "__main__":
    main()
