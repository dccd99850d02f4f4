#!/usr/bin/env python3
"""How fast the viewer is on a recorded run, in headless Debian chromium (the
figures of docs/PERFORMANCE.md, "Viewer"; not part of the test suite):
open (navigation to ready), each overlay toggle, slider moves (residency
segment loaded and drawn), tile clicks (history block loaded and the table
built) and a zoom.

usage: time_viewer.py OUTDIR [--repeat N]     (OUTDIR/view/index.html from `stochz view OUTDIR`)
"""
import argparse
import os
import random
import statistics
import sys
import time

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_viewer_browser import browser, click_at, console_errors  # noqa: E402


def wait(d, js, timeout=60):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if d.execute_script(js):
            return time.time() - t0
        time.sleep(0.005)
    raise SystemExit("timed out: " + js)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    url = "file://" + os.path.abspath(os.path.join(a.out, "view", "index.html"))
    opens, in_page = [], []
    d = browser()
    try:
        for _ in range(a.repeat):
            d.get("about:blank")
            t0 = time.time()
            d.get(url)
            wait(d, "return window.stochzViewer && window.stochzViewer.ready")
            opens.append(time.time() - t0)
            in_page.append(d.execute_script("return window.stochzViewer.readyMs") / 1000)
        print(f"open (navigation to ready): {' '.join(f'{x:.2f}' for x in opens)} s; in the page: {' '.join(f'{x:.2f}' for x in in_page)} s")
        tog = []
        for oid in d.execute_script("return [...document.querySelectorAll('#overlays button')].map(b => b.dataset.overlay)"):
            t0 = time.time()
            d.execute_script(f"document.getElementById('overlay-{oid}').click()")
            d.execute_script("return 0")
            tog.append(time.time() - t0)
        print(f"overlay toggle: median {statistics.median(tog) * 1000:.0f} ms, max {max(tog) * 1000:.0f} ms")
        fe = d.execute_script("return window.stochzViewer.state.runs[0].frameEnd")
        rnd = random.Random(1)
        moves = []
        for _ in range(8):
            T = rnd.randrange(1, fe)
            t0 = time.time()
            d.execute_script(f"window.stochzViewer.setTime({T})")
            wait(d, f"return document.getElementById('resident').dataset.time === '{T}'")
            moves.append(time.time() - t0)
        print(f"slider move (new segment each): median {statistics.median(moves) * 1000:.0f} ms, max {max(moves) * 1000:.0f} ms")
        tx, ty = d.execute_script("const r = window.stochzViewer.state.runs[0]; return [r.tx, r.ty]")
        clicks, events, shown = [], [], []
        for _ in range(6):
            x, y = rnd.randrange(tx), rnd.randrange(ty // 3, ty)
            px, py = d.execute_script(f"return window.stochzViewer.tileCenter('map-a', {x}, {y})")
            t0 = time.time()
            click_at(d, px, py)
            wait(d, f"return document.getElementById('histories').dataset.tile === '{x},{y}'")
            clicks.append(time.time() - t0)
            events.append(d.execute_script("return document.querySelectorAll('#history-a tbody tr').length"))
            wait(d, "return window.stochzViewer.lastSelect && window.stochzViewer.lastSelect.shownMs")
            shown.append(d.execute_script("return window.stochzViewer.lastSelect.shownMs") / 1000)
            if os.environ.get("VERBOSE"): print("   ", d.execute_script("return window.stochzViewer.lastSelect"), events[-1])
        print(f"tile click to history: median {statistics.median(clicks) * 1000:.0f} ms, max {max(clicks) * 1000:.0f} ms "
              f"through the driver; in the page (block loaded, table built and drawn) median {statistics.median(shown) * 1000:.0f} ms, "
              f"max {max(shown) * 1000:.0f} ms ({min(events)}-{max(events)} events a tile)")
        t0 = time.time()
        d.execute_script("const c = document.getElementById('map-a'); for (let i = 0; i < 10; i++) "
                         "c.dispatchEvent(new WheelEvent('wheel', {deltaY: -100, clientX: 300, clientY: 300}));")
        print(f"10 zoom steps: {(time.time() - t0) * 1000:.0f} ms")
        errs = console_errors(d)
        print("console errors:", errs or "none")
    finally:
        d.quit()


if __name__ == "__main__":
    main()
