// stochz view: the frame of a recorded run (stochz run --record) in the
// browser, from disk, with no server, no network and no library: plain JS and
// canvas (docs/VIEWER.md). Data files are scripts that call stochzData() with
// base64 columns (a page opened from file:// may load scripts, not fetch
// files); the summary loads at once, residency segments and tile-history
// blocks when first needed. Nothing here makes a DOM node per tile.
'use strict';
(function () {
  const RUNS = window.STOCHZ_RUNS || [];
  const TYPES = { u8: Uint8Array, u16: Uint16Array, u32: Uint32Array, f32: Float32Array, f64: Float64Array };
  const CACHES = ['depth', 'hiz', 'tile_table'];
  const CACHE_RGB = [[0, 220, 255], [255, 70, 255], [255, 225, 0]];
  const STREAM_CSS = ['#00dcff', '#ff46ff', '#ffe100'];
  // Same ramp and mode colours as the PNGs of stochz run --images (tlm/outputs.cpp).
  const RAMP = [[0.05, 0.03, 0.25], [0.35, 0.1, 0.55], [0.8, 0.25, 0.35], [0.98, 0.6, 0.1], [1.0, 0.95, 0.4]];
  const MODE_RGB = [[220, 40, 40], [40, 90, 220], [40, 170, 220], [60, 200, 120], [150, 220, 60], [240, 210, 50],
    [240, 140, 40], [180, 90, 220], [230, 100, 180], [120, 120, 255], [0, 140, 120], [170, 130, 60],
    [200, 200, 200], [90, 60, 160], [255, 180, 200], [100, 255, 220]];
  const OVERLAYS = [
    { id: 'none', label: 'depth only' },
    { id: 'stored', label: 'stored bytes', unit: 'of RAW', scale: 'fixed', lo: 0, hi: 1 },
    { id: 'mode', label: 'codec mode', scale: 'categorical' },
    { id: 'culls', label: 'HiZ culls', unit: 'culled accesses', scale: 'log' },
    { id: 'coarse_error', label: 'coarse-bound error', unit: 'd (final coarse zmax − exact zmax)', scale: 'log10' },
    { id: 'tested', label: 'samples tested', unit: 'samples', scale: 'log' },
    { id: 'last_write', label: 'last write time', unit: 'µs', scale: 'linear' },
    { id: 'accesses', label: 'tile accesses', unit: 'accesses', scale: 'linear' },
    { id: 'bytes', label: 'depth bytes moved', unit: 'bytes on the bus', scale: 'log' },
  ];
  const RANK = { hiz: 0, z: 1, feedback: 2, codec: 3, cache: 4, bus: 5 };

  const $ = (id) => document.getElementById(id);
  const state = { runs: [], overlay: 'tested', time: 0, show: [true, true, true], tile: null, zoom: 1, cx: 0, cy: 0,
    panels: [], sel: null, resToken: 0, selToken: 0, selKey: null };
  const api = { ready: false, state };
  window.stochzViewer = api;

  // ---- loading -------------------------------------------------------------------------
  const pending = {};
  const loaded = {};
  window.stochzData = function (run, name, meta, arrays, b64) {
    const p = pending[run + '/' + name];
    if (!p) return;
    delete pending[run + '/' + name];
    p.resolve({ meta, a: decode(arrays, b64) });
  };
  function decode(specs, b64) {
    const bin = atob(b64);
    const buf = new ArrayBuffer(bin.length + 8);
    const u8 = new Uint8Array(buf);
    for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
    const out = {};
    for (const s of specs) out[s.name] = new TYPES[s.type](buf, s.offset, s.count);
    return out;
  }
  function load(run, name) {
    const key = run.id + '/' + name;
    if (!loaded[key]) {
      loaded[key] = new Promise((resolve, reject) => {
        pending[key] = { resolve, reject };
        const s = document.createElement('script');
        s.src = run.dir + '/' + name + '.js';
        s.onload = () => {
          s.remove();
          if (pending[key]) { delete pending[key]; reject(new Error(s.src + ' did not deliver its data')); }
        };
        s.onerror = () => { s.remove(); delete pending[key]; reject(new Error('cannot load ' + s.src)); };
        document.head.appendChild(s);
      });
    }
    return loaded[key];
  }

  // ---- small helpers ------------------------------------------------------------------------
  const f32 = new Float32Array(1), u32 = new Uint32Array(f32.buffer);
  function decodeWord(fmt, w) {
    switch (fmt) {
      case 'unorm16': return (w & 0xffff) / 65535;
      case 'unorm24': return (w & 0xffffff) / 16777215;
      case 'unorm32': return (w >>> 0) / 4294967295;
      case 'float32': u32[0] = w; return f32[0];
      default: u32[0] = w; return 1 - f32[0];  // float32_complementary
    }
  }
  const keyToD = (fmt, k) => decodeWord(fmt, fmt === 'float32_complementary' ? (~k) >>> 0 : k >>> 0);
  const ns = (ps) => (ps / 1000).toFixed(3);
  const hex = (v, n) => (v >>> 0).toString(16).padStart(n || 8, '0');
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
  function ramp(t, out) {
    t = Math.min(1, Math.max(0, t));
    const s = t * 4, i = Math.min(3, Math.floor(s)), f = s - i;
    for (let c = 0; c < 3; c++) out[c] = 255 * (RAMP[i][c] * (1 - f) + RAMP[i + 1][c] * f);
    return out;
  }
  function status(msg, error) {
    const s = $('status');
    s.textContent = msg;
    s.className = error ? 'error' : '';
  }

  // ---- runs -----------------------------------------------------------------------------------
  function makeRun(cfg, sum) {
    const m = sum.meta, f = m.frame, t = f.tile;
    const run = {
      id: cfg.id, dir: cfg.dir, label: m.label, meta: m, a: sum.a, f,
      W: f.width, H: f.height, tw: t.width, th: t.height, n: t.samples_per_pixel, groups: t.groups,
      tx: t.tiles_x, ty: t.tiles_y, screen: t.tiles_x * t.tiles_y, tiles: t.tile_count, spt: t.samples_per_tile,
      tileBytes: t.bytes, mm: f.memory_map, lineBytes: f.caches.map((c) => c.line_bytes), fmt: f.depth_format,
      clear: f.clear_word, frameEnd: f.frame_end, modeNames: f.codec.mode_names, enums: m.enums,
      res: m.residency, img: null, overlayCanvas: document.createElement('canvas'),
      resCanvas: document.createElement('canvas'), resident: null,
    };
    run.overlayCanvas.width = run.tx;
    run.overlayCanvas.height = run.ty;
    // Residency: R x R pixels a tile, one cell per depth line of the tile.
    run.linesPerTile = Math.max(1, Math.floor(run.tileBytes / run.lineBytes[0]));
    run.R = Math.max(2, Math.ceil(Math.sqrt(run.linesPerTile)));
    run.resCanvas.width = run.tx * run.R;
    run.resCanvas.height = run.ty * run.R;
    return run;
  }
  // Tile indices [first, last] whose bytes meet [addr, addr + bytes) (the memory map of docs/RECORD.md).
  function tileRange(run, addr, bytes) {
    const mm = run.mm;
    let base = mm.depth_base, per = run.tileBytes;
    if (addr >= mm.tile_table_base) { base = mm.tile_table_base; per = mm.header_bytes; }
    else if (addr >= mm.hiz_base) { base = mm.hiz_base; per = mm.hiz_bytes_per_tile; }
    const a = Math.floor((addr - base) / per), b = Math.floor((addr + bytes - 1 - base) / per);
    if (a >= run.tiles) return null;
    return [a, Math.min(b, run.tiles - 1)];
  }
  function rangeHasScreenTile(run, r, s) {
    if (!r) return false;
    for (let t = r[0]; t <= r[1]; t++) if (t % run.screen === s) return true;
    return false;
  }

  // ---- overlays -------------------------------------------------------------------------------
  function overlayDef() { return OVERLAYS.find((o) => o.id === state.overlay); }
  function overlayRange(def) {
    if (def.scale === 'fixed') return [def.lo, def.hi];
    let lo = Infinity, hi = -Infinity;
    for (const r of state.runs) {
      const v = r.a[def.id];
      for (let i = 0; i < v.length; i++) if (v[i] === v[i]) { if (v[i] < lo) lo = v[i]; if (v[i] > hi) hi = v[i]; }
    }
    return lo <= hi ? [lo, hi] : [0, 1];
  }
  function overlayT(def, v, lo, hi) {
    switch (def.scale) {
      case 'log': return hi > 0 ? Math.log1p(Math.max(0, v)) / Math.log1p(hi) : 0;
      case 'log10': {
        const a = -6, b = Math.log10(Math.max(hi, 2e-6));
        return (Math.log10(Math.max(v, 1e-6)) - a) / (b - a);
      }
      default: return hi > lo ? (v - lo) / (hi - lo) : 0;
    }
  }
  function paintOverlay(run) {
    const def = overlayDef(), c = run.overlayCanvas, ctx = c.getContext('2d');
    const img = ctx.createImageData(run.tx, run.ty), px = img.data;
    if (def.id !== 'none') {
      const v = run.a[def.id], [lo, hi] = overlayRange(def), rgb = [0, 0, 0];
      for (let s = 0; s < run.screen; s++) {
        const x = v[s];
        if (x !== x) continue;  // NaN: no data (cleared, never written)
        if (def.scale === 'categorical') { const m = MODE_RGB[x & 15]; rgb[0] = m[0]; rgb[1] = m[1]; rgb[2] = m[2]; }
        else if (def.scale === 'log10' && x <= 0) { rgb[0] = rgb[1] = rgb[2] = 0; }
        else ramp(overlayT(def, x, lo, hi), rgb);
        px[s * 4] = rgb[0]; px[s * 4 + 1] = rgb[1]; px[s * 4 + 2] = rgb[2]; px[s * 4 + 3] = 255;
      }
    }
    ctx.putImageData(img, 0, 0);
  }
  // The difference of the overlay between runs A and B, on a diverging scale.
  function paintDiff(canvas) {
    const [A, B] = state.runs, def = overlayDef(), ctx = canvas.getContext('2d');
    const img = ctx.createImageData(A.tx, A.ty), px = img.data;
    let differ = 0;
    if (def.id !== 'none') {
      const a = A.a[def.id], b = B.a[def.id];
      let m = 0;
      for (let s = 0; s < A.screen; s++) { const d = Math.abs(a[s] - b[s]); if (d === d && d > m) m = d; }
      for (let s = 0; s < A.screen; s++) {
        const na = a[s] !== a[s], nb = b[s] !== b[s];
        let r = 0, g = 0, bl = 0, al = 0;
        if (na !== nb) { r = g = bl = 160; al = 255; differ++; }
        else if (!na && a[s] !== b[s]) {
          differ++;
          if (def.scale === 'categorical') { r = 255; g = 150; bl = 0; al = 255; }
          else {
            const t = (a[s] - b[s]) / m;
            if (t > 0) { r = 255; g = 80; bl = 60; } else { r = 60; g = 130; bl = 255; }
            al = 70 + 185 * Math.abs(t);
          }
        }
        px[s * 4] = r; px[s * 4 + 1] = g; px[s * 4 + 2] = bl; px[s * 4 + 3] = al;
      }
      state.diffMax = m;
    }
    state.diffTiles = differ;
    ctx.putImageData(img, 0, 0);
  }

  // ---- resident lines at the slider's time ------------------------------------------------------
  // Segment k holds the intervals open at its start and the enters and
  // leaves inside it; a line is resident at T when enter <= T < leave.
  async function residentAt(run, T) {
    const k = Math.min(run.res.segments - 1, Math.max(0, Math.floor(T / run.res.segment_ps)));
    const d = (await load(run, 'res_' + String(k).padStart(4, '0'))).a;
    const count = new Map();
    for (let i = 0; i < d.snap_line.length; i++) {
      const key = d.snap_line[i] * 4 + d.snap_cache[i];
      count.set(key, (count.get(key) || 0) + 1);
    }
    for (let i = 0; i < d.time.length && d.time[i] <= T; i++) {
      const key = d.line[i] * 4 + d.cache[i];
      count.set(key, (count.get(key) || 0) + (d.enter[i] ? 1 : -1));
    }
    const lines = [[], [], []];
    for (const [key, c] of count) if (c > 0) lines[key % 4].push(Math.floor(key / 4));
    return lines;
  }
  // A tile whose HiZ entry or header line is resident is tinted magenta or
  // yellow; each resident depth line lights its own cell of the tile cyan.
  function paintResidency(run) {
    const R = run.R, w = run.tx * R;
    const ctx = run.resCanvas.getContext('2d'), img = ctx.createImageData(w, run.ty * R), px = img.data;
    if (run.resident) {
      const tint = (c, s) => {
        const x0 = (s % run.tx) * R, y0 = Math.floor(s / run.tx) * R, rgb = CACHE_RGB[c];
        for (let y = y0; y < y0 + R; y++)
          for (let x = x0; x < x0 + R; x++) {
            const p = (y * w + x) * 4;
            px[p] = Math.max(px[p], rgb[0]); px[p + 1] = Math.max(px[p + 1], rgb[1]); px[p + 2] = Math.max(px[p + 2], rgb[2]);
            px[p + 3] = Math.max(px[p + 3], 110);
          }
      };
      for (const c of [2, 1]) {
        if (!state.show[c]) continue;
        for (const l of run.resident[c]) {
          const r = tileRange(run, l * 64, run.lineBytes[c]);
          if (r) for (let t = r[0]; t <= r[1]; t++) tint(c, t % run.screen);
        }
      }
      if (state.show[0]) {
        for (const l of run.resident[0]) {
          const addr = l * 64, r = tileRange(run, addr, run.lineBytes[0]);
          if (!r) continue;
          for (let t = r[0]; t <= r[1]; t++) {
            const s = t % run.screen, k = Math.floor((addr - run.mm.depth_base - t * run.tileBytes) / run.lineBytes[0]);
            if (run.linesPerTile === 1 || k < 0) { tint(0, s); continue; }
            const x = (s % run.tx) * R + (k % R), y = Math.floor(s / run.tx) * R + Math.floor(k / R), p = (y * w + x) * 4;
            px[p] = CACHE_RGB[0][0]; px[p + 1] = CACHE_RGB[0][1]; px[p + 2] = CACHE_RGB[0][2]; px[p + 3] = 255;
          }
        }
      }
    }
    ctx.putImageData(img, 0, 0);
  }
  async function updateResidency() {
    const token = ++state.resToken, T = state.time;
    const results = await Promise.all(state.runs.map((r) => residentAt(r, T)));
    if (token !== state.resToken) return;
    const parts = [];
    state.runs.forEach((r, i) => {
      r.resident = results[i];
      paintResidency(r);
      const tag = state.runs.length > 1 ? r.id.toUpperCase() + ': ' : '';
      parts.push('<span>' + tag + CACHES.map((c, k) => '<span id="resident-' + r.id + '-' + c + '" data-count="' +
        results[i][k].length + '">' + c.replace('_', ' ') + ' ' + results[i][k].length + '</span>').join('') + '</span>');
    });
    const el = $('resident');
    el.innerHTML = parts.join('');
    el.dataset.time = String(T);
    drawMaps();
  }

  // ---- maps -------------------------------------------------------------------------------------
  function buildPanels() {
    const maps = $('maps');
    const specs = state.runs.map((r) => ({ run: r, title: (state.runs.length > 1 ? r.id.toUpperCase() + ': ' : '') + r.label }));
    if (state.runs.length > 1) specs.push({ diff: true, title: 'A − B (overlay difference)' });
    for (const sp of specs) {
      const p = document.createElement('div');
      p.className = 'panel';
      const t = document.createElement('div');
      t.className = 'title';
      t.textContent = sp.title;
      t.title = sp.title;
      const c = document.createElement('canvas');
      c.id = sp.diff ? 'map-diff' : 'map-' + sp.run.id;
      p.appendChild(t);
      p.appendChild(c);
      maps.appendChild(p);
      sp.canvas = c;
      if (sp.diff) { sp.diffCanvas = document.createElement('canvas'); sp.diffCanvas.width = state.runs[0].tx; sp.diffCanvas.height = state.runs[0].ty; }
      hookMouse(c);
      state.panels.push(sp);
    }
    sizePanels();
    window.addEventListener('resize', () => { sizePanels(); drawMaps(); drawBandwidth(); });
  }
  function sizePanels() {
    const r = state.runs[0];
    for (const p of state.panels) {
      // As wide as the panel, but no taller than 60% of the window.
      const w = Math.max(100, Math.min(p.canvas.parentNode.clientWidth || 400, window.innerHeight * 0.6 * r.W / r.H));
      p.canvas.style.width = w + 'px';
      p.canvas.width = Math.round(w * (window.devicePixelRatio || 1));
      p.canvas.height = Math.round(p.canvas.width * r.H / r.W);
      p.canvas.style.height = Math.round(w * r.H / r.W) + 'px';
    }
  }
  function viewScale(canvas) { return canvas.width / state.runs[0].W * state.zoom; }
  function viewOrigin(canvas) {
    const k = viewScale(canvas);
    return [state.cx - canvas.width / (2 * k), state.cy - canvas.height / (2 * k)];
  }
  function drawMaps() {
    for (const p of state.panels) {
      const c = p.canvas, ctx = c.getContext('2d'), run = p.run || state.runs[0];
      const k = viewScale(c), [x0, y0] = viewOrigin(c);
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      ctx.fillStyle = '#000';
      ctx.fillRect(0, 0, c.width, c.height);
      ctx.setTransform(k, 0, 0, k, -x0 * k, -y0 * k);
      ctx.imageSmoothingEnabled = false;
      const gw = run.tx * run.tw, gh = run.ty * run.th;
      if (p.diff) {
        ctx.globalAlpha = 0.35;
        if (run.img) ctx.drawImage(run.img, 0, 0, run.W, run.H);
        ctx.globalAlpha = 1;
        paintDiff(p.diffCanvas);
        ctx.drawImage(p.diffCanvas, 0, 0, gw, gh);
      } else {
        if (run.img) ctx.drawImage(run.img, 0, 0, run.W, run.H);
        if (state.overlay !== 'none') { ctx.globalAlpha = 0.8; ctx.drawImage(run.overlayCanvas, 0, 0, gw, gh); ctx.globalAlpha = 1; }
        if (state.show.some((x) => x)) ctx.drawImage(run.resCanvas, 0, 0, gw, gh);
      }
      if (state.tile) {
        ctx.lineWidth = Math.max(1 / k, 2 / k);
        ctx.strokeStyle = '#fff';
        ctx.strokeRect(state.tile.tx * run.tw, state.tile.ty * run.th, run.tw, run.th);
      }
    }
  }
  function tileAtEvent(canvas, ev) {
    const r = state.runs[0], rect = canvas.getBoundingClientRect();
    const px = (ev.clientX - rect.left) * canvas.width / rect.width, py = (ev.clientY - rect.top) * canvas.height / rect.height;
    const k = viewScale(canvas), [x0, y0] = viewOrigin(canvas);
    const ix = x0 + px / k, iy = y0 + py / k;
    const tx = Math.floor(ix / r.tw), ty = Math.floor(iy / r.th);
    return tx >= 0 && ty >= 0 && tx < r.tx && ty < r.ty ? { tx, ty } : null;
  }
  // The client (CSS pixel) position of a tile's centre on a map: for tests and links.
  api.tileCenter = function (canvasId, tx, ty) {
    const c = $(canvasId), r = state.runs[0], rect = c.getBoundingClientRect();
    const k = viewScale(c), [x0, y0] = viewOrigin(c);
    const px = ((tx + 0.5) * r.tw - x0) * k, py = ((ty + 0.5) * r.th - y0) * k;
    return [rect.left + px * rect.width / c.width, rect.top + py * rect.height / c.height];
  };
  function hookMouse(c) {
    let down = null;
    c.addEventListener('mousedown', (e) => { down = { x: e.clientX, y: e.clientY, cx: state.cx, cy: state.cy, moved: false }; });
    window.addEventListener('mousemove', (e) => {
      if (!down) return;
      const dx = e.clientX - down.x, dy = e.clientY - down.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) down.moved = true;
      if (!down.moved) return;
      const rect = c.getBoundingClientRect(), k = viewScale(c) * rect.width / c.width;
      state.cx = down.cx - dx / k;
      state.cy = down.cy - dy / k;
      drawMaps();
    });
    window.addEventListener('mouseup', (e) => {
      if (down && !down.moved && e.target === c) {
        const t = tileAtEvent(c, e);
        if (t) selectTile(t.tx, t.ty);
      }
      down = null;
    });
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      const rect = c.getBoundingClientRect(), k = viewScale(c);
      const [x0, y0] = viewOrigin(c);
      const ix = x0 + (e.clientX - rect.left) * c.width / rect.width / k, iy = y0 + (e.clientY - rect.top) * c.height / rect.height / k;
      const z = Math.min(64, Math.max(1, state.zoom * Math.pow(1.2, -e.deltaY / 100)));
      const f = state.zoom / z;
      state.cx = ix + (state.cx - ix) * f;
      state.cy = iy + (state.cy - iy) * f;
      state.zoom = z;
      drawMaps();
    }, { passive: false });
    c.addEventListener('dblclick', () => { state.zoom = 1; state.cx = state.runs[0].W / 2; state.cy = state.runs[0].H / 2; drawMaps(); });
  }
  function drawLegend() {
    const def = overlayDef(), el = $('legend');
    if (def.id === 'none') { el.innerHTML = ''; return; }
    let h = '<span>' + esc(def.label) + (def.unit ? ' (' + esc(def.unit) + ')' : '') + ':</span>';
    if (def.scale === 'categorical') {
      const seen = new Set();
      for (const r of state.runs) for (const v of r.a.mode) if (v === v) seen.add(v);
      const names = state.runs[0].modeNames;
      h += [...seen].sort((a, b) => a - b).map((m) => '<span><span class="swatch" style="background:rgb(' + MODE_RGB[m & 15].join(',') +
        ')"></span>' + m + ' ' + esc(names[m] || '') + '</span>').join('') + '<span>no overlay: cleared tile</span>';
    } else {
      const [lo, hi] = overlayRange(def);
      const fmt = (v) => (Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-2) ? v.toExponential(2) : +v.toFixed(3));
      h += '<span>' + (def.scale === 'log10' ? '1e-6' : fmt(def.scale === 'log' ? 0 : lo)) + '</span><canvas id="legend-ramp" width="160" height="10"></canvas><span>' +
        fmt(hi) + (def.scale.startsWith('log') ? ' (log scale)' : '') + '</span>';
      if (def.scale === 'log10') h += '<span>black: bound exact</span>';
    }
    if (state.runs.length > 1 && def.id !== 'none') {
      h += '<span>A − B: ' + (def.scale === 'categorical' ? 'orange: modes differ' : 'red A larger, blue B larger, up to ±' +
        (+(state.diffMax || 0).toPrecision(3))) + '; ' + (state.diffTiles || 0) + ' tiles differ</span>';
    }
    el.innerHTML = h;
    const rc = $('legend-ramp');
    if (rc) {
      const ctx = rc.getContext('2d'), rgb = [0, 0, 0];
      for (let x = 0; x < 160; x++) { ramp(x / 159, rgb); ctx.fillStyle = 'rgb(' + rgb.map(Math.round).join(',') + ')'; ctx.fillRect(x, 0, 1, 10); }
    }
  }
  function setOverlay(id) {
    state.overlay = id;
    for (const b of document.querySelectorAll('#overlays button')) b.classList.toggle('on', b.dataset.overlay === id);
    state.runs.forEach(paintOverlay);
    drawMaps();
    drawLegend();
    if (state.tile) showTileSummary();
  }

  // ---- bandwidth ------------------------------------------------------------------------------
  function timeMax() { return Math.max(1, ...state.runs.map((r) => r.frameEnd)); }
  function drawBandwidth() {
    const c = $('bandwidth'), dpr = window.devicePixelRatio || 1;
    c.width = Math.round((c.clientWidth || 800) * dpr);
    c.height = Math.round(180 * dpr);
    c.style.height = '180px';
    const ctx = c.getContext('2d'), W = c.width, H = c.height, L = 48 * dpr, B = 18 * dpr;
    ctx.fillStyle = '#101216';
    ctx.fillRect(0, 0, W, H);
    const tmax = timeMax();
    let ymax = 0;
    for (const r of state.runs) {
      const bw = r.a.bandwidth, nb = r.meta.bandwidth.bins, bin = r.meta.bandwidth.bin_ps;
      for (let i = 0; i < bw.length; i++) ymax = Math.max(ymax, bw[i] / bin * 1000);
      for (let i = 0; i < nb; i++) ymax = Math.max(ymax, (bw[i] + bw[nb + i] + bw[2 * nb + i]) / bin * 1000);
    }
    ymax = ymax || 1;
    const X = (t) => L + (W - L - 4 * dpr) * t / tmax, Y = (v) => H - B - (H - B - 6 * dpr) * v / ymax;
    ctx.fillStyle = '#889';
    ctx.font = (10 * dpr) + 'px sans-serif';
    ctx.fillText(ymax.toFixed(1) + ' GB/s', 2, 12 * dpr);
    ctx.fillText('0', 2, H - B);
    ctx.fillText((tmax / 1e6).toFixed(2) + ' µs', W - 60 * dpr, H - 4 * dpr);
    ctx.fillText('0', L, H - 4 * dpr);
    ctx.strokeStyle = '#333';
    ctx.strokeRect(L, 6 * dpr, W - L - 4 * dpr, H - B - 6 * dpr);
    state.runs.forEach((r, ri) => {
      const bw = r.a.bandwidth, nb = r.meta.bandwidth.bins, bin = r.meta.bandwidth.bin_ps;
      ctx.setLineDash(ri ? [4 * dpr, 3 * dpr] : []);
      for (let s = -1; s < 3; s++) {
        ctx.strokeStyle = s < 0 ? '#ddd' : STREAM_CSS[s];
        ctx.lineWidth = (s < 0 ? 1 : 1.3) * dpr;
        ctx.beginPath();
        for (let i = 0; i < nb; i++) {
          const v = (s < 0 ? bw[i] + bw[nb + i] + bw[2 * nb + i] : bw[s * nb + i]) / bin * 1000;
          const x = X((i + 0.5) * bin);
          if (i) ctx.lineTo(x, Y(v)); else ctx.moveTo(x, Y(v));
        }
        ctx.stroke();
      }
    });
    ctx.setLineDash([]);
    const labels = ['total', 'depth', 'HiZ', 'tile table'];
    let lx = L + 8 * dpr;
    labels.forEach((l, i) => {
      ctx.fillStyle = i ? STREAM_CSS[i - 1] : '#ddd';
      ctx.fillText(l, lx, 18 * dpr);
      lx += ctx.measureText(l).width + 12 * dpr;
    });
    if (state.runs.length > 1) ctx.fillText('solid A, dashed B', lx, 18 * dpr);
    ctx.strokeStyle = '#fff';
    ctx.lineWidth = dpr;
    ctx.beginPath();
    ctx.moveTo(X(state.time), 6 * dpr);
    ctx.lineTo(X(state.time), H - B);
    ctx.stroke();
    c.dataset.cursor = String(state.time);
    c.onclick = (e) => {
      const rect = c.getBoundingClientRect(), x = (e.clientX - rect.left) * dpr;
      setTime(Math.round(Math.min(tmax, Math.max(0, (x - L) / (W - L - 4 * dpr) * tmax))));
    };
  }

  // ---- time -----------------------------------------------------------------------------------
  function setTime(T) {
    state.time = T;
    const s = $('time');
    if (+s.value !== T) s.value = String(T);
    $('time-label').textContent = ns(T) + ' ns';
    drawBandwidth();
    return updateResidency();
  }
  api.setTime = setTime;

  // ---- a tile's history -----------------------------------------------------------------------
  function modeText(run, m, lines) {
    if (m === 255) return 'clear';
    return m + ' ' + (run.modeNames[m] || '') + ' (' + lines + ' lines)';
  }
  function historyOf(run, h, s) {
    const a = h.a, ev = [], E = run.enums, d = (k) => keyToD(run.fmt, k).toFixed(6);
    for (let i = 0; i < a['tile.row'].length; i++) {
      const tile = a['tile.tile'][i];
      if (tile % run.screen !== s) continue;
      const row = a['tile.row'][i], g = Math.floor(tile / run.screen), dec = E['tile.decision'][a['tile.decision'][i]];
      ev.push({ t: a['tile.hiz_start'][i], rank: RANK.hiz, row, key: 'tile:' + row + ':hiz', cls: 'tile-hiz',
        label: 'HiZ ' + dec,
        det: 'access #' + row + (run.groups > 1 ? ' group ' + g : '') + ', triangle ' + a['tile.triangle'][i] + ' (draw ' +
          a['tile.draw'][i] + '), ' + a['tile.covered'][i] + ' samples covered, triangle [' + d(a['tile.tri_zmin'][i]) + ', ' +
          d(a['tile.tri_zmax'][i]) + '], coarse [' + d(a['tile.coarse_before_min'][i]) + ', ' + d(a['tile.coarse_before_max'][i]) +
          '] → [' + d(a['tile.coarse_after_min'][i]) + ', ' + d(a['tile.coarse_after_max'][i]) + '], done ' + ns(a['tile.hiz_done'][i]) + ' ns' });
      if (a['tile.z_issue'][i] >= 0) {
        const fl = a['tile.flags'][i], flags = [];
        for (const [n, bit] of Object.entries(E['tile.flags'])) if (n !== 'reached_depth_unit' && (fl & bit)) flags.push(n.replace(/_/g, ' '));
        ev.push({ t: a['tile.z_issue'][i], rank: RANK.z, row, key: 'tile:' + row + ':z', cls: 'tile-z', index: i, tile,
          label: 'depth test', det: 'access #' + row + ': tested ' + a['tile.tested'][i] + ', passed ' + a['tile.passed'][i] + ', written ' +
            a['tile.written'][i] + ' (' + a['tile.samples_count'][i] + ' words changed), mode ' +
            modeText(run, a['tile.mode_before'][i], a['tile.lines_before'][i]) + ' → ' + modeText(run, a['tile.mode_after'][i], a['tile.lines_after'][i]) +
            ', ' + a['tile.stored_bytes'][i] + ' B stored, done ' + ns(a['tile.z_done'][i]) + ' ns' + (flags.length ? ', ' + flags.join(', ') : '') });
      }
    }
    for (let i = 0; i < a['feedback.row'].length; i++) {
      if (a['feedback.tile'][i] % run.screen !== s) continue;
      const row = a['feedback.row'][i], k = E['feedback.kind'][a['feedback.kind'][i]];
      const co = ', coarse [' + d(a['feedback.coarse_before_min'][i]) + ', ' + d(a['feedback.coarse_before_max'][i]) + '] → [' +
        d(a['feedback.coarse_after_min'][i]) + ', ' + d(a['feedback.coarse_after_max'][i]) + ']';
      ev.push({ t: a['feedback.time'][i], rank: RANK.feedback, row, key: 'feedback:' + row, cls: 'feedback', label: 'feedback ' + k.replace('_', ' '),
        det: 'triangle ' + a['feedback.triangle'][i] + (k === 'sent' ? ', zmax ' + d(a['feedback.zmax'][i]) + ', arrives ' + ns(a['feedback.arrives'][i]) + ' ns' :
          k === 'tzslice_exact' ? co : ', zmax ' + d(a['feedback.zmax'][i]) + co) });
    }
    for (let i = 0; i < a['codec.row'].length; i++) {
      if (a['codec.tile'][i] % run.screen !== s) continue;
      const row = a['codec.row'][i];
      ev.push({ t: a['codec.time'][i], rank: RANK.codec, row, key: 'codec:' + row, cls: 'codec',
        label: 'codec ' + E['codec.kind'][a['codec.kind'][i]].replace(/_/g, ' ') + (a['codec.ok'][i] ? '' : ' (failed)'),
        det: 'mode ' + modeText(run, a['codec.mode_before'][i], a['codec.lines_before'][i]) + ' → ' +
          modeText(run, a['codec.mode_after'][i], a['codec.lines_after'][i]) + ', done ' + ns(a['codec.done'][i]) + ' ns' });
    }
    const kb = E['cache.kind_bits'];
    for (let i = 0; i < a['cache.row'].length; i++) {
      const c = a['cache.cache'][i], addr = a['cache.addr64'][i] * 64;
      if (!rangeHasScreenTile(run, tileRange(run, addr, run.lineBytes[c]), s)) continue;
      const row = a['cache.row'][i], k = a['cache.kind'][i], acc = a['cache.access'][i];
      ev.push({ t: a['cache.time'][i], rank: RANK.cache, row, key: 'cache:' + row, cls: 'cache cache-' + E['cache.cache'][c],
        label: E['cache.cache'][c].replace('_', ' ') + ' cache ' + E['cache.kind'][k & kb.kind_mask].replace(/_/g, ' '),
        det: 'line 0x' + addr.toString(16) + ', done ' + ns(a['cache.done'][i]) + ' ns' + (k & kb.write_access ? ', write access' : '') +
          (k & kb.dirty ? ', dirty' : '') + (acc !== E.none32 ? ', during access #' + acc : ', frame end') });
    }
    for (let i = 0; i < a['bus.row'].length; i++) {
      const addr = a['bus.addr'][i];
      if (!rangeHasScreenTile(run, tileRange(run, addr, a['bus.bytes'][i]), s)) continue;
      const row = a['bus.row'][i];
      ev.push({ t: a['bus.arrival'][i], rank: RANK.bus, row, key: 'bus:' + row, cls: 'bus',
        label: 'bus ' + E['bus.stream'][a['bus.stream'][i]].replace('_', ' ') + (a['bus.write'][i] ? ' write' : ' read'),
        det: a['bus.bytes'][i] + ' B at 0x' + addr.toString(16) + ', slot ' + ns(a['bus.start'][i]) + ' ns, done ' + ns(a['bus.done'][i]) + ' ns' });
    }
    ev.sort((x, y) => x.t - y.t || x.rank - y.rank || x.row - y.row);
    return ev;
  }
  const BATCH = 200;
  function historyRows(ev, from, to) {
    let h = '<tbody>';
    for (let i = from; i < Math.min(to, ev.length); i++) {
      const e = ev[i];
      h += '<tr class="' + e.cls + '" data-key="' + e.key + '" data-t="' + e.t + '" data-i="' + i + '"><td>' + ns(e.t) +
        '</td><td>' + esc(e.label) + '</td><td class="d">' + esc(e.det) + '</td></tr>';
    }
    return h + '</tbody>';
  }
  // The table with its first rows; appendHistory adds the rest a batch at a
  // time, so the first rows show at once however long the history is.
  function renderHistory(run, ev) {
    return '<div class="history" id="history-' + run.id + '"><h2>' + (state.runs.length > 1 ? run.id.toUpperCase() + ': ' : '') +
      ev.length + ' events</h2><div class="scroll"><table><colgroup><col style="width:7em"><col style="width:16em"><col></colgroup>' +
      '<thead><tr><th>time (ns)</th><th>event</th><th>details</th></tr></thead>' + historyRows(ev, 0, BATCH) + '</table></div></div>';
  }
  async function appendHistory(token) {
    for (let from = BATCH; ; from += BATCH) {
      let more = false;
      await new Promise((r) => setTimeout(r, 0));
      if (token !== state.selToken) return false;
      for (const x of state.sel) {
        if (from >= x.ev.length) continue;
        more = true;
        $('history-' + x.run.id).querySelector('table').insertAdjacentHTML('beforeend', historyRows(x.ev, from, from + BATCH));
      }
      if (state.selKey) {
        const tr = document.querySelector(state.selKey);
        if (tr) tr.classList.add('selected');
      }
      if (!more) return true;
    }
  }
  function showTileSummary() {
    const t = state.tile;
    if (!t) return;
    const s = t.ty * state.runs[0].tx + t.tx;
    $('tile-summary').textContent = state.runs.map((r) => (state.runs.length > 1 ? r.id.toUpperCase() + ': ' : '') +
      OVERLAYS.slice(1).map((o) => o.label + ' ' + (r.a[o.id][s] === r.a[o.id][s] ? +r.a[o.id][s].toPrecision(4) : '–')).join(', ')).join('  |  ');
  }
  async function selectTile(tx, ty) {
    state.tile = { tx, ty };
    drawMaps();
    const r0 = state.runs[0], s = ty * r0.tx + tx;
    $('tile-title').textContent = 'tile (' + tx + ', ' + ty + '): pixels x ' + tx * r0.tw + '-' + ((tx + 1) * r0.tw - 1) + ', y ' + ty * r0.th +
      '-' + ((ty + 1) * r0.th - 1) + (r0.groups > 1 ? ', ' + r0.groups + ' sample groups' : '');
    showTileSummary();
    $('histories').innerHTML = '<div>loading…</div>';
    const chunk = Math.floor(ty / r0.meta.chunk_tiles) * r0.meta.chunks_x + Math.floor(tx / r0.meta.chunk_tiles);
    const t0 = performance.now();
    const hs = await Promise.all(state.runs.map((r) => load(r, 'hist_' + String(chunk).padStart(4, '0'))));
    if (!state.tile || state.tile.tx !== tx || state.tile.ty !== ty) return;
    const t1 = performance.now();
    const token = ++state.selToken;
    state.sel = state.runs.map((r, i) => ({ run: r, h: hs[i], ev: historyOf(r, hs[i], s) }));
    const t2 = performance.now();
    delete $('histories').dataset.tile;
    $('histories').innerHTML = state.sel.map((x) => renderHistory(x.run, x.ev)).join('');
    api.lastSelect = { loadMs: t1 - t0, filterMs: t2 - t1, renderMs: performance.now() - t2 };
    requestAnimationFrame(() => setTimeout(() => { api.lastSelect.shownMs = performance.now() - t0; }, 0));
    state.sel.forEach((x) => {
      const tb = $('history-' + x.run.id);
      tb.addEventListener('click', (e) => {
        const tr = e.target.closest('tr.tile-z');
        if (tr) showSamples(x, +tr.dataset.i);
      });
    });
    // Start with the samples after the tile's last write.
    const x = state.sel[0];
    let last = -1;
    x.ev.forEach((e, i) => { if (e.rank === RANK.z && x.h.a['tile.samples_count'][e.index] > 0) last = i; });
    if (last >= 0) showSamples(x, last); else { $('samples-box').className = ''; }
    if (!(await appendHistory(token))) return;
    api.lastSelect.completeMs = performance.now() - t0;
    $('histories').dataset.tile = tx + ',' + ty;  // every row is in the table
  }
  api.selectTile = selectTile;
  // The words of one tile (one sample group) after access `uptoRow`: every
  // write of the tile replayed in log order from the clear value.
  function replay(run, a, tile, uptoRow) {
    const words = new Uint32Array(run.spt).fill(run.clear), changed = new Uint8Array(run.spt);
    for (let i = 0; i < a['tile.row'].length; i++) {
      if (a['tile.tile'][i] !== tile || a['tile.row'][i] > uptoRow) continue;
      const o = a['tile.samples_offset'][i], n = a['tile.samples_count'][i], last = a['tile.row'][i] === uptoRow;
      for (let k = o; k < o + n; k++) {
        words[a['samples.index'][k]] = a['samples.word'][k];
        if (last) changed[a['samples.index'][k]] = 1;
      }
    }
    return { words, changed };
  }
  function showSamples(x, evIndex) {
    const run = x.run, e = x.ev[evIndex], a = x.h.a;
    const { words, changed } = replay(run, a, e.tile, e.row);
    for (const tr of document.querySelectorAll('#histories tr.selected')) tr.classList.remove('selected');
    state.selKey = '#history-' + run.id + ' tr[data-i="' + evIndex + '"]';
    const tr = document.querySelector(state.selKey);
    if (tr) tr.classList.add('selected');
    const n = run.n, cols = Math.ceil(Math.sqrt(n)), rows = Math.ceil(n / cols), cell = Math.max(2, Math.floor(24 / cols));
    const c = $('samples-canvas'), W = run.tw * cols * cell, H = run.th * rows * cell;
    c.width = W;
    c.height = H;
    const zoom = Math.max(1, Math.floor(160 / Math.max(W, H)));
    c.style.width = (W * zoom) + 'px';
    c.style.height = (H * zoom) + 'px';
    const ctx = c.getContext('2d');
    let lo = Infinity, hi = -Infinity;
    for (const w of words) if (w !== run.clear) { const v = decodeWord(run.fmt, w); lo = Math.min(lo, v); hi = Math.max(hi, v); }
    const lines = [];
    const rgb = [0, 0, 0];
    for (let ly = 0; ly < run.th; ly++) {
      const parts = [];
      for (let lx = 0; lx < run.tw; lx++) {
        const ws = [];
        for (let j = 0; j < n; j++) {
          const i = (ly * run.tw + lx) * n + j, w = words[i];
          ws.push(state.asDepth ? (w === run.clear ? 'clear    ' : decodeWord(run.fmt, w).toFixed(7)) : hex(w));
          if (w === run.clear) { rgb[0] = 20; rgb[1] = 24; rgb[2] = 40; }
          else { const v = decodeWord(run.fmt, w), g = 255 * (1 - 0.85 * (hi > lo ? (v - lo) / (hi - lo) : 0)); rgb[0] = rgb[1] = rgb[2] = g; }
          const x0 = (lx * cols + (j % cols)) * cell, y0 = (ly * rows + Math.floor(j / cols)) * cell;
          ctx.fillStyle = 'rgb(' + rgb.map(Math.round).join(',') + ')';
          ctx.fillRect(x0, y0, cell, cell);
          if (changed[i]) { ctx.strokeStyle = '#f33'; ctx.lineWidth = 1; ctx.strokeRect(x0 + 0.5, y0 + 0.5, cell - 1, cell - 1); }
        }
        parts.push(ws.join(','));
      }
      lines.push('ly ' + String(ly).padStart(2) + ': ' + parts.join('  '));
    }
    const g = Math.floor(e.tile / run.screen);
    $('samples-title').textContent = (state.runs.length > 1 ? run.id.toUpperCase() + ': ' : '') + 'stored words after access #' + e.row +
      (run.groups > 1 ? ' (group ' + g + ')' : '') + ' at ' + ns(e.t) + ' ns; red: changed by it; near is bright' +
      (run.fmt.startsWith('float') ? '' : '');
    $('samples-text').textContent = (state.asDepth ? 'depth d = decoded word (' + run.fmt + ')\n' : 'stored words (hex, ' + run.fmt + ')\n') + lines.join('\n');
    state.shownSamples = [x, evIndex];
    const box = $('samples-box');
    box.className = 'shown';
    box.dataset.run = run.id;
    box.dataset.row = String(e.row);
    box.dataset.tile = String(e.tile);
  }

  // ---- start ----------------------------------------------------------------------------------
  function buildControls() {
    $('runs').innerHTML = state.runs.map((r) => '<div>' + (state.runs.length > 1 ? r.id.toUpperCase() + ': ' : '') + esc(r.label) + '</div>').join('');
    $('overlays').innerHTML = OVERLAYS.map((o) => '<button id="overlay-' + o.id + '" data-overlay="' + o.id + '">' + esc(o.label) + '</button>').join('');
    for (const b of document.querySelectorAll('#overlays button')) b.addEventListener('click', () => setOverlay(b.dataset.overlay));
    $('residency-toggles').innerHTML = CACHES.map((c, i) => '<label style="color:rgb(' + CACHE_RGB[i].join(',') + ')"><input type="checkbox" id="show-' + c +
      '" checked> ' + c.replace('_', ' ') + '</label>').join(' ');
    CACHES.forEach((c, i) => $('show-' + c).addEventListener('change', (e) => {
      state.show[i] = e.target.checked;
      state.runs.forEach(paintResidency);
      drawMaps();
    }));
    $('samples-as').addEventListener('click', () => {
      state.asDepth = !state.asDepth;
      $('samples-as').textContent = state.asDepth ? 'show stored words' : 'show depths d';
      if (state.shownSamples) showSamples(...state.shownSamples);
    });
    const kinds = [['tile-hiz', 'HiZ tests'], ['tile-z', 'depth tests'], ['feedback', 'feedback'], ['codec', 'codec'],
      ['cache-depth', 'depth cache'], ['cache-hiz', 'HiZ cache'], ['cache-tile_table', 'tile-table cache'], ['bus', 'bus']];
    $('history-filter').innerHTML = '<span class="caption">show</span>' + kinds.map(([k, l]) => '<label><input type="checkbox" id="filter-' + k +
      '" checked> ' + l + '</label>').join(' ');
    for (const [k] of kinds) $('filter-' + k).addEventListener('change', (e) => $('histories').classList.toggle('hide-' + k, !e.target.checked));
    const s = $('time');
    s.max = String(timeMax());
    s.addEventListener('input', () => setTime(+s.value));
  }
  async function main() {
    const t0 = performance.now();
    try {
      if (!RUNS.length) throw new Error('no runs: write this page with stochz view');
      for (const cfg of RUNS) state.runs.push(makeRun(cfg, await load(cfg, 'summary')));
      await Promise.all(state.runs.map((r) => new Promise((resolve, reject) => {
        const img = new Image();
        img.onload = () => { r.img = img; resolve(); };
        img.onerror = () => reject(new Error('cannot decode the depth image'));
        img.src = r.meta.depth_png;
      })));
      state.cx = state.runs[0].W / 2;
      state.cy = state.runs[0].H / 2;
      buildControls();
      buildPanels();
      setOverlay(state.overlay);
      await setTime(0);
      api.readyMs = performance.now() - t0;
      api.ready = true;
      const r = state.runs[0];
      status(r.W + '×' + r.H + ', ' + r.tx + '×' + r.ty + ' tiles, ' + r.meta.rows.tile + ' tile accesses, ' + r.meta.rows.cache + ' cache events, ' +
        r.meta.rows.bus + ' bus transactions (ready in ' + Math.round(api.readyMs) + ' ms)');
    } catch (e) {
      api.error = String(e && e.message || e);
      status(api.error, true);
      throw e;
    }
  }
  main();
})();
