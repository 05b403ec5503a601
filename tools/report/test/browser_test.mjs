// Browser test of detumble's report.html in headless Chromium (Debian's package, driven by
// playwright-core). It runs a short scenario with --report, then checks in the real browser:
//   * the page loads with zero console errors and requests nothing but the file itself;
//   * at two times the target is drawn (a count of its colour's pixels) and its marked corner
//     sits where the recorded attitude puts it (projected with the page's camera), and the two
//     attitudes differ by the recorded rotation (the other time's attitude misses by far);
//   * the scrubber (mouse and keyboard) and #t= move the HUD time;
//   * the figures are present, drawn, show values on hover that match timeseries.csv, and a
//     click on a figure moves the replay there;
//   * the paper's page (detumble paper, 10 s runs) replays its four runs, opens #run=NAME&t=
//     and shows Table 5, the claims and the comparison figures.
// Screenshots go to the output folder (CI artefacts).
//
// usage: node tools/report/test/browser_test.mjs --detumble target/debug/detumble --out DIR
//        [--report FILE.html --csv timeseries.csv [--paper PAPER.html]]  (existing reports)
//        [--chromium /usr/bin/chromium]

import { chromium } from 'playwright-core';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, mkdirSync, readFileSync, writeFileSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { decodePng } from './png.mjs';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith('--') ? [...acc, [a.slice(2), all[i + 1]]] : acc), []),
);
const out = resolve(args.out || 'out/report-test');
mkdirSync(out, { recursive: true });
const executablePath = args.chromium || '/usr/bin/chromium';

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
}

// ---- the report under test
let reportPath = args.report;
let csvPath = args.csv;
if (!reportPath) {
  const bin = resolve(args.detumble || 'target/debug/detumble');
  const runDir = join(out, 'run');
  // 10 s with the approach shortened to 2 s: the tips touch at about 1.3 s, so the force
  // arrows and the HUD forces are exercised; the target turns at about 20 deg/s; the time series as
  // CSV (--timeseries csv: every record_dt, full precision) for the hover check
  execFileSync(
    bin,
    ['run', 'sim2_ppasmc', '--set', 'duration=10', '--set', 'effector.schedule=[0.0, 2.0]', '--report', '--no-plots', '--timeseries', 'csv', '--out', runDir],
    { stdio: ['ignore', 'inherit', 'inherit'] },
  );
  reportPath = join(runDir, 'sim2_ppasmc', 'report.html');
  csvPath = join(runDir, 'sim2_ppasmc', 'timeseries.csv');
}
// the paper's page: four runs (10 s each here), Table 5, the claims; exit code 1 (claims not
// met in 10 s) is expected
let paperPath = args.paper;
if (!paperPath && !args.report) {
  const bin = resolve(args.detumble || 'target/debug/detumble');
  const paperDir = join(out, 'paper');
  try {
    execFileSync(
      bin,
      ['paper', '--set', 'duration=10', '--set', 'effector.schedule=[0.0, 2.0]', '--no-plots', '--out', paperDir],
      { stdio: ['ignore', 'ignore', 'inherit'] },
    );
  } catch (e) {
    if (e.status !== 1) throw e;
  }
  paperPath = join(paperDir, 'report.html');
}
const html = readFileSync(reportPath, 'utf8');
console.log(`report: ${reportPath} (${(statSync(reportPath).size / 1e6).toFixed(2)} MB)`);

// ---- independent decoding of the embedded data (not the page's code)
const metaText = html.match(/<script type="application\/json" id="detumble-meta">([\s\S]*?)<\/script>/)[1];
const meta = JSON.parse(metaText.replace(/<\\\//g, '</'));
const run = meta.runs[0];
const blob = html.match(new RegExp(`<script type="application/octet-stream" id="${run.data_id}">([^<]*)</script>`))[1];
const bytes = Buffer.from(blob.trim(), 'base64');
const L = run.layout;
check(bytes.length === run.frames * L.frame_len * 4, `frames blob holds ${run.frames} frames of ${L.frame_len} f32`);
const f32 = (frame, k) => bytes.readFloatLE(4 * (frame * L.frame_len + k));
const frameT = (i) => f32(i, L.t);

// ---- static: nothing to fetch in the file
const urls = [...html.matchAll(/https?:\/\/[^\s"'<>)]+/g)].map((m) => m[0]);
check(
  urls.every((u) => u.startsWith('http://www.w3.org/')),
  `the only URLs in the file are XML namespace names (${[...new Set(urls)].join(', ') || 'none'})`,
);
check(!/<(script|img|link|iframe)[^>]+(src|href)=/i.test(html), 'no element with src/href');

// ---- the browser
const profile = mkdtempSync(join(tmpdir(), 'detumble-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath,
  headless: true,
  viewport: { width: 1200, height: 900 },
  deviceScaleFactor: 1,
  args: [
    '--enable-unsafe-swiftshader',
    '--use-angle=swiftshader',
    '--no-sandbox',
    '--disable-background-networking',
    '--disable-component-update',
    '--disable-sync',
    '--no-first-run',
    '--disable-quic',
  ],
});
const page = context.pages()[0] || (await context.newPage());
const consoleErrors = [];
const requests = [];
page.on('console', (m) => {
  if (m.type() === 'error') consoleErrors.push(m.text());
});
page.on('pageerror', (e) => consoleErrors.push(String(e)));
context.on('request', (r) => requests.push(r.url()));
const fileUrl = pathToFileURL(resolve(reportPath)).href;
const allowed = new Set([fileUrl]);

async function load(hash = '') {
  await page.goto(fileUrl + hash, { waitUntil: 'load' });
  await page.waitForFunction(() => window.detumble && window.detumble.ready, null, { timeout: 60000 });
}
const hudTime = async () => Number(await page.locator('#hud-t').textContent());
// two animation frames: the page has drawn what was set
const settle = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

try {
  await load();
  check(true, 'page loaded, viewer ready');

  // ---- screenshots at two recorded frames
  const r3 = (v) => [v[0], v[1], v[2]];
  const rotate = (q, v) => {
    // q = [x y z w]: v' = v + 2w (u x v) + 2 u x (u x v)
    const [x, y, z, w] = q;
    const cx = y * v[2] - z * v[1];
    const cy = z * v[0] - x * v[2];
    const cz = x * v[1] - y * v[0];
    return [
      v[0] + 2 * (w * cx + y * cz - z * cy),
      v[1] + 2 * (w * cy + z * cx - x * cz),
      v[2] + 2 * (w * cz + x * cy - y * cx),
    ];
  };
  const pose = (i) => ({
    p: r3([0, 1, 2].map((k) => f32(i, L.target + k))),
    q: [3, 4, 5, 6].map((k) => f32(i, L.target + k)),
  });
  const project = (cam, w) => {
    const mul = (m, v) => [0, 1, 2, 3].map((r) => m[r] * v[0] + m[4 + r] * v[1] + m[8 + r] * v[2] + m[12 + r] * v[3]);
    const c = mul(cam.projection, mul(cam.view, [...w, 1]));
    return [((c[0] / c[3] + 1) / 2) * cam.rect.width, ((1 - c[1] / c[3]) / 2) * cam.rect.height];
  };
  const hsv = (r, g, b) => {
    const mx = Math.max(r, g, b);
    const mn = Math.min(r, g, b);
    const d = mx - mn;
    let h = 0;
    if (d > 0) {
      if (mx === r) h = 60 * (((g - b) / d) % 6);
      else if (mx === g) h = 60 * ((b - r) / d + 2);
      else h = 60 * ((r - g) / d + 4);
    }
    return [(h + 360) % 360, mx > 0 ? d / mx : 0, mx / 255];
  };
  // the target's colour 0xe6b422 has hue 45 deg; lighting scales it (white lights) but keeps the hue
  const TARGET_HUE = 45;
  const MIN_TARGET_PIXELS = 800;
  // the corner marker is a sphere drawn over everything: its pixel centroid is the projected
  // centre to within antialiased edges and perspective (both well under a pixel at this
  // size), so 3 px is a generous tolerance; a wrong attitude moves it by tens of pixels
  const TOL_PX = 3;
  async function shot(i, name) {
    const t = frameT(i);
    await page.evaluate((tt) => window.detumble.setTime(tt), t);
    await settle();
    const cam = await page.evaluate(() => window.detumble.camera());
    // the HUD and legend lie over the canvas (the legend has swatches of the colours counted)
    const overlays = await page.evaluate(() =>
      ['hud', 'legend'].map((id) => {
        const r = document.getElementById(id).getBoundingClientRect();
        const c = document.getElementById('view3d').getBoundingClientRect();
        return [r.left - c.left, r.top - c.top, r.right - c.left, r.bottom - c.top];
      }),
    );
    const covered = (x, y) => overlays.some(([a, b, c, d]) => x >= a && x <= c && y >= b && y <= d);
    const png = await page.locator('#view3d').screenshot();
    writeFileSync(join(out, name), png);
    const img = decodePng(png);
    let target = 0;
    let mx = 0;
    let my = 0;
    let mn = 0;
    for (let y = 0; y < img.height; y++) {
      for (let x = 0; x < img.width; x++) {
        if (covered(x, y)) continue;
        const o = 4 * (y * img.width + x);
        const [r, g, b] = [img.rgba[o], img.rgba[o + 1], img.rgba[o + 2]];
        const [h, s, v] = hsv(r, g, b);
        if (Math.abs(h - TARGET_HUE) < 10 && s > 0.45 && v > 0.2) target += 1;
        if (r > 170 && b > 170 && g < 80) {
          mx += x;
          my += y;
          mn += 1;
        }
      }
    }
    // scale of CSS pixels to image pixels (deviceScaleFactor 1: 1)
    const sx = img.width / cam.rect.width;
    return { t, i, cam, target, marker: mn > 0 ? [mx / mn / sx, my / mn / sx] : null, markerPixels: mn, size: [img.width, img.height] };
  }
  const corner = run.scene.target.marker;
  const worldCorner = (i) => {
    const { p, q } = pose(i);
    const c = rotate(q, corner);
    return [p[0] + c[0], p[1] + c[1], p[2] + c[2]];
  };
  const angleBetween = (i, j) => {
    const a = pose(i).q;
    const b = pose(j).q;
    const dot = Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    return (2 * Math.acos(Math.min(1, dot)) * 180) / Math.PI;
  };
  const i1 = Math.round(0.3 * (run.frames - 1));
  const i2 = Math.round(0.55 * (run.frames - 1));
  const s1 = await shot(i1, 'replay_t1.png');
  const s2 = await shot(i2, 'replay_t2.png');
  const angle = angleBetween(i1, i2);
  console.log(`frames ${i1} (t = ${s1.t.toFixed(2)} s) and ${i2} (t = ${s2.t.toFixed(2)} s): recorded rotation ${angle.toFixed(1)} deg`);
  check(angle > 20, `the recorded attitudes differ enough to test (${angle.toFixed(1)} deg > 20 deg)`);
  for (const [s, other] of [
    [s1, s2],
    [s2, s1],
  ]) {
    check(s.target > MIN_TARGET_PIXELS, `t = ${s.t.toFixed(2)} s: target drawn (${s.target} pixels of its colour > ${MIN_TARGET_PIXELS})`);
    check(s.marker !== null, `t = ${s.t.toFixed(2)} s: marked corner visible (${s.markerPixels} pixels)`);
    if (!s.marker) continue;
    const want = project(s.cam, worldCorner(s.i));
    const wrong = project(s.cam, worldCorner(other.i));
    const err = Math.hypot(s.marker[0] - want[0], s.marker[1] - want[1]);
    console.log(`     marker drawn at (${s.marker.map((v) => v.toFixed(1)).join(', ')}), predicted (${want.map((v) => v.toFixed(1)).join(', ')}) px`);
    const errWrong = Math.hypot(s.marker[0] - wrong[0], s.marker[1] - wrong[1]);
    check(err < TOL_PX, `t = ${s.t.toFixed(2)} s: corner drawn at the recorded attitude (${err.toFixed(2)} px < ${TOL_PX} px)`);
    check(errWrong > 5 * TOL_PX, `t = ${s.t.toFixed(2)} s: the other time's attitude would miss it (${errWrong.toFixed(1)} px > ${5 * TOL_PX} px)`);
  }

  // ---- HUD: t, |omega| and the hand forces of the frame shown
  {
    await page.evaluate((tt) => window.detumble.setTime(tt), s2.t);
    await settle();
    const w = Math.hypot(f32(i2, L.omega), f32(i2, L.omega + 1), f32(i2, L.omega + 2)) * (180 / Math.PI);
    const hudW = Number(await page.locator('#hud-omega').textContent());
    check(Math.abs(hudW - w) < 1.5e-3, `HUD |omega| = ${hudW} deg/s is the frame's ${w.toFixed(4)} (to its 3 decimals)`);
    let fn1 = 0;
    for (let k = 0; k < 3; k++) fn1 += f32(i2, L.tips + 4 * k + 3);
    const hudF = Number(await page.locator('#hud-fn1').textContent());
    check(Math.abs(hudF - fn1) < 1.5e-3, `HUD F_n hand 1 = ${hudF} N is the frame's ${fn1.toFixed(4)} N`);
    check(fn1 > 0, `hand 1 in contact at t = ${s2.t.toFixed(2)} s (F_n ${fn1.toFixed(3)} N > 0)`);
  }

  // ---- scrubber: a click at 3/4 of its track, then one arrow key (one recorded frame)
  {
    const tEnd = frameT(run.frames - 1);
    const t0 = frameT(0);
    const box = await page.locator('#scrub').boundingBox();
    await page.mouse.click(box.x + 0.75 * box.width, box.y + box.height / 2);
    await settle();
    const t = await hudTime();
    const want = t0 + 0.75 * (tEnd - t0);
    // the thumb (about 16 px) makes the click land within its width of the exact fraction
    const tol = (20 / box.width) * (tEnd - t0);
    check(Math.abs(t - want) < tol, `scrubber click at 3/4: HUD t = ${t} s (expected ${want.toFixed(2)} +- ${tol.toFixed(2)} s)`);
    await page.locator('#scrub').focus();
    await page.keyboard.press('ArrowRight');
    await settle();
    const t2 = await hudTime();
    const step = 1 / run.rate;
    check(Math.abs(t2 - t - step) < 0.011, `scrubber arrow key: HUD t ${t} -> ${t2} s (one frame, ${step} s)`);
  }

  // ---- #t= on load and on change
  {
    const want = Number(frameT(Math.round(0.8 * (run.frames - 1))).toFixed(2));
    await load(`#t=${want}`);
    check(Math.abs((await hudTime()) - want) < 0.006, `report.html#t=${want} opens at HUD t = ${await hudTime()} s`);
    const want2 = Number(frameT(Math.round(0.2 * (run.frames - 1))).toFixed(2));
    await page.evaluate((h) => {
      location.hash = h;
    }, `#t=${want2}`);
    await page.waitForFunction((w) => Math.abs(Number(document.getElementById('hud-t').textContent) - w) < 0.006, want2, {
      timeout: 10000,
    });
    check(true, `changing the hash to #t=${want2} moves the HUD time`);
  }

  // ---- play / speed / follow
  {
    await page.selectOption('#speed', '5');
    const before = await hudTime();
    await page.click('#play');
    await page.waitForFunction((b) => Number(document.getElementById('hud-t').textContent) > b + 0.2, before, { timeout: 20000 });
    await page.click('#play');
    check(true, `play advances the HUD time from ${before} s`);
    await page.check('#follow');
    await settle();
    const cam = await page.evaluate(() => window.detumble.camera());
    const tt = await page.evaluate(() => window.detumble.time());
    const fi = (() => {
      let k = 0;
      while (k + 1 < run.frames && frameT(k + 1) <= tt) k += 1;
      return k;
    })();
    const c = project(cam, pose(fi).p);
    const dist = Math.hypot(c[0] - cam.rect.width / 2, c[1] - cam.rect.height / 2);
    // interpolation within one frame moves the target by < 1 cm: well under 2 px here
    check(dist < 2, `follow the target: target centre at the view centre (${dist.toFixed(2)} px)`);
    await page.uncheck('#follow');
  }

  // ---- figures
  {
    const n = await page.locator('#figure-list .figure canvas').count();
    check(n === meta.figures.length && n >= 9, `${n} figures present (meta lists ${meta.figures.length})`);
    const inked = await page.evaluate(() =>
      [...document.querySelectorAll('#figure-list canvas')].map((c) => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let k = 0;
        for (let i = 3; i < d.length; i += 4) if (d[i] > 0) k += 1;
        return k;
      }),
    );
    check(inked.every((k) => k > 2000), `every figure is drawn (${Math.min(...inked)} inked pixels at least)`);
    // hover the first figure (omega, world) and compare the tooltip with timeseries.csv
    const canvas = page.locator('#figure-list .figure canvas').first();
    await canvas.scrollIntoViewIfNeeded();
    const box = await canvas.boundingBox();
    await page.mouse.move(box.x + 0.5 * box.width, box.y + 0.5 * box.height);
    const tipText = await page.locator('#figure-list .figure .tip').first().textContent();
    const th = Number(tipText.match(/time = ([-0-9.e]+)/)[1]);
    const oy = Number(tipText.match(/omega_y: ([-0-9.e]+)/)[1]);
    const csv = readFileSync(csvPath, 'utf8').trim().split('\n');
    const head = csv[0].split(',');
    const ti = head.indexOf('t [s]');
    const yi = head.indexOf('omega_y [deg/s]');
    const rows = csv.slice(1).map((l) => l.split(',').map(Number));
    let best = rows[0];
    for (const r of rows) if (Math.abs(r[ti] - th) < Math.abs(best[ti] - th)) best = r;
    // the tooltip prints four significant digits of the nearest sample
    const rel = Math.abs(oy - best[yi]) / Math.max(Math.abs(best[yi]), 1e-9);
    check(rel < 1e-3, `hover at t = ${th} s shows omega_y = ${oy} deg/s, timeseries.csv has ${best[yi].toPrecision(6)}`);
    await page.mouse.click(box.x + 0.5 * box.width, box.y + 0.5 * box.height);
    await settle();
    const t = await hudTime();
    check(Math.abs(t - th) < 0.011 + 1 / run.rate, `a click on the figure moves the replay to t = ${t} s (hovered ${th} s)`);
    await page.locator('#figure-list').screenshot({ path: join(out, 'figures.png') });
  }

  await page.evaluate(() => window.scrollTo(0, 0));
  await page.evaluate((tt) => window.detumble.setTime(tt), s2.t);
  await settle();
  await page.screenshot({ path: join(out, 'report.png') });
  await page.locator('#viewer').screenshot({ path: join(out, 'viewer.png') });

  // ---- the paper's page
  if (paperPath) {
    const paperUrl = pathToFileURL(resolve(paperPath)).href;
    allowed.add(paperUrl);
    const pmeta = JSON.parse(
      readFileSync(paperPath, 'utf8')
        .match(/<script type="application\/json" id="detumble-meta">([\s\S]*?)<\/script>/)[1]
        .replace(/<\\\//g, '</'),
    );
    const names = pmeta.runs.map((r) => r.name);
    await page.goto(`${paperUrl}#run=${names[1]}&t=5`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.detumble && window.detumble.ready, null, { timeout: 60000 });
    check(names.length === 4, `paper page: four runs to replay (${names.join(', ')})`);
    const options = await page.locator('#run option').allTextContents();
    check(options.join() === names.join(), 'paper page: the run selector lists them');
    check(
      (await page.locator('#hud-run').textContent()) === names[1] && Math.abs((await hudTime()) - 5) < 0.006,
      `paper page: #run=${names[1]}&t=5 opens that run at t = 5 s`,
    );
    await page.selectOption('#run', '2');
    await settle();
    check((await page.locator('#hud-run').textContent()) === names[2], `paper page: selecting ${names[2]} replays it`);
    const headings = await page.locator('section.table h2').allTextContents();
    check(headings.some((h) => h.startsWith('Table 5')) && headings.some((h) => h.includes('claims')), `paper page: tables ${headings.join(' | ')}`);
    const rows = await page.locator('section.table tbody tr').count();
    check(rows > 20, `paper page: ${rows} table rows`);
    const nf = await page.locator('#figure-list .figure canvas').count();
    check(nf === pmeta.figures.length && nf >= 12, `paper page: ${nf} figures (Figs. 15-22 counterparts)`);
    await page.screenshot({ path: join(out, 'paper.png'), fullPage: false });
  }
} catch (e) {
  check(false, `exception: ${e.stack || e}`);
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
}

check(consoleErrors.length === 0, `no console errors${consoleErrors.length ? ': ' + consoleErrors.join(' | ') : ''}`);
const others = requests.filter((u) => !allowed.has(u.split('#')[0]));
check(
  requests.length > 0 && others.length === 0,
  `no request but the file itself (${requests.length} requests${others.length ? '; others: ' + others.join(', ') : ''})`,
);
console.log(`screenshots in ${out}`);
console.log(failures === 0 ? 'browser test passed' : `browser test FAILED (${failures} checks)`);
process.exit(failures === 0 ? 0 : 1);
