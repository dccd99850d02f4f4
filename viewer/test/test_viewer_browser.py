#!/usr/bin/env python3
"""The viewer in a real browser: headless Debian chromium through
chromium-driver and python3-selenium (scripts/install-deps.sh), never a
downloaded browser. Records the default scene (and the same scene with an 8 kB
depth cache), writes the views, then checks what the page shows against the
event log read independently (record_log.py):

  * every overlay button toggles its overlay, the map changes, and the
    overlay's per-tile values equal the log's aggregates;
  * a click on a tile chosen here shows that tile's whole history: exactly the
    log's events for it, in order, with their times and kinds; the stored
    words after its last write equal depth.bin, after its first write the
    log's samples replayed from the clear value;
  * the slider, clicked at chosen places, shows resident-line counts equal to
    a count computed from the log's cache events, and moves the bandwidth
    cursor;
  * --compare shows both runs and the difference of an overlay, with the
    number of differing tiles computed from both logs;
  * no console errors.

usage: test_viewer_browser.py --stochz BUILD/stochz [--work DIR] [--screenshots DIR]
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from record_log import RecordLog  # noqa: E402

from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.actions.action_builder import ActionBuilder  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
DRIVER = "/usr/bin/chromedriver"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1400,1300"]
RANK = {"hiz": 0, "z": 1, "feedback": 2, "codec": 3, "cache": 4, "bus": 5}
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, flush=True)
    return cond


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()}")
    return p


# ---- what the log says -------------------------------------------------------------------

class Frame:
    def __init__(self, out):
        self.log = RecordLog(os.path.join(out, "record.bin"))
        f = self.log.frame
        t = f["tile"]
        self.W, self.H, self.spp = f["width"], f["height"], f["spp"]
        self.tw, self.th, self.n, self.groups = t["width"], t["height"], t["samples_per_pixel"], t["groups"]
        self.tx, self.ty = t["tiles_x"], t["tiles_y"]
        self.screen, self.tiles, self.tile_bytes = self.tx * self.ty, t["tile_count"], t["bytes"]
        self.members = t["members"]
        self.mm = f["memory_map"]
        self.line_bytes = [c["line_bytes"] for c in f["caches"]]
        self.clear = f["clear_word"]
        self.frame_end = f["frame_end"]
        self.enums = self.log.enums
        with open(os.path.join(out, "depth.bin"), "rb") as fh:
            import array
            self.depth = array.array("I")
            self.depth.frombytes(fh.read())

    def tile_range(self, addr, nbytes):
        mm = self.mm
        if addr >= mm["tile_table_base"]:
            base, per = mm["tile_table_base"], mm["header_bytes"]
        elif addr >= mm["hiz_base"]:
            base, per = mm["hiz_base"], mm["hiz_bytes_per_tile"]
        else:
            base, per = mm["depth_base"], self.tile_bytes
        a, b = (addr - base) // per, (addr + nbytes - 1 - base) // per
        if a >= self.tiles:
            return None
        return a, min(b, self.tiles - 1)

    def touches(self, r, s):
        return r is not None and any(t % self.screen == s for t in range(r[0], r[1] + 1))

    def history(self, s):
        """(key, time, label) of every event of screen tile s, in the viewer's documented order."""
        L, E, ev = self.log, self.enums, []
        T = L.tables["tile"]
        for i, tile in enumerate(T["tile"]):
            if tile % self.screen != s:
                continue
            ev.append((T["hiz_start"][i], RANK["hiz"], i, f"tile:{i}:hiz", "HiZ " + E["tile.decision"][T["decision"][i]]))
            if T["z_issue"][i] != 2**64 - 1:
                ev.append((T["z_issue"][i], RANK["z"], i, f"tile:{i}:z", "depth test"))
        F = L.tables["feedback"]
        for i, tile in enumerate(F["tile"]):
            if tile % self.screen == s:
                ev.append((F["time"][i], RANK["feedback"], i, f"feedback:{i}", "feedback " + E["feedback.kind"][F["kind"][i]].replace("_", " ")))
        K = L.tables["codec"]
        for i, tile in enumerate(K["tile"]):
            if tile % self.screen == s:
                ev.append((K["time"][i], RANK["codec"], i, f"codec:{i}", None))
        C = L.tables["cache"]
        for i in range(len(C["cache"])):
            c = C["cache"][i]
            if self.touches(self.tile_range(C["addr64"][i] * 64, self.line_bytes[c]), s):
                kind = E["cache.kind"][C["kind"][i] & 0x3f]
                ev.append((C["time"][i], RANK["cache"], i, f"cache:{i}",
                           E["cache.cache"][c].replace("_", " ") + " cache " + kind.replace("_", " ")))
        B = L.tables["bus"]
        for i in range(len(B["addr"])):
            if self.touches(self.tile_range(B["addr"][i], B["bytes"][i]), s):
                ev.append((B["arrival"][i], RANK["bus"], i, f"bus:{i}",
                           "bus " + E["bus.stream"][B["stream"][i]].replace("_", " ") + (" write" if B["write"][i] else " read")))
        ev.sort(key=lambda e: (e[0], e[1], e[2]))
        return [(k, t, lab) for t, _, _, k, lab in ev]

    def resident(self, T):
        """Distinct resident lines per cache at T: filled (enter at the fill's
        completion, an allocation's time) and not yet evicted or dropped."""
        if not hasattr(self, "_intervals"):
            self._intervals = self.intervals()
        lines = [set(), set(), set()]
        for c, line, e, l in self._intervals:
            if e <= T < l:
                lines[c].add(line)
        return [len(x) for x in lines]

    def intervals(self):
        C = self.log.tables["cache"]
        open_, ivs = [{}, {}, {}], []
        for i in range(len(C["cache"])):
            c, k, line = C["cache"][i], C["kind"][i] & 0x3f, C["addr64"][i]
            name = self.enums["cache.kind"][k]
            if name in ("fill", "alloc", "evict", "drop") and line in open_[c]:
                ivs.append((c, line, open_[c].pop(line), C["time"][i]))
            if name in ("fill", "alloc"):
                open_[c][line] = C["done"][i]
        for c in range(3):
            ivs.extend((c, line, e, float("inf")) for line, e in open_[c].items())
        return ivs

    def replay(self, tile, upto_row):
        T, S = self.log.tables["tile"], self.log.tables["samples"]
        words = [self.clear] * (self.tw * self.th * self.n)
        for i, t in enumerate(T["tile"]):
            if t != tile or i > upto_row:
                continue
            b, n = T["samples_begin"][i], T["samples_count"][i]
            for k in range(b, b + n):
                words[S["index"][k]] = S["word"][k]
        return words

    def final_words(self, tile):
        s, g = tile % self.screen, tile // self.screen
        tx, ty = s % self.tx, s // self.tx
        out = []
        for ly in range(self.th):
            for lx in range(self.tw):
                px, py = tx * self.tw + lx, ty * self.th + ly
                for j in range(self.n):
                    if px < self.W and py < self.H:
                        out.append(self.depth[(py * self.W + px) * self.spp + self.members[g * self.n + j]])
                    else:
                        out.append(None)  # outside the frame: never written, not in depth.bin
        return out

    def overlays(self):
        """The per-screen-tile figures the overlays show, from the log alone."""
        L, S = self.log, self.screen
        T = L.tables["tile"]
        o = {k: [0.0] * S for k in ("culls", "tested", "accesses", "bytes")}
        last = [None] * S
        for i, tile in enumerate(T["tile"]):
            s = tile % S
            o["accesses"][s] += 1
            o["culls"][s] += T["decision"][i] == self.enums["tile.decision"].index("cull")
            o["tested"][s] += T["tested"][i]
            if T["written"][i] and T["z_done"][i] != 2**64 - 1:
                v = T["z_done"][i] * 1e-6
                last[s] = v if last[s] is None else max(last[s], v)
        o["last_write"] = last
        B = L.tables["bus"]
        for i in range(len(B["addr"])):
            if B["stream"][i] == 0:
                r = self.tile_range(B["addr"][i], B["bytes"][i])
                if r:
                    for t in range(r[0], r[1] + 1):
                        o["bytes"][t % S] += B["bytes"][i]
        Fi = L.tables["final"]
        stored, mode = [None] * S, [None] * S
        for t in range(self.tiles):
            s = t % S
            if Fi["mode"][t] != 255:
                stored[s] = (stored[s] or 0.0) + Fi["stored_bytes"][t] / (self.tile_bytes * self.groups)
                if t < S:
                    mode[s] = Fi["mode"][t]
        o["stored"], o["mode"] = stored, mode
        return o


# ---- the browser -----------------------------------------------------------------------------

def browser():
    o = webdriver.ChromeOptions()
    o.binary_location = CHROMIUM
    for a in FLAGS + ["--user-data-dir=" + tempfile.mkdtemp(prefix="stochz-chromium-")]:
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(DRIVER), options=o)


def wait(d, js, what, timeout=30):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = d.execute_script(js)
        if v:
            return v
        time.sleep(0.03)
    sys.exit("timed out waiting for " + what + "; page status: " + d.execute_script("return document.getElementById('status').textContent"))


def open_view(d, out):
    d.get("file://" + os.path.abspath(os.path.join(out, "view", "index.html")))
    wait(d, "return window.stochzViewer && (window.stochzViewer.ready || window.stochzViewer.error)", "the viewer")
    err = d.execute_script("return window.stochzViewer.error")
    check(not err, f"the viewer reports no error ({err})")


def click_at(d, x, y):
    ab = ActionBuilder(d)
    ab.pointer_action.move_to_location(int(round(x)), int(round(y)))
    ab.pointer_action.click()
    ab.perform()


def console_errors(d):
    return [e for e in d.get_log("browser") if e["level"] == "SEVERE"]


def map_hash(d, canvas_id):
    """A checksum of the map's pixels (to see that a toggle changed them)."""
    return d.execute_script(f"""const c = document.getElementById('{canvas_id}');
        const p = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let h = 0; for (let i = 0; i < p.length; i += 4) h = (h * 31 + p[i] + 7 * p[i + 1] + 13 * p[i + 2]) >>> 0;
        return h;""")


def test_single(d, fr, out, shots):
    t0 = time.time()
    open_view(d, out)
    print(f"  opened in {time.time() - t0:.2f} s", flush=True)
    # Overlays: each button selects its overlay and changes the map; the values are the log's.
    want = fr.overlays()
    ids = d.execute_script("return [...document.querySelectorAll('#overlays button')].map(b => b.dataset.overlay)")
    check(set(ids) >= {"none", "stored", "mode", "culls", "coarse_error", "tested", "last_write", "accesses", "bytes"},
          f"every overlay has a button ({ids})")
    seen = {}
    for oid in ids:
        d.find_element("id", "overlay-" + oid).click()
        on = d.execute_script("return [...document.querySelectorAll('#overlays button.on')].map(b => b.dataset.overlay)")
        check(on == [oid], f"overlay {oid}: its button alone is on ({on})")
        seen[oid] = map_hash(d, "map-a")
        if oid in want:
            got = d.execute_script(f"return Array.from(window.stochzViewer.state.runs[0].a['{oid}'], v => v === v ? v : null)")
            w = want[oid]
            bad = [s for s in range(fr.screen) if (w[s] is None) != (got[s] is None) or
                   (w[s] is not None and abs(got[s] - w[s]) > 1e-6 * max(1.0, abs(w[s])))]
            check(not bad, f"overlay {oid}: the viewer's value of every tile is the log's ({len(bad)} differ, e.g. {bad[:3]})")
    check(len(set(seen.values())) >= len(seen) - 2, f"toggling overlays changes the map ({len(set(seen.values()))} distinct of {len(seen)})")
    d.find_element("id", "overlay-tested").click()
    print(f"  overlays checked at {time.time() - t0:.2f} s", flush=True)

    # The slider: clicked at chosen places on its track; the counts are the log's.
    slider = d.find_element("id", "time")
    rect = d.execute_script("const r = arguments[0].getBoundingClientRect(); return [r.left, r.top, r.width, r.height];", slider)
    for frac in (0.37, 0.81, 0.5):
        click_at(d, rect[0] + rect[2] * frac, rect[1] + rect[3] / 2)
        T = int(float(slider.get_attribute("value")))
        check(0 < T < fr.frame_end, f"a click at {frac:.0%} of the slider moves the time ({T} ps)")
        wait(d, f"return document.getElementById('resident').dataset.time === '{T}'", "the resident lines at %d ps" % T)
        got = [int(d.find_element("id", f"resident-a-{c}").get_attribute("data-count")) for c in ("depth", "hiz", "tile_table")]
        want_c = fr.resident(T)
        check(got == want_c, f"resident lines at {T} ps: the page shows {got}, the log gives {want_c}")
        check(d.find_element("id", "bandwidth").get_attribute("data-cursor") == str(T), "the bandwidth cursor follows the slider")
    print(f"  slider checked at {time.time() - t0:.2f} s", flush=True)
    if shots:
        d.save_screenshot(os.path.join(shots, "viewer_overview.png"))

    # A tile chosen here: the one with the most accesses among those HiZ culled at least once (else the most accessed).
    T_ = fr.log.tables["tile"]
    acc, culled = {}, set()
    for i, tile in enumerate(T_["tile"]):
        s = tile % fr.screen
        acc[s] = acc.get(s, 0) + 1
        if T_["decision"][i] == fr.enums["tile.decision"].index("cull"):
            culled.add(s)
    pool = culled or set(acc)
    s = max(pool, key=lambda k: (acc[k], -k))
    tx, ty = s % fr.tx, s // fr.tx
    x, y = d.execute_script(f"return window.stochzViewer.tileCenter('map-a', {tx}, {ty})")
    click_at(d, x, y)
    wait(d, f"return document.getElementById('histories').dataset.tile === '{tx},{ty}'", "the history of the clicked tile")
    rows = d.execute_script("return [...document.querySelectorAll('#history-a tbody tr')].map(tr => [tr.dataset.key, tr.dataset.t, tr.cells[1].textContent])")
    want_h = fr.history(s)
    check(len(rows) == len(want_h), f"tile ({tx},{ty}): the page lists {len(rows)} events, the log has {len(want_h)}")
    for k, (r, w) in enumerate(zip(rows, want_h)):
        ok = r[0] == w[0] and int(float(r[1])) == w[1] and (w[2] is None or r[2].startswith(w[2]))
        if not check(ok, f"history row {k}: page {r}, log {w}"):
            break
    kinds = {w[0].split(":")[0] + (":" + w[0].split(":")[2] if w[0].startswith("tile") else "") for w in want_h}
    print(f"tile ({tx},{ty}): {len(want_h)} events of kinds {sorted(kinds)}", flush=True)

    # Its stored words after its last write (shown first) equal depth.bin; after its first write, the log's replay.
    def shown():
        box = d.find_element("id", "samples-box")
        text = d.find_element("id", "samples-text").text
        words = [int(w, 16) for line in text.splitlines() if line.startswith("ly") for w in re.findall(r"[0-9a-f]{8}", line.split(":", 1)[1])]
        return int(box.get_attribute("data-tile")), int(box.get_attribute("data-row")), words
    tile, row, words = shown()
    final = fr.final_words(tile)
    check(len(words) == len(final) and all(f is None or w == f for w, f in zip(words, final)),
          f"tile {tile}: the words shown after its last write (access #{row}) are depth.bin's")
    if shots:
        d.execute_script("document.getElementById('tile-panel').scrollIntoView()")
        d.save_screenshot(os.path.join(shots, "viewer_tile_history.png"))
    zrows = d.execute_script("return [...document.querySelectorAll('#history-a tbody tr.tile-z')].map(tr => tr.dataset.key)")
    writes = [k for k in zrows if T_["samples_count"][int(k.split(':')[1])] > 0]
    if check(writes, "the chosen tile has writes"):
        first = writes[0]
        d.execute_script(f"document.querySelector('#history-a tr[data-key=\"{first}\"]').scrollIntoView({{block: 'center'}})")
        d.find_element("css selector", f"#history-a tr[data-key='{first}']").click()
        tile, row, words = shown()
        check(row == int(first.split(":")[1]) and words == fr.replay(tile, row),
              f"tile {tile}: the words shown after access #{row} are the log's samples replayed from clear")
    errs = console_errors(d)
    check(not errs, f"no console errors ({errs})")


def test_compare(d, fa, fb, out, shots):
    open_view(d, out)
    d.find_element("id", "overlay-bytes").click()
    check(len(d.find_elements("id", "map-b")) == 1 and len(d.find_elements("id", "map-diff")) == 1, "--compare shows both runs and their difference")
    a, b = fa.overlays()["bytes"], fb.overlays()["bytes"]
    differ = sum(1 for s in range(fa.screen) if a[s] != b[s])
    got = d.execute_script("return window.stochzViewer.state.diffTiles")
    check(got == differ, f"A − B of depth bytes moved: {got} tiles differ on the page, {differ} by the logs")
    check(f"{differ} tiles differ" in d.find_element("id", "legend").text, "the legend says how many tiles differ")
    slider = d.find_element("id", "time")
    rect = d.execute_script("const r = arguments[0].getBoundingClientRect(); return [r.left, r.top, r.width, r.height];", slider)
    click_at(d, rect[0] + rect[2] * 0.45, rect[1] + rect[3] / 2)
    T = int(float(slider.get_attribute("value")))
    wait(d, f"return document.getElementById('resident').dataset.time === '{T}'", "the resident lines of both runs")
    for run, fr in (("a", fa), ("b", fb)):
        got = [int(d.find_element("id", f"resident-{run}-{c}").get_attribute("data-count")) for c in ("depth", "hiz", "tile_table")]
        check(got == fr.resident(T), f"compare, run {run}: resident lines at {T} ps {got} = the log's {fr.resident(T)}")
    if shots:
        d.save_screenshot(os.path.join(shots, "viewer_compare.png"))
    errs = console_errors(d)
    check(not errs, f"no console errors in the compare view ({errs})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stochz", required=True)
    ap.add_argument("--work")
    ap.add_argument("--screenshots")
    a = ap.parse_args()
    for p in (CHROMIUM, DRIVER):
        if not os.path.exists(p):
            sys.exit(f"{p} is missing: run scripts/install-deps.sh (Debian chromium, chromium-driver, python3-selenium)")
    work = a.work or tempfile.mkdtemp(prefix="stochz-viewer-test-")
    os.makedirs(work, exist_ok=True)
    t0 = time.time()
    A, B = os.path.join(work, "default"), os.path.join(work, "depth8k")
    run([a.stochz, "run", "--record", "--quiet", "--out", A])
    run([a.stochz, "run", "--record", "--quiet", "--out", B, "--set", "cache.depth.size_kb=8"])
    run([a.stochz, "view", A, "--quiet"])
    C = os.path.join(work, "compare")
    shutil.rmtree(C, ignore_errors=True)
    shutil.copytree(A, C, ignore=shutil.ignore_patterns("view"))
    run([a.stochz, "view", C, "--compare", B, "--quiet"])
    fa, fb = Frame(A), Frame(B)
    if a.screenshots:
        os.makedirs(a.screenshots, exist_ok=True)
    t1 = time.time()
    d = browser()
    try:
        t2 = time.time()
        test_single(d, fa, A, a.screenshots)
        test_compare(d, fa, fb, C, a.screenshots)
    finally:
        d.quit()
    print(f"runs and views {t1 - t0:.1f} s, browser start {t2 - t1:.1f} s, browser checks {time.time() - t2:.1f} s", flush=True)
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)
    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all viewer checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
