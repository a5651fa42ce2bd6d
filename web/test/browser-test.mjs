// Browser test for the web build of aeroservo (run `bash web/build.sh` first).
//
//   node web/test/browser-test.mjs            (or: cd web/test && npm test)
//
// What it does:
//  1. serves dist/ on a loopback port (node's http module, nothing else);
//  2. starts Debian's /usr/bin/chromium headless (flags from shared/TECH-NOTES.md, a fresh
//     --user-data-dir) through playwright-core;
//  3. records every request and fails if one goes anywhere but the loopback server (they are
//     also blocked, so the page must work without them);
//  4. waits for the first frame (the app's `window.__aeroservo` probe, see src/web.rs), then
//     for the canvas to show plots: many colours, and coloured (non-grey) pixels right of the
//     design panel;
//  5. finds the k22 slider through the probe's widget list (`?testhooks`: egui's AccessKit
//     nodes with bounds), drags it, and checks that the root-locus region of the canvas
//     changed;
//     then drags a closed-loop pole (■) of the k22 locus along its branch (marker positions
//     from the probe's `loci`) and checks that k22 changed, the page link holds it, a marker
//     followed the pointer and the other loci recomputed;
//  6. clicks "Export PNG" on the root-locus view and checks the download: rlocus.png, a PNG
//     that decodes to a non-blank image (saved as OUT_DIR/download-rlocus.png);
//     then clicks "Export SVG" and checks the download: rlocus.svg, an SVG document with the
//     loci's titles as text and their curves (saved as OUT_DIR/download-rlocus.svg);
//  7. opens the model menu, clicks "Load model file…", uploads assets/models/elastic_transport_derivatives.toml
//     through the file chooser and checks that the status line names that model and that the
//     view changed;
//  8. persistence and shared links: the page URL holds the design (`#design=…`, kept current
//     with history.replaceState: no new history entries); "Copy link" puts it on the
//     clipboard and says so in the status line; the page opened again without the
//     link (localStorage) shows the changed k22 and the uploaded model; the link opened in a
//     fresh browser profile (no localStorage) shows them too; a cut link shows an error banner
//     and no panic;
//  8b. measures frames/s during a scripted drag of the k22 handle in a 1400×860 page (printed);
//  9. fails on any response with status ≥ 400 (a favicon 404 included);
// 10. prints the wasm size (raw, gzip -9) and the time to first frame (each load; fails when
//     the first load's is over FIRST_FRAME_MAX_MS); exits 1 on failure.
//
// Environment: DIST (default: <repo>/dist), CHROMIUM (default /usr/bin/chromium),
// OUT_DIR (screenshots; default web/test/out), TIMEOUT_S (default 180), FIRST_FRAME_MAX_MS
// (default 1200: the app probe's first frame, ms after navigation start; ≈0.8–0.9 s here,
// the goal is 1 s, the margin is for a busy CI machine),
// AEROSERVO_K22_LABEL (regex for the slider label, default k22 in its usual spellings),
// AEROSERVO_RLOCUS_REGION ("x0,y0,x1,y1" in CSS px: where the root locus is drawn; by default
// the area from a "Root locus" label to the bottom right, or else everything right of the
// design panel).

import { chromium } from 'playwright-core';
import http from 'node:http';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const MODEL_FILE = path.resolve(here, '..', '..', 'assets', 'models', 'elastic_transport_derivatives.toml');
const DIST = path.resolve(process.env.DIST || path.join(here, '..', '..', 'dist'));
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const OUT_DIR = path.resolve(process.env.OUT_DIR || path.join(here, 'out'));
const TIMEOUT_MS = Number(process.env.TIMEOUT_S || 180) * 1000;
const K22 = new RegExp(process.env.AEROSERVO_K22_LABEL || 'k\\s*[_ ]?\\s*\\{?22\\}?|k₂₂', 'i');
const VIEW = { width: 1280, height: 800 };
const FIRST_FRAME_MAX_MS = Number(process.env.FIRST_FRAME_MAX_MS || 1200);

const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
  return ok;
}

// ---------------------------------------------------------------------------------------------
// Loopback static server for dist/.

const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.wasm': 'application/wasm',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json',
  '.png': 'image/png',
  '.svg': 'image/svg+xml',
  '.ico': 'image/x-icon',
};

function serve(root) {
  const server = http.createServer((req, res) => {
    let rel;
    try {
      rel = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    } catch {
      res.writeHead(400).end();
      return;
    }
    if (rel.endsWith('/')) rel += 'index.html';
    const file = path.join(root, path.normalize(rel));
    if (!file.startsWith(root + path.sep) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      res.writeHead(404).end('not found');
      return;
    }
    res.writeHead(200, { 'Content-Type': MIME[path.extname(file)] || 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

// ---------------------------------------------------------------------------------------------
// Minimal PNG decoder (8-bit RGB/RGBA, not interlaced: what Chromium's screenshots are).

function decodePng(buf) {
  let pos = 8;
  let width = 0, height = 0, colorType = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos);
    const type = buf.toString('ascii', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error('unsupported PNG (depth/interlace)');
      colorType = data[9];
    } else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
    pos += 12 + len;
  }
  const bpp = { 2: 3, 6: 4 }[colorType];
  if (!bpp) throw new Error(`unsupported PNG colour type ${colorType}`);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * bpp;
  const out = Buffer.alloc(width * height * 4);
  let prev = Buffer.alloc(stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    const line = Buffer.from(raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1)));
    for (let i = 0; i < stride; i++) {
      const a = i >= bpp ? line[i - bpp] : 0;
      const b = prev[i];
      const c = i >= bpp ? prev[i - bpp] : 0;
      let v = line[i];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      line[i] = v & 0xff;
    }
    for (let x = 0; x < width; x++) {
      out[(y * width + x) * 4] = line[x * bpp];
      out[(y * width + x) * 4 + 1] = line[x * bpp + 1];
      out[(y * width + x) * 4 + 2] = line[x * bpp + 2];
      out[(y * width + x) * 4 + 3] = bpp === 4 ? line[x * bpp + 3] : 255;
    }
    prev = line;
  }
  return { width, height, data: out };
}

/// Colour statistics of an image, optionally inside a region {x0,y0,x1,y1} (image px).
function stats(img, region) {
  const r = clampRegion(img, region);
  const counts = new Map();
  let saturated = 0, total = 0;
  for (let y = r.y0; y < r.y1; y++) {
    for (let x = r.x0; x < r.x1; x++) {
      const i = (y * img.width + x) * 4;
      const R = img.data[i], G = img.data[i + 1], B = img.data[i + 2];
      const key = (R << 16) | (G << 8) | B;
      counts.set(key, (counts.get(key) || 0) + 1);
      if (Math.max(R, G, B) - Math.min(R, G, B) > 60) saturated++;
      total++;
    }
  }
  let background = 0;
  for (const n of counts.values()) background = Math.max(background, n);
  return { distinct: counts.size, nonBackground: (total - background) / Math.max(total, 1), saturated, total };
}

function clampRegion(img, region) {
  const r = region || { x0: 0, y0: 0, x1: img.width, y1: img.height };
  return {
    x0: Math.max(0, Math.floor(r.x0)), y0: Math.max(0, Math.floor(r.y0)),
    x1: Math.min(img.width, Math.ceil(r.x1)), y1: Math.min(img.height, Math.ceil(r.y1)),
  };
}

/// Pixels that differ (any channel by more than 24) between two images inside a region, and
/// the bounding box of all differences.
function diff(a, b, region) {
  const r = clampRegion(a, region);
  let changed = 0;
  const box = { x0: Infinity, y0: Infinity, x1: -Infinity, y1: -Infinity };
  for (let y = 0; y < a.height; y++) {
    for (let x = 0; x < a.width; x++) {
      const i = (y * a.width + x) * 4;
      const d = Math.max(Math.abs(a.data[i] - b.data[i]), Math.abs(a.data[i + 1] - b.data[i + 1]),
        Math.abs(a.data[i + 2] - b.data[i + 2]));
      if (d > 24) {
        box.x0 = Math.min(box.x0, x); box.y0 = Math.min(box.y0, y);
        box.x1 = Math.max(box.x1, x); box.y1 = Math.max(box.y1, y);
        if (x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1) changed++;
      }
    }
  }
  return { changed, fraction: changed / Math.max((r.x1 - r.x0) * (r.y1 - r.y0), 1), box };
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const fmtBox = (b) => `[${Math.round(b.x0)},${Math.round(b.y0)} .. ${Math.round(b.x1)},${Math.round(b.y1)}]`;

// ---------------------------------------------------------------------------------------------

async function main() {
  const wasmPath = path.join(DIST, 'app_bg.wasm');
  if (!fs.existsSync(path.join(DIST, 'index.html')) || !fs.existsSync(wasmPath)) {
    throw new Error(`${DIST} has no index.html/app_bg.wasm: run \`bash web/build.sh\` first`);
  }
  const wasm = fs.readFileSync(wasmPath);
  const gz = zlib.gzipSync(wasm, { level: 9 }).length;
  console.log(`wasm size: ${wasm.length} bytes raw (${(wasm.length / 1048576).toFixed(2)} MiB), ` +
    `${gz} bytes gzip -9 (${(gz / 1048576).toFixed(2)} MiB)`);
  fs.mkdirSync(OUT_DIR, { recursive: true });

  const server = await serve(DIST);
  const origin = `http://127.0.0.1:${server.address().port}`;
  const browser = await launch(origin);
  try {
    await run(browser.context, origin);
  } finally {
    await browser.close();
    server.close();
  }
}

/// Every request of every browser profile: anything not from the loopback server is blocked
/// and fails, and so does any response with an error status.
const requests = [];
const foreign = [];
const failedResponses = [];

/// Chromium with a fresh profile (its own --user-data-dir: empty localStorage), instrumented.
async function launch(origin) {
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'aeroservo-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: VIEW,
    deviceScaleFactor: 1,
    args: [
      '--no-sandbox', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--no-first-run', '--enable-unsafe-swiftshader',
    ],
  });
  await instrument(context, origin);
  return {
    context,
    close: async () => {
      await context.close().catch(() => {});
      fs.rmSync(userDataDir, { recursive: true, force: true });
    },
  };
}

async function instrument(context, origin) {
  context.on('response', (res) => {
    if (res.status() >= 400) failedResponses.push(`${res.status()} ${res.url()}`);
  });
  await context.route('**/*', (route) => {
    const url = route.request().url();
    if (!requests.includes(url)) requests.push(url);
    if (url.startsWith(origin + '/') || url.startsWith('data:') || url.startsWith('blob:')) {
      route.continue();
    } else {
      foreign.push(url);
      route.abort('blockedbyclient');
    }
  });
  context.on('request', (req) => {
    const u = req.url();
    if (!requests.includes(u)) requests.push(u);
    if (!u.startsWith(origin + '/') && !u.startsWith('data:') && !u.startsWith('blob:') && !foreign.includes(u)) {
      foreign.push(u);
    }
  });
}

async function run(context, origin) {
  const page = context.pages()[0] || (await context.newPage());
  const consoleLines = [];
  const pageErrors = [];
  page.on('console', (m) => consoleLines.push(`[${m.type()}] ${m.text()}`));
  page.on('pageerror', (e) => pageErrors.push(String(e)));

  const t0 = Date.now();
  await page.goto(`${origin}/?testhooks`, { waitUntil: 'load', timeout: TIMEOUT_MS });

  // 1. First frame, reported by the app itself.
  const first = await page
    .waitForFunction(() => window.__aeroservo && window.__aeroservo.frames >= 1, null, {
      timeout: TIMEOUT_MS, polling: 100,
    })
    .then(() => true)
    .catch(() => false);
  const tFirstWall = Date.now() - t0;
  if (!check(first, 'the app ran its first frame')) {
    dumpConsole(consoleLines, pageErrors);
    const status = await page.textContent('#status').catch(() => '');
    console.log(`page status: ${status}`);
    return;
  }
  const firstFrameMs = await page.evaluate(() => window.__aeroservo.firstFrameMs);
  const load = await page.evaluate(() => window.__aeroservoLoad || {});
  const historyAtStart = await page.evaluate(() => history.length);

  // 2. The canvas shows plots: wait until it is not blank (or time runs out).
  const canvasBox = await page.locator('#aeroservo_canvas').boundingBox();
  let shot, img, st, widgets = [], tPlots = null;
  const deadline = Date.now() + TIMEOUT_MS;
  for (;;) {
    shot = await page.screenshot();
    img = decodePng(shot);
    widgets = JSON.parse(await page.evaluate(() => window.__aeroservo.widgets || '[]'));
    const panelRight = designPanelRight(widgets, canvasBox);
    st = { all: stats(img), plots: stats(img, { x0: panelRight, y0: 0, x1: img.width, y1: img.height }), panelRight };
    if (st.all.distinct >= 64 && st.all.nonBackground > 0.03 && st.plots.saturated >= 200) {
      tPlots = Date.now() - t0;
      break;
    }
    if (Date.now() > deadline) break;
    await sleep(500);
  }
  fs.writeFileSync(path.join(OUT_DIR, 'first.png'), shot);
  const ms = (v) => (typeof v === 'number' ? v.toFixed(0) : '?');
  console.log(`load: main.js ran at ${ms(load.scriptMs)} ms, wasm ready at ${ms(load.wasmReadyMs)} ms, ` +
    `app created at ${ms(load.startedMs)} ms (after navigation start)`);
  console.log(`time to first frame: ${firstFrameMs.toFixed(0)} ms after navigation start (app probe); ` +
    `${tFirstWall} ms wall incl. browser start-up of the page; plots visible after ` +
    `${tPlots === null ? 'never' : tPlots + ' ms'} wall`);
  console.log(`canvas: ${st.all.distinct} distinct colours, ${(100 * st.all.nonBackground).toFixed(1)}% ` +
    `non-background; right of the design panel (x > ${Math.round(st.panelRight)}): ` +
    `${st.plots.saturated} coloured pixels`);
  check(st.all.distinct >= 64 && st.all.nonBackground > 0.03, 'the canvas is not blank');
  check(st.plots.saturated >= 200, 'the canvas shows plot content (coloured curves right of the design panel)');
  check(firstFrameMs <= FIRST_FRAME_MAX_MS, `the first frame came within ${FIRST_FRAME_MAX_MS} ms (${firstFrameMs.toFixed(0)} ms)`);

  // 3. The k22 slider.
  const sliders = widgets.filter((w) => w.role === 'Slider');
  const k22 = sliders.find((w) => K22.test(w.label));
  if (!check(Boolean(k22), `found the k22 slider (${sliders.length} sliders: ${sliders.map((s) => JSON.stringify(s.label)).join(', ') || 'none'})`)) {
    finish(requests, foreign, consoleLines, pageErrors);
    return;
  }
  const region = rlocusRegion(widgets, k22, canvasBox, img);
  console.log(`k22 slider at ${fmtBox(k22)} value ${k22.value}; root-locus region ${fmtBox(region)}`);

  // Settle: wait until two screenshots a second apart agree in the region (background work done).
  let before = img;
  for (let i = 0; i < 20; i++) {
    await sleep(1000);
    const next = decodePng(await page.screenshot());
    const d = diff(before, next, region);
    before = next;
    if (d.changed === 0) break;
  }
  fs.writeFileSync(path.join(OUT_DIR, 'before.png'), await page.screenshot());

  // 4. Drag the slider from its centre to 80 % of its width (egui sliders jump to the pointer).
  const y = canvasBox.y + (k22.y0 + k22.y1) / 2;
  const xa = canvasBox.x + k22.x0 + 0.5 * (k22.x1 - k22.x0);
  const xb = canvasBox.x + k22.x0 + 0.8 * (k22.x1 - k22.x0);
  await page.mouse.move(xa, y);
  await page.mouse.down();
  await page.mouse.move(xb, y, { steps: 12 });
  await page.mouse.up();

  let after, d;
  const until = Date.now() + 30000;
  for (;;) {
    await sleep(750);
    const s = await page.screenshot();
    after = decodePng(s);
    d = diff(before, after, region);
    if (d.fraction > 0.002 && d.changed > 150) {
      fs.writeFileSync(path.join(OUT_DIR, 'after.png'), s);
      break;
    }
    if (Date.now() > until) {
      fs.writeFileSync(path.join(OUT_DIR, 'after.png'), s);
      break;
    }
  }
  const widgetsAfter = JSON.parse(await page.evaluate(() => window.__aeroservo.widgets || '[]'));
  const k22After = widgetsAfter.find((w) => w.role === 'Slider' && K22.test(w.label));
  console.log(`after the drag: k22 = ${k22After ? k22After.value : '?'}; ${d.changed} pixels changed in the ` +
    `root-locus region (${(100 * d.fraction).toFixed(2)}%), all changes within ${fmtBox(d.box)}`);
  check(k22After && k22After.value !== k22.value, 'the drag changed k22');
  check(d.fraction > 0.002 && d.changed > 150, 'the root-locus view changed');

  await poleDrag(page, canvasBox);
  await exportPng(page, canvasBox);
  await exportSvg(page, canvasBox);
  await loadModelFile(page, canvasBox, region);
  await persistenceAndLink(page, origin, historyAtStart, pageErrors);
  await frameRate(context, origin);

  finish(requests, foreign, consoleLines, pageErrors);
}

/// Frames per second during a scripted drag of the k22 slider handle (issue #13 point 6, the
/// browser twin of `cargo bench --bench app` drag_frame_rate), in a page of its own at
/// 1400×860 CSS px (the design the earlier steps left in localStorage): the handle dragged
/// across its track in DRAG_MOVES pointer moves, each sent after the page's next animation
/// frame (a pointer that moves once per displayed frame). Frames/s = frames painted (probe
/// `paints`, egui's frame count) over the drag's wall time; also the pointer moves handled per
/// second. Printed, not asserted (a timing); the probe's own per-frame work (`?testhooks`: the
/// AccessKit widget list and loci as JSON) is included.
async function frameRate(context, origin) {
  const DRAG_MOVES = 60;
  const page = await context.newPage();
  await page.setViewportSize({ width: 1400, height: 860 });
  await page.goto(`${origin}/?testhooks`, { waitUntil: 'load', timeout: TIMEOUT_MS });
  await page.waitForFunction(() => window.__aeroservo && window.__aeroservo.widgets, null, {
    timeout: TIMEOUT_MS, polling: 100,
  }).catch(() => {});
  const box = await page.locator('#aeroservo_canvas').boundingBox();
  const k22 = await findWidget(page, K22, 'Slider', 30000);
  if (!check(Boolean(k22) && Boolean(box), 'found the k22 slider at 1400×860')) {
    await page.close();
    return;
  }
  await settledLoci(page);
  const y = box.y + (k22.y0 + k22.y1) / 2;
  const x = (f) => box.x + k22.x0 + f * (k22.x1 - k22.x0);
  const nextFrame = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
  const counts = () => page.evaluate(() => [window.__aeroservo.paints, window.__aeroservo.frames,
    window.__aeroservo.passMs]);
  await page.mouse.move(x(0.1), y);
  await page.mouse.down();
  await nextFrame();
  const [p0, f0, ms0] = await counts();
  const t0 = Date.now();
  for (let k = 1; k <= DRAG_MOVES; k++) {
    await page.mouse.move(x(0.1 + (0.8 * k) / DRAG_MOVES), y);
    await nextFrame();
  }
  const dt = Date.now() - t0;
  const [p1, f1, ms1] = await counts();
  const renderer = await page.evaluate(() => window.__aeroservo.renderer || 'unknown');
  await page.mouse.up();
  const fps = ((p1 - p0) * 1000) / dt;
  const status = (await widgetList(page)).find((w) => /recompute/.test(w.label));
  console.log(`drag frame rate at 1400×860: ${fps.toFixed(1)} frames/s (${p1 - p0} frames painted, ` +
    `${f1 - f0} passes, in ${dt} ms; ${((DRAG_MOVES * 1000) / dt).toFixed(1)} pointer moves/s; ` +
    `${((ms1 - ms0) / Math.max(1, f1 - f0)).toFixed(1)} ms per pass in the app's layout and drawing; ` +
    `headless Chromium, WebGL2 renderer ${JSON.stringify(renderer)}; ` +
    `status line: ${status ? JSON.stringify(status.label) : '?'})`);
  check(p1 - p0 >= DRAG_MOVES / 2, `the app kept painting during the drag (${p1 - p0} frames for ${DRAG_MOVES} moves)`);
  await page.close();
}

/// The root loci as last drawn (probe's `loci`, `?testhooks`: per plot id the data area
/// `frame` and the closed-loop pole markers, CSS px relative to the canvas).
async function lociNow(page) {
  return JSON.parse(await page.evaluate(() => window.__aeroservo.loci || '{}'));
}

/// Waits (up to `ms`) until the loci read the same twice 500 ms apart; returns them.
async function settledLoci(page, ms = 20000) {
  let last = JSON.stringify(await lociNow(page));
  for (const until = Date.now() + ms; Date.now() < until;) {
    await sleep(500);
    const next = JSON.stringify(await lociNow(page));
    if (next === last) break;
    last = next;
  }
  return JSON.parse(last);
}

/// Step 4b: drags a closed-loop pole (■) of the k22 locus along its branch. The marker is the
/// one farthest from the others that lies at least MARGIN px inside the plot; with the button
/// held the pointer visits eight points STEP px around it (the pole follows live, snapped to
/// the nearest point of the branches), and is released at the one where a k22 marker came
/// closest to the pointer (the branch's direction) with k22 changed. Checks that k22 changed
/// while dragging and stayed after the release, that the page link's design holds it, that a
/// k22 marker followed the pointer, and that the kcf and k11 loci (same loop, so their
/// closed-loop poles depend on k22) recomputed.
async function poleDrag(page, canvasBox) {
  const STEP = 40, MARGIN = 60;
  const before = await settledLoci(page);
  const locus = before.rlocus_k22;
  if (!check(Boolean(locus) && locus.markers.length > 0, `the probe lists the k22 locus's pole markers (${locus ? locus.markers.length : 0})`)) return;
  const f = locus.frame;
  const inside = locus.markers.filter((m) => m.x > f.x0 + MARGIN && m.x < f.x1 - MARGIN && m.y > f.y0 + MARGIN && m.y < f.y1 - MARGIN);
  const spacing = (m) => Math.min(...locus.markers.filter((o) => o !== m).map((o) => Math.hypot(o.x - m.x, o.y - m.y)), Infinity);
  const marker = inside.sort((a, b) => spacing(b) - spacing(a))[0];
  if (!check(Boolean(marker), `a k22 pole marker lies ${MARGIN} px inside the plot (${locus.markers.length} markers, frame ${fmtBox(f)})`)) return;
  const k22Start = (await findWidget(page, K22, 'Slider')) || {};
  const at = (p) => [canvasBox.x + p.x, canvasBox.y + p.y];
  const k22Now = async () => ((await widgetList(page)).find((w) => w.role === 'Slider' && K22.test(w.label)) || {}).value;
  // The distance from `p` to the nearest k22 marker, once the markers have settled.
  const follow = async (p) => {
    const l = (await settledLoci(page, 5000)).rlocus_k22 || { markers: [] };
    return Math.min(...l.markers.map((m) => Math.hypot(m.x - p.x, m.y - p.y)), Infinity);
  };

  await page.mouse.move(...at(marker));
  await page.mouse.down();
  let best = null;
  const tried = [];
  for (let i = 0; i < 8; i++) {
    const a = (i * Math.PI) / 4;
    const p = { x: marker.x + STEP * Math.cos(a), y: marker.y + STEP * Math.sin(a) };
    await page.mouse.move(...at(p), { steps: 6 });
    const dist = await follow(p);
    const v = await k22Now();
    tried.push(`${dist.toFixed(0)} px/k22 ${v}`);
    if (typeof v === 'number' && v !== k22Start.value && (!best || dist < best.dist)) best = { p, v, dist };
  }
  if (!check(Boolean(best), `some of the eight drag directions changed k22 (nearest marker / k22: ${tried.join(', ')})`)) {
    await page.mouse.up();
    return;
  }
  await page.mouse.move(...at(best.p), { steps: 6 });
  const near = await follow(best.p);
  const held = await k22Now();
  await page.mouse.up();
  await settledLoci(page, 5000);
  const k22End = await k22Now();
  console.log(`pole drag: marker at (${marker.x.toFixed(0)}, ${marker.y.toFixed(0)}) px; nearest marker / k22 ` +
    `${STEP} px away in eight directions: ${tried.join(', ')}; released at (${best.p.x.toFixed(0)}, ` +
    `${best.p.y.toFixed(0)}): k22 ${k22Start.value} -> ${k22End}`);
  check(typeof held === 'number' && held !== k22Start.value, `dragging a k22 pole marker changed k22 while the button was held (${k22Start.value} -> ${held})`);
  check(k22End === held, `k22 stayed at its dragged value after the release (${k22End})`);
  check(near < 0.5 * STEP, `a k22 pole marker followed the pointer (${near.toFixed(1)} px from it, started ${STEP} px away)`);

  // The link holds the new k22 (kept current with history.replaceState).
  let toml = '';
  for (const until = Date.now() + 10000; Date.now() < until; await sleep(250)) {
    toml = linkToml(page.url());
    if (tomlNumber(toml, 'k22') === k22End) break;
  }
  check(tomlNumber(toml, 'k22') === k22End, `the page link's design holds the dragged k22 (k22 = ${tomlNumber(toml, 'k22')})`);

  // The other loci of the same loop recomputed: their closed-loop poles moved.
  const after = await settledLoci(page);
  const moved = ['rlocus_kcf', 'rlocus_k11'].map((id) =>
    Boolean(before[id] && after[id]) && JSON.stringify(before[id].markers) !== JSON.stringify(after[id].markers));
  check(moved.every(Boolean), `the kcf and k11 loci recomputed (their closed-loop poles moved: ${moved.join(', ')})`);
}

/// Loads `url` in `page` and waits for the app's first frame and its widget list; returns the
/// probe's first-frame time (ms after navigation start) or null.
async function openApp(page, url) {
  await page.goto(url, { waitUntil: 'load', timeout: TIMEOUT_MS });
  const ok = await page
    .waitForFunction(() => window.__aeroservo && window.__aeroservo.frames >= 1 && window.__aeroservo.widgets,
      null, { timeout: TIMEOUT_MS, polling: 100 })
    .then(() => true)
    .catch(() => false);
  return ok ? page.evaluate(() => window.__aeroservo.firstFrameMs) : null;
}

/// Waits (up to `ms`) until the k22 slider shows `value` and a widget names the uploaded
/// model; returns what it saw.
async function showsDesign(page, value, ms = 30000) {
  const until = Date.now() + ms;
  for (;;) {
    const widgets = await widgetList(page);
    const k22 = widgets.find((w) => w.role === 'Slider' && K22.test(w.label));
    const model = widgets.find((w) => /stability-derivative model/i.test(w.label));
    const seen = { k22: k22 ? k22.value : undefined, model: Boolean(model) };
    if ((seen.k22 === value && seen.model) || Date.now() > until) return seen;
    await sleep(250);
  }
}

/// The number a top-level `KEY = …` line of `toml` holds (TOML writes 2 as 2.0), or NaN.
function tomlNumber(toml, key) {
  const m = new RegExp(`^${key} = (.*)$`, 'm').exec(toml);
  return m ? Number(m[1]) : NaN;
}

/// The design TOML of a link's `#design=` part (base64url of raw deflate), or '' if none.
function linkToml(url) {
  const m = /#(?:.*&)?design=([A-Za-z0-9_-]+)/.exec(url);
  if (!m) return '';
  try {
    return zlib.inflateRawSync(Buffer.from(m[1], 'base64url')).toString('utf8');
  } catch {
    return '';
  }
}

/// Step 8: the design (the dragged k22 and the uploaded model) in the page URL, in
/// localStorage across a reload, and in a fresh profile through the link alone.
async function persistenceAndLink(page, origin, historyAtStart, pageErrors) {
  const k22 = (await findWidget(page, K22, 'Slider')) || {};
  // The link follows the design: wait until it holds the uploaded model and the dragged k22.
  let url = page.url();
  let toml = '';
  for (const until = Date.now() + 10000; Date.now() < until; await sleep(250)) {
    url = page.url();
    toml = linkToml(url);
    if (/^model_toml = /m.test(toml) && tomlNumber(toml, 'k22') === k22.value) break;
  }
  const historyNow = await page.evaluate(() => history.length);

  // "Copy link" (top bar) puts that address on the clipboard and says so in the status line.
  const copy = await findWidget(page, /^Copy link$/, 'Button');
  if (check(Boolean(copy), 'found the "Copy link" button')) {
    await page.context().grantPermissions(['clipboard-read', 'clipboard-write'], { origin }).catch(() => {});
    const box = await page.locator('#aeroservo_canvas').boundingBox();
    await clickWidget(page, box, copy);
    const said = await findWidget(page, /^link copied \(\d+ characters\)$/, null, 5000);
    check(Boolean(said), `"Copy link" says it copied the link${said ? ` (${JSON.stringify(said.label)})` : ''}`);
    const clip = await page.evaluate(() => navigator.clipboard.readText()).catch((e) => `unreadable: ${e}`);
    if (clip.startsWith('unreadable')) console.log(`clipboard ${clip.split('\n')[0]}`);
    else check(clip === url, `the clipboard holds the page address (${clip.length} characters)`);
  }

  console.log(`shared link: ${url.length} characters, ${toml.length} characters of design TOML in it ` +
    `(k22 = ${k22.value}, the uploaded model); history entries ${historyAtStart} at the start, ${historyNow} now`);
  check(/^model_name = "elastic_transport_derivatives\.toml"$/m.test(toml) && /^model_toml = /m.test(toml) &&
    tomlNumber(toml, 'k22') === k22.value,
  'the page URL holds the design (#design=…: k22 and the uploaded model in it)');
  check(historyNow === historyAtStart, 'the URL was kept current without new history entries (replaceState)');

  // Opened again without the link: the design comes back from localStorage.
  const tReload = Date.now();
  const firstAgain = await openApp(page, `${origin}/?testhooks`);
  const seen = await showsDesign(page, k22.value);
  console.log(`opened again without the link: first frame ${firstAgain === null ? 'never' : firstAgain.toFixed(0) + ' ms'} ` +
    `(cached), k22 = ${seen.k22}, uploaded model shown: ${seen.model} (${Date.now() - tReload} ms wall)`);
  check(seen.k22 === k22.value && seen.model, 'the design survived a reload (localStorage): same k22, the uploaded model');

  // The link in a fresh profile (no localStorage): the same design.
  const fresh = await launch(origin);
  try {
    const other = fresh.context.pages()[0] || (await fresh.context.newPage());
    other.on('pageerror', (e) => pageErrors.push(`(fresh profile) ${e}`));
    const stored = await other.evaluate(() => localStorage.length).catch(() => 0);
    const firstLinked = await openApp(other, url);
    const linked = await showsDesign(other, k22.value);
    console.log(`the link in a fresh profile (${stored} localStorage entries before): first frame ` +
      `${firstLinked === null ? 'never' : firstLinked.toFixed(0) + ' ms'}, k22 = ${linked.k22}, uploaded model shown: ${linked.model}`);
    check(linked.k22 === k22.value && linked.model, 'a shared link opens its design in a fresh browser profile');
    fs.writeFileSync(path.join(OUT_DIR, 'shared-link.png'), await other.screenshot());

    // A link cut short: an error banner, the stored design, no panic.
    const cut = url.slice(0, Math.floor(url.length / 2)).replace('/?testhooks', '/?testhooks&cut');
    await openApp(other, cut);
    const banner = await findWidget(other, /link's design is (truncated|not)/, null, 20000);
    console.log(`a cut link: ${banner ? JSON.stringify(banner.label) : 'no error banner'}`);
    check(Boolean(banner), 'a cut link shows an error banner naming the link');
    const again = await showsDesign(other, k22.value, 10000);
    check(again.k22 === k22.value && again.model, 'after a cut link the last saved design is shown');
    const panic = await other.evaluate(() => {
      const s = document.getElementById('status');
      return s && s.className === 'error' ? s.textContent : null;
    });
    check(panic === null, `no panic on a cut link${panic ? ': ' + panic : ''}`);
  } finally {
    await fresh.close();
  }
}

const PNG_SIGNATURE = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

async function widgetList(page) {
  // The probe object appears with the app's first frame (a page just opened has none yet).
  return JSON.parse(await page.evaluate(() => (window.__aeroservo && window.__aeroservo.widgets) || '[]'));
}

/// Clicks the centre of a widget from the probe's list (CSS px relative to the canvas).
async function clickWidget(page, canvasBox, w) {
  await page.mouse.click(canvasBox.x + (w.x0 + w.x1) / 2, canvasBox.y + (w.y0 + w.y1) / 2);
}

/// Waits (up to `ms`) for a widget whose label matches `re` (and `role`, if given).
async function findWidget(page, re, role, ms = 10000) {
  const until = Date.now() + ms;
  for (;;) {
    const w = (await widgetList(page)).find((x) => re.test(x.label) && (!role || x.role === role));
    if (w || Date.now() > until) return w;
    await sleep(250);
  }
}

/// Clicks the "Export LABEL" button and saves the download as OUT_DIR/SAVE_AS: `{ name, file }`
/// (the suggested file name and the saved path), or null after a failed check.
async function clickDownload(page, canvasBox, label, saveAs) {
  const button = await findWidget(page, new RegExp(`^Export ${label}$`), 'Button');
  if (!check(Boolean(button), `found the "Export ${label}" button`)) return null;
  const downloading = page.waitForEvent('download', { timeout: 30000 });
  await clickWidget(page, canvasBox, button);
  let download;
  try {
    download = await downloading;
  } catch (e) {
    check(false, `"Export ${label}" started a download (${String(e).split('\n')[0]})`);
    return null;
  }
  const file = path.join(OUT_DIR, saveAs);
  await download.saveAs(file);
  return { name: download.suggestedFilename(), file };
}

/// "Export PNG" on the root-locus view: a download of rlocus.png that is a non-blank PNG.
async function exportPng(page, canvasBox) {
  const tab = await findWidget(page, /^Root loci$/);
  if (tab) {
    await clickWidget(page, canvasBox, tab);
    await sleep(500);
  }
  const got = await clickDownload(page, canvasBox, 'PNG', 'download-rlocus.png');
  if (!got) return;
  const { name, file } = got;
  const bytes = fs.readFileSync(file);
  check(name === 'rlocus.png', `"Export PNG" downloaded rlocus.png (got ${JSON.stringify(name)}, ${bytes.length} bytes)`);
  if (!check(bytes.length > 8 && bytes.subarray(0, 8).equals(PNG_SIGNATURE), 'the download has the PNG signature')) return;
  let img;
  try {
    img = decodePng(bytes);
  } catch (e) {
    check(false, `the downloaded PNG decodes (${e})`);
    return;
  }
  const s = stats(img);
  console.log(`downloaded PNG: ${img.width}×${img.height} px, ${s.distinct} distinct colours, ` +
    `${(100 * s.nonBackground).toFixed(1)}% non-background, ${s.saturated} coloured pixels`);
  check(img.width >= 200 && img.height >= 150 && img.width <= canvasBox.width && img.height <= canvasBox.height,
    'the PNG is the view, cropped from the canvas');
  check(s.distinct >= 16 && s.nonBackground > 0.02 && s.saturated >= 100,
    'the downloaded PNG is not blank (plot colours in it)');
}

/// "Export SVG" on the root-locus view: a download of rlocus.svg, the same vector drawing as
/// the native export (XML with the embedded font, the loci's titles as text, curves).
async function exportSvg(page, canvasBox) {
  const got = await clickDownload(page, canvasBox, 'SVG', 'download-rlocus.svg');
  if (!got) return;
  const { name, file } = got;
  const text = fs.readFileSync(file, 'utf8');
  check(name === 'rlocus.svg', `"Export SVG" downloaded rlocus.svg (got ${JSON.stringify(name)}, ${text.length} bytes)`);
  check(text.startsWith('<?xml') && text.trimEnd().endsWith('</svg>') && text.includes('@font-face'),
    'the download is an SVG document with its font');
  check(/<text[^>]*>Locus vs k22/.test(text) && /<(polyline|polygon)/.test(text),
    'the SVG has the loci (titles as text, curves)');
}

/// Waits for a widget as `findWidget` does, then until its rectangle is the same in two reads
/// 300 ms apart: a popup's first frame is egui's invisible sizing pass, whose rectangle can
/// differ from where the popup is finally drawn, so clicking it at once may miss.
async function findSettledWidget(page, re, role, ms = 10000) {
  const until = Date.now() + ms;
  let w = await findWidget(page, re, role, ms);
  while (w && Date.now() < until) {
    await sleep(300);
    const again = await findWidget(page, re, role, 1000);
    if (!again) return undefined;
    if (again.x0 === w.x0 && again.y0 === w.y0 && again.x1 === w.x1 && again.y1 === w.y1) return again;
    w = again;
  }
  return w;
}

/// "Load model file…": upload the stability-derivative model through the browser's file chooser.
/// The menu is opened and the entry clicked up to three times (a busy CI machine can drop or
/// delay a click on a popup); the check fails only when none of the tries opens a chooser.
async function loadModelFile(page, canvasBox, region) {
  const before = decodePng(await page.screenshot());
  let chooser;
  let lastError = 'no try made';
  let foundMenu = false;
  let foundButton = false;
  for (let attempt = 1; attempt <= 3 && !chooser; attempt++) {
    // The entry is in the design panel's model menu (the button named after the current file).
    const menu = await findSettledWidget(page, /^elastic_transport\.toml$/);
    if (!menu) continue;
    foundMenu = true;
    // Open the menu only when it is closed (a click on the menu button toggles it).
    if (!(await findWidget(page, /^Load model file/, 'Button', 0))) {
      await clickWidget(page, canvasBox, menu);
    }
    const button = await findSettledWidget(page, /^Load model file/, 'Button');
    if (!button) continue;
    foundButton = true;
    const choosing = page.waitForEvent('filechooser', { timeout: attempt < 3 ? 10000 : 30000 });
    await clickWidget(page, canvasBox, button);
    try {
      chooser = await choosing;
    } catch (e) {
      lastError = String(e).split('\n')[0];
      const shot = path.join(OUT_DIR, `load-model-try-${attempt}.png`);
      fs.writeFileSync(shot, await page.screenshot());
      console.log(`  try ${attempt}: no file chooser yet (${lastError}); clicked [${button.x0},${button.y0} .. ${button.x1},${button.y1}]; screenshot ${shot}`);
      await page.keyboard.press('Escape');
      await sleep(500);
    }
  }
  if (!check(foundMenu, 'found the model menu (elastic_transport.toml)')) return;
  if (!check(foundButton, 'found the "Load model file…" button')) return;
  if (!check(Boolean(chooser), `"Load model file…" opened a file chooser${chooser ? '' : ` (${lastError})`}`)) return;
  await chooser.setFiles(MODEL_FILE);
  // The model menu takes the file's name; the panel and the status line show the model's name.
  const file = await findWidget(page, /elastic_transport_derivatives\.toml/, null, 30000);
  const named = await findWidget(page, /stability-derivative model/i, null, 5000);
  console.log(`after the upload: ${file ? JSON.stringify(file.label) : 'no widget names the file'}; ` +
    `${named ? JSON.stringify(named.label) : 'no widget names the model'}`);
  check(Boolean(file) && Boolean(named),
    'the app shows the uploaded model (elastic_transport_derivatives.toml, "…stability-derivative model…")');
  let d;
  const until = Date.now() + 30000;
  for (;;) {
    await sleep(750);
    const s = await page.screenshot();
    d = diff(before, decodePng(s), region);
    if ((d.fraction > 0.002 && d.changed > 150) || Date.now() > until) {
      fs.writeFileSync(path.join(OUT_DIR, 'model-loaded.png'), s);
      break;
    }
  }
  console.log(`after the upload: ${d.changed} pixels changed in the root-locus region (${(100 * d.fraction).toFixed(2)}%)`);
  check(d.fraction > 0.002 && d.changed > 150, 'the uploaded model changed the root-locus view');
}

/// The right edge of the design panel (CSS px in the canvas): the right-most edge of the
/// sliders and of the widgets on their rows, or 0 without sliders.
function designPanelRight(widgets, canvasBox) {
  const sliders = widgets.filter((w) => w.role === 'Slider' && w.x0 < canvasBox.width / 2);
  if (sliders.length === 0) return 0;
  let right = 0;
  for (const s of sliders) {
    right = Math.max(right, s.x1);
    for (const w of widgets) {
      const sameRow = w.y0 < s.y1 && w.y1 > s.y0;
      if (sameRow && w.x0 >= s.x1 - 1 && w.x0 < s.x1 + 200) right = Math.max(right, w.x1);
    }
  }
  return right + 8;
}

function rlocusRegion(widgets, k22, canvasBox, img) {
  const env = process.env.AEROSERVO_RLOCUS_REGION;
  if (env) {
    const [x0, y0, x1, y1] = env.split(',').map(Number);
    return { x0, y0, x1, y1 };
  }
  const panelRight = designPanelRight(widgets, canvasBox);
  const inViews = widgets.filter((w) => w.role === 'Label' && w.x0 >= panelRight - 8);
  // The k22 locus is titled "… locus vs k22 …"; its plot reaches to the next locus title to the
  // right and below (or the canvas edge).
  const title = inViews.find((w) => /locus\s+(vs\.?|versus)\s+k\s*_?22/i.test(w.label)) ||
    inViews.find((w) => /root[\s-]*loc(us|i)/i.test(w.label));
  if (title) {
    const others = inViews.filter((w) => w !== title && /locus|loci/i.test(w.label));
    let x1 = img.width, y1 = img.height;
    for (const o of others) {
      const sameRow = Math.abs(o.y0 - title.y0) < 20;
      const sameColumn = Math.abs(o.x0 - title.x0) < 40;
      if (sameRow && o.x0 > title.x0 + 20) x1 = Math.min(x1, o.x0 - 4);
      if (sameColumn && o.y0 > title.y1) y1 = Math.min(y1, o.y0 - 4);
    }
    console.log(`root-locus view: under ${JSON.stringify(title.label)}`);
    return { x0: title.x0 - 8, y0: title.y1, x1, y1 };
  }
  console.log('no root-locus title found: using everything right of the design panel');
  return { x0: Math.max(panelRight, k22.x1 + 8), y0: 0, x1: img.width, y1: img.height };
}

function dumpConsole(lines, errors) {
  for (const l of lines.slice(-40)) console.log(`  console ${l}`);
  for (const e of errors) console.log(`  page error: ${e}`);
}

function finish(requests, foreign, consoleLines, pageErrors) {
  const backend = consoleLines.filter((l) => /webgpu|webgl|adapter|wgpu/i.test(l)).slice(0, 6);
  for (const l of backend) console.log(`  console ${l}`);
  console.log(`requests: ${requests.length}, all to the loopback server: ${requests.map((u) => u.replace(/^https?:\/\/[^/]+/, '')).join(' ')}`);
  check(foreign.length === 0, `no request left the machine${foreign.length ? ': ' + foreign.join(' ') : ''}`);
  check(failedResponses.length === 0, `no request failed (no 404: favicon included)${failedResponses.length ? ': ' + failedResponses.join(' ') : ''}`);
  check(pageErrors.length === 0, `no uncaught page errors${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
  if (failures.length) dumpConsole(consoleLines, []);
}

main()
  .catch((e) => {
    console.error(e);
    failures.push(String(e));
  })
  .finally(() => {
    console.log(failures.length ? `browser test FAILED (${failures.length})` : 'browser test passed');
    process.exit(failures.length ? 1 : 0);
  });
