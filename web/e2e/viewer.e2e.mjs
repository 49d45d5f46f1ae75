// End-to-end test of the viewer in headless Chromium (Debian's /usr/bin/chromium, driven
// by playwright-core) against a running armplan server:
//
//   node web/e2e/viewer.e2e.mjs http://127.0.0.1:8080     (or ARMPLAN_URL=...)
//
// Loads the page, loads the paper scene and waits for its roadmap, shows the roadmap,
// checks the page's FK against POST /v1/fk, plans the paper query, checks that the path is
// drawn and the animation runs (and pauses, and scrubs), saves a screenshot to
// docs/viewer.png (SCREENSHOT overrides), opens a scene by id that only the service knows
// and checks that its obstacles are drawn, loads a Panda scene and checks that the arm is
// drawn from its model (GET /v1/scenes/{id}/robot) with the service's FK and turns with a
// joint slider on the canvas, and checks that API errors are shown with their
// code, that the plan result and the error panel fit a 1400 x 900 screen, that a failed
// Open clears the previous scene, and that every entry of the Example menu loads. Every
// request the page makes must go to the server's origin (the page works offline). Ends with "N passed, N failed"; exit status 1 on any failure.
import { chromium } from 'playwright-core';
import { mkdtempSync, mkdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const base = (process.argv[2] || process.env.ARMPLAN_URL || '').replace(/\/$/, '');
if (!base) {
  console.error('usage: node viewer.e2e.mjs URL   (or ARMPLAN_URL=URL)');
  process.exit(2);
}
const screenshotPath = process.env.SCREENSHOT || join(here, '..', '..', 'docs', 'viewer.png');
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
const BUILD_TIMEOUT_MS = Number(process.env.E2E_BUILD_TIMEOUT_MS || 180000);
const PAPER_START = [1.11, 1.23, -0.13, -4.07, 0];
// The screen the page must fit: the plan result and the errors without scrolling.
const VIEWPORT = { width: 1400, height: 900 };

const t0 = Date.now();
let passed = 0;
let failed = 0;
const log = (...a) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)}s]`, ...a);

function check(name, ok, detail = '') {
  if (ok) {
    passed++;
    log(`ok   ${name}${detail ? ` (${detail})` : ''}`);
  } else {
    failed++;
    log(`FAIL ${name}${detail ? `: ${detail}` : ''}`);
  }
  return ok;
}

class Abort extends Error {}
function must(name, ok, detail) {
  if (!check(name, ok, detail)) throw new Abort(name);
}

const userDataDir = mkdtempSync(join(tmpdir(), 'armplan-e2e-'));
const context = await chromium.launchPersistentContext(userDataDir, {
  executablePath,
  headless: true,
  viewport: VIEWPORT,
  args: [
    '--headless',
    '--no-sandbox',
    '--disable-gpu',
    '--disable-background-networking',
    '--disable-component-update',
    '--disable-sync',
    '--disable-quic',
    '--no-first-run',
    // WebGL without a GPU: Chromium's software renderer, which it no longer falls back to
    // on its own.
    '--enable-unsafe-swiftshader',
    '--use-angle=swiftshader',
  ],
});

const origin = new URL(base).origin;
const foreign = [];
const pageErrors = [];
const consoleErrors = [];

try {
  const page = context.pages()[0] || (await context.newPage());
  page.setDefaultTimeout(30000);
  page.on('request', (r) => {
    const u = r.url();
    if (!u.startsWith(origin) && !u.startsWith('data:') && !u.startsWith('blob:')) foreign.push(u);
  });
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => {
    if (m.type() === 'error') consoleErrors.push(m.text());
  });
  const state = () => page.evaluate(() => window.__armplan.state());
  // Polled from here (the page's CSP forbids the string evaluation of waitForFunction).
  const waitState = async (pred, timeout = 30000, what = 'state') => {
    const end = Date.now() + timeout;
    for (;;) {
      const s = await state();
      if (pred(s)) return s;
      if (Date.now() > end) throw new Error(`timed out after ${timeout} ms waiting for ${what}: ${JSON.stringify(s)}`);
      await new Promise((r) => setTimeout(r, 100));
    }
  };

  // ---- the page ----
  const res = await page.goto(`${base}/`, { waitUntil: 'load' });
  must('GET / answers 200 html', res.status() === 200 && /^text\/html/.test(res.headers()['content-type'] || ''), `${res.status()} ${res.headers()['content-type']}`);
  check('GET / is no-cache', res.headers()['cache-control'] === 'no-cache', res.headers()['cache-control']);
  await page.waitForFunction(() => !!window.__armplan, null, { timeout: 10000 });
  let s = await state();
  check('WebGL renders', s.webgl && s.framesRendered > 0, `webgl=${s.webgl} frames=${s.framesRendered}`);
  const assetRes = await page.evaluate(async () => {
    const src = document.querySelector('script[type=module]').src;
    const r = await fetch(src);
    return { type: r.headers.get('content-type'), cache: r.headers.get('cache-control') };
  });
  check('the bundle is javascript, immutable', /^text\/javascript/.test(assetRes.type) && /immutable/.test(assetRes.cache), `${assetRes.type}; ${assetRes.cache}`);

  // ---- load the paper scene ----
  await page.selectOption('#example', 'plan-paper.json');
  const startText = await page.inputValue('#start-value');
  check('the paper example fills the query', startText.startsWith('1.11'), startText);
  const tLoad = Date.now();
  await page.click('#load-scene');
  await waitState((s) => s.scene.status === 'building' || s.scene.status === 'ready' || s.error, 30000, 'the scene answer');
  s = await state();
  must('the scene is accepted', !s.error && !!s.scene.id, s.error ? `${s.error.code}: ${s.error.detail}` : s.scene.id);
  log(`scene ${s.scene.id.slice(0, 16)}… ${s.scene.status}`);
  await waitState((s) => s.scene.status !== 'building', BUILD_TIMEOUT_MS, 'the build');
  s = await state();
  must('the scene becomes ready', s.scene.status === 'ready', `${s.scene.status} after ${((Date.now() - tLoad) / 1000).toFixed(1)} s`);
  check('stats are shown', s.scene.stats && s.scene.stats.points > 0 && (await page.locator('#scene-stats tr').count()) > 5, `${s.scene.stats.points} points, ${s.scene.stats.nodes} nodes, ${s.scene.stats.components} components`);
  check('the obstacle and the arm are drawn', s.drawn.obstacles === 1 && s.drawn.links === 5, JSON.stringify(s.drawn));

  // ---- the roadmap ----
  await page.check('#show-roadmap');
  await waitState((s) => s.roadmap || s.error, 60000, 'the roadmap');
  s = await state();
  check('the roadmap is drawn', s.roadmap && s.drawn.roadmapPoints > 0 && s.drawn.roadmapEdges > 0, s.roadmap ? `${s.roadmap.points} points, ${s.roadmap.edges} edges` : JSON.stringify(s.error));

  // ---- the page's FK against the service's ----
  const fk = await page.evaluate(async (q) => {
    const r = await fetch('/v1/fk', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ robot: 'pi-5dof', joints: q }) });
    const body = await r.json();
    const mine = window.__armplan.fk(q, 'pi-5dof');
    let err = 0;
    body.frames.forEach((f, k) => f.origin.forEach((v, i) => { err = Math.max(err, Math.abs(v - mine[k].origin[i])); }));
    return { err, frames: body.frames.length, mine: mine.length };
  }, PAPER_START);
  check('page FK equals POST /v1/fk', fk.frames === fk.mine && fk.err < 1e-6, `max error ${fk.err.toExponential(2)} over ${fk.frames} frames`);

  // ---- plan the paper query ----
  await page.uncheck('#show-roadmap'); // a clearer screenshot
  await page.click('#plan-btn');
  await waitState((s) => s.plan || s.error, 60000, 'the plan');
  s = await state();
  must('the paper query is planned', s.plan && s.plan.status === 'found', s.plan ? `${s.plan.status}, ${s.plan.waypoints} waypoints, cache ${s.plan.cache}` : JSON.stringify(s.error));
  check('the path is drawn', s.drawn.waypoints === s.plan.waypoints && s.drawn.tracePoints > s.plan.waypoints, `${s.drawn.waypoints} waypoints, ${s.drawn.tracePoints} trace points`);
  check('the result is shown', (await page.locator('#plan-result tr').count()) >= 10 && /found/.test(await page.textContent('#plan-status')), await page.textContent('#plan-status'));
  const aboveFold = async (sel) => {
    const b = await page.locator(sel).boundingBox();
    return { ok: !!b && b.y >= 0 && b.y + b.height <= VIEWPORT.height, detail: b ? `${sel} ends at y = ${Math.round(b.y + b.height)} of ${VIEWPORT.height}` : `${sel} not laid out` };
  };
  let fold = await aboveFold('#plan-result');
  check('the plan result is above the fold', fold.ok, fold.detail);
  const wp = await page.evaluate(() => {
    // each waypoint's position (the service's FK) against the page's FK of its joints
    const h = window.__armplan;
    let err = 0;
    for (const w of h.waypoints()) {
      const o = h.origins(w.joints);
      o[o.length - 1].forEach((v, i) => { err = Math.max(err, Math.abs(v - w.position[i])); });
    }
    return err;
  });
  check('page FK of every waypoint equals its position', wp < 1e-6, `max error ${wp.toExponential(2)}`);

  // ---- the animation runs ----
  const anim = async () => { const x = await state(); return { ...x.animation, frames: x.framesRendered }; };
  const a1 = await anim();
  await page.waitForTimeout(600);
  const a2 = await anim();
  const fps = ((a2.frames - a1.frames) / 0.6).toFixed(0);
  check('the animation plays', a1.playing && a2.playing && a1.duration > 0, `duration ${a1.duration.toFixed(2)} s, about ${fps} frames/s`);
  check('animation time advances', a2.time !== a1.time && (a2.time > a1.time || a2.time < 0.7), `${a1.time.toFixed(3)} -> ${a2.time.toFixed(3)} s`);
  check('the arm moves', JSON.stringify(a1.pose) !== JSON.stringify(a2.pose));

  await page.click('#play'); // pause
  const p1 = (await state()).animation;
  await page.waitForTimeout(300);
  const p2 = (await state()).animation;
  check('pause stops the time', !p1.playing && p1.time === p2.time, `${p1.time.toFixed(3)} = ${p2.time.toFixed(3)}`);

  await page.$eval('#scrub', (el) => { el.value = '450'; el.dispatchEvent(new Event('input', { bubbles: true })); });
  const sc = (await state()).animation;
  check('the scrubber sets the time', Math.abs(sc.time - 0.45 * sc.duration) < 1e-6, `${sc.time.toFixed(3)} of ${sc.duration.toFixed(3)} s`);

  mkdirSync(dirname(screenshotPath), { recursive: true });
  await page.waitForTimeout(200); // let a frame render the scrubbed pose
  await page.screenshot({ path: screenshotPath });
  log(`screenshot ${screenshotPath}`);

  await page.click('#play');
  const r1 = (await state()).animation;
  await page.waitForTimeout(400);
  const r2 = (await state()).animation;
  check('play resumes', r2.playing && r2.time !== r1.time, `${r1.time.toFixed(3)} -> ${r2.time.toFixed(3)} s`);

  // ---- a scene opened by id is drawn from the service's definition ----
  // Posted behind the page's back, so only the service knows what the scene holds.
  const byIdScene = {
    robot: 'pi-5dof',
    obstacles: [
      { type: 'box', center: [6.5, 15.5, 9], size: [10, 13, 10] },
      { type: 'sphere', center: [-12, 6, 22], radius: 3 },
      { type: 'cylinder', center: [8, -14, 10], radius: 2, height: 16 },
    ],
    roadmap: { samples: 300, seed: 5 },
  };
  const posted = await page.evaluate(async (scene) => {
    const r = await fetch('/v1/scenes', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(scene) });
    return { status: r.status, body: await r.json() };
  }, byIdScene);
  must('a scene is posted behind the page', [200, 202].includes(posted.status) && !!posted.body.scene_id, `${posted.status} ${JSON.stringify(posted.body)}`);
  const byId = posted.body.scene_id;
  await page.fill('#scene-id-input', byId);
  await page.click('#open-scene');
  await waitState((s) => s.scene.id === byId || s.error, 30000, 'the scene opened by id');
  s = await state();
  check('a scene opened by id is drawn from its definition', !s.error && s.scene.known && s.drawn.obstacles === 3 && s.drawn.links === 5, JSON.stringify({ scene: s.scene, drawn: s.drawn, error: s.error }));
  const shown = JSON.parse(await page.inputValue('#scene-json'));
  check('its canonical definition fills the scene JSON', shown.obstacles.length === 3 && shown.roadmap.samples === 300 && shown.roadmap.seed === 5 && shown.roadmap.sheets === 2, JSON.stringify(shown.roadmap));
  await waitState((s) => s.scene.status !== 'building', BUILD_TIMEOUT_MS, 'the build of the scene opened by id');
  s = await state();
  check('the scene opened by id becomes ready', s.scene.status === 'ready' && s.drawn.obstacles === 3, `${s.scene.status}, ${s.drawn.obstacles} obstacles`);

  // ---- a URDF robot is drawn from its model and moves ----
  const pandaScene = { robot: 'panda', obstacles: [{ type: 'box', center: [0.6, 0, -0.02], size: [0.8, 1.2, 0.04] }], roadmap: { samples: 200, seed: 3 } };
  await page.fill('#scene-json', JSON.stringify(pandaScene, null, 2));
  await page.click('#load-scene');
  await waitState((s) => (s.robot && s.robot.kind === 'tree') || s.error, 30000, 'the Panda model');
  s = await state();
  check('the Panda is drawn from its model', !s.error && s.robot.dof === 7 && s.robot.tip === 'panda_link7' && s.drawn.links === 13 && s.drawn.shapes === 59 && s.drawn.obstacles === 1, JSON.stringify({ robot: s.robot, drawn: s.drawn, error: s.error }));
  const pandaQ = [0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.6];
  const pandaFk = await page.evaluate(async (q) => {
    const r = await fetch('/v1/fk', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ robot: 'panda', joints: q }) });
    const body = await r.json();
    const mine = window.__armplan.fk(q);
    let err = 0;
    body.links.forEach((l, k) => l.origin.forEach((v, i) => { err = Math.max(err, Math.abs(v - mine[k].origin[i])); }));
    return { err, links: body.links.length, mine: mine.length };
  }, pandaQ);
  check('page FK of the Panda equals POST /v1/fk links', pandaFk.links === pandaFk.mine && pandaFk.err < 1e-9, `max error ${pandaFk.err.toExponential(2)} over ${pandaFk.links} links`);
  const viewShot = async () => {
    await page.waitForTimeout(200); // a frame renders the pose
    return (await page.locator('#view canvas').screenshot()).toString('base64');
  };
  const setSlider = (i, v) => page.$eval(`#pose-sliders input[data-joint="${i}"]`, (el, v) => { el.value = String(v); el.dispatchEvent(new Event('input', { bubbles: true })); }, v);
  await setSlider(0, 0);
  const shot1 = await viewShot();
  await setSlider(0, 1.5);
  const shot2 = await viewShot();
  s = await state();
  check('a joint slider turns the Panda on the canvas', shot1 !== shot2 && Math.abs(s.animation.pose[0] - 1.5) < 0.01, `pose ${JSON.stringify(s.animation.pose)}`);

  // ---- errors are shown with their code ----
  const badScene = { robot: 'pi-5dof', obstacles: [{ type: 'box', center: [6.5, 15.5, 9], size: [10, -13, 10] }] };
  await page.fill('#scene-json', JSON.stringify(badScene, null, 2));
  await page.click('#load-scene');
  await waitState((s) => s.error, 30000, 'the error');
  s = await state();
  const shownCode = await page.textContent('#error-box .code');
  const shownDetail = await page.textContent('#error-box .detail');
  fold = await aboveFold('#error-box');
  check('the error panel is above the fold', fold.ok, fold.detail);
  check('an invalid obstacle shows its problem', s.error.code === 'invalid_obstacle' && s.error.status === 422 && shownCode === 'invalid_obstacle' && shownDetail.length > 0 && (await page.isVisible('#error-box')), `${shownCode}: ${shownDetail} (${s.error.field || 'no field'})`);

  await page.fill('#scene-json', '{"robot": "pi-5dof", ');
  await page.click('#load-scene');
  await page.waitForFunction(() => document.querySelector('#error-box .code').textContent === 'malformed_json', null, { timeout: 10000 }).catch(() => {});
  check('malformed JSON shows malformed_json', (await page.textContent('#error-box .code')) === 'malformed_json', await page.textContent('#error-box .detail'));

  await page.fill('#scene-id-input', '0123456789abcdef');
  await page.click('#open-scene');
  await page.waitForFunction(() => document.querySelector('#error-box .code').textContent === 'unknown_scene', null, { timeout: 10000 }).catch(() => {});
  check('an unknown scene id shows unknown_scene', (await page.textContent('#error-box .code')) === 'unknown_scene', await page.textContent('#error-box .detail'));
  s = await state();
  check('a failed Open clears the old scene and plan', s.scene.id === null && !s.scene.known && !s.plan && s.drawn.obstacles === 0 && s.drawn.links === 0 && s.drawn.waypoints === 0, JSON.stringify({ scene: s.scene, plan: s.plan, drawn: s.drawn }));
  // ---- every entry of the Example menu loads ----
  const entries = await page.$$eval('#example option', (os) => os.map((o) => o.value).filter(Boolean));
  check('the Example menu offers scenes and plan requests only', entries.length > 0 && !entries.some((n) => /^(fk|ik|response-)/.test(n)), entries.join(' '));
  for (const name of entries) {
    await page.selectOption('#example', name);
    await page.click('#load-scene');
    await waitState((s) => s.scene.status === 'building' || s.scene.status === 'ready' || s.error, 30000, `the answer to ${name}`);
    s = await state();
    check(`example ${name} loads`, !s.error && !!s.scene.id && s.drawn.links > 0, s.error ? `${s.error.code}: ${s.error.detail}` : `${s.scene.status}, ${s.drawn.obstacles} obstacles, ${s.drawn.links} links`);
  }

  check('every request stays on the server (offline)', foreign.length === 0, foreign.slice(0, 3).join(' '));
  check('no page errors', pageErrors.length === 0, pageErrors.slice(0, 3).join(' | '));
  const unexpected = consoleErrors.filter((m) => !/status of (404|422|400)/.test(m));
  check('no console errors but the provoked ones', unexpected.length === 0, unexpected.slice(0, 3).join(' | '));
} catch (e) {
  if (!(e instanceof Abort)) check('no exception', false, e.stack || String(e));
} finally {
  await context.close();
  rmSync(userDataDir, { recursive: true, force: true });
}

console.log(`e2e viewer: ${((Date.now() - t0) / 1000).toFixed(1)} s`);
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
