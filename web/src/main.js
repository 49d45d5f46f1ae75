// armplan viewer: load a scene, watch it build, plan, and play the motion.
import './style.css';
import { api, ApiError } from './api.js';
import { resolveRobot, treeRobot, isUrdfRobot, frames, origins, endEffector } from './kinematics.js';
import { Timeline, densify } from './animation.js';
import { View3D } from './view3d.js';

// The example bodies of the API, embedded at build time (no request needed): the scenes
// and the plan requests (scene + query). FK and IK requests also name a robot, but carry
// no obstacles and are no scenes.
/** Whether `body` is a scene (a robot and its obstacles). */
function isScene(body) {
  return !!body && body.robot !== undefined && Array.isArray(body.obstacles);
}
const EXAMPLE_FILES = import.meta.glob('../../api/examples/*.json', { eager: true, import: 'default' });
const EXAMPLES = Object.entries(EXAMPLE_FILES)
  .map(([path, body]) => ({ name: path.split('/').pop(), body }))
  .filter(({ body }) => isScene(body) || (body && isScene(body.scene) && body.start && body.goal))
  .sort((a, b) => a.name.localeCompare(b.name));
const DEFAULT_EXAMPLE = 'plan-paper.json';
const PAPER_QUERY = { start: [1.11, 1.23, -0.13, -4.07, 0], goal: [1.57, 1.02, -1.82, -1.82, 0] };
const POLL_MS = 400;
const STORE_KEY = 'armplan.scenes';

const $ = (id) => document.getElementById(id);

const view = new View3D($('view'));

const st = {
  scene: null, // the scene JSON the page knows (or null when opened by id only)
  sceneId: null,
  sceneStatus: 'none',
  stats: null,
  robot: null,
  pollTimer: null,
  pollSeq: 0,
  roadmap: null,
  plan: null,
  timeline: null,
  time: 0,
  playing: false,
  lastTick: null,
  error: null,
  errors: 0,
  picking: null,
  busy: 0,
};

// ---------- errors ----------

function showError(e) {
  const err = e instanceof ApiError ? e : new ApiError({ code: 'client_error', title: 'Error', detail: String(e && e.message ? e.message : e) });
  st.error = err;
  st.errors++;
  const box = $('error-box');
  $('errors').hidden = false; // the section shows only while there is an error
  box.hidden = false;
  $('no-error').hidden = true;
  box.querySelector('.code').textContent = err.code;
  box.querySelector('.http').textContent = err.status ? `HTTP ${err.status}${err.path ? ` · ${err.method} ${err.path}` : ''}` : '';
  box.querySelector('.title').textContent = err.title || '';
  box.querySelector('.detail').textContent = err.detail || '';
  const extra = [];
  if (err.field) extra.push(`field: ${err.field}`);
  if (err.retry_after_s !== undefined) extra.push(`retry after ${err.retry_after_s} s`);
  box.querySelector('.field').textContent = extra.join(' · ');
  console.warn('armplan:', err.code, err.detail);
}

function clearError() {
  st.error = null;
  $('error-box').hidden = true;
  $('no-error').hidden = false;
  $('errors').hidden = true;
}
$('error-dismiss').addEventListener('click', clearError);

// ---------- small helpers ----------

function kvTable(el, rows) {
  el.replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement('tr');
    const a = document.createElement('td');
    const b = document.createElement('td');
    a.textContent = k;
    b.textContent = v;
    tr.append(a, b);
    return tr;
  }));
}

function setStatus(el, status, text) {
  el.dataset.status = status;
  el.textContent = text;
}

const fmt = (x, d = 3) => (typeof x === 'number' ? (Number.isInteger(x) ? String(x) : x.toFixed(d)) : String(x));
const fmtVec = (v, d = 3) => v.map((x) => +x.toFixed(d)).join(', ');

function parseNumbers(text, what) {
  const parts = text.trim().replace(/^\[|\]$/g, '').split(/[\s,]+/).filter(Boolean);
  const nums = parts.map(Number);
  if (!parts.length || nums.some((x) => !Number.isFinite(x))) {
    throw new ApiError({ code: 'client_input', title: 'Invalid input', detail: `${what}: expected numbers, got "${text}"` });
  }
  return nums;
}

function rememberScene(id, text) {
  try {
    const m = JSON.parse(localStorage.getItem(STORE_KEY) || '{}');
    delete m[id];
    m[id] = text;
    const keys = Object.keys(m);
    for (const k of keys.slice(0, Math.max(0, keys.length - 20))) delete m[k];
    localStorage.setItem(STORE_KEY, JSON.stringify(m));
  } catch { /* storage may be off; only the id list suffers */ }
  refreshIdList();
}

function knownScene(id) {
  try {
    return JSON.parse(localStorage.getItem(STORE_KEY) || '{}')[id] ?? null;
  } catch {
    return null;
  }
}

function refreshIdList() {
  let ids = [];
  try { ids = Object.keys(JSON.parse(localStorage.getItem(STORE_KEY) || '{}')).reverse(); } catch { /* none */ }
  $('scene-ids').replaceChildren(...ids.map((id) => Object.assign(document.createElement('option'), { value: id })));
}

// ---------- examples ----------

function fillExamples() {
  const sel = $('example');
  sel.append(Object.assign(document.createElement('option'), { value: '', textContent: '(paste JSON below)' }));
  for (const ex of EXAMPLES) {
    const kind = isScene(ex.body) ? 'scene' : 'scene + query';
    sel.append(Object.assign(document.createElement('option'), { value: ex.name, textContent: `${ex.name} (${kind})` }));
  }
  sel.addEventListener('change', () => useExample(sel.value));
}

function useExample(name) {
  const ex = EXAMPLES.find((e) => e.name === name);
  if (!ex) return;
  const scene = isScene(ex.body) ? ex.body : ex.body.scene;
  $('scene-json').value = JSON.stringify(scene, null, 2);
  if (ex.body.start) {
    setEndpoint('start', ex.body.start);
    setEndpoint('goal', ex.body.goal);
    const o = ex.body.options || {};
    if (o.optimize !== undefined) $('opt-optimize').checked = o.optimize;
    if (o.timeout_ms !== undefined) $('opt-timeout').value = o.timeout_ms;
    if (o.step !== undefined) $('opt-step').value = o.step;
  } else {
    defaultEndpoints(scene);
  }
}

/**
 * Start and goal for a scene without a query: the paper's for `pi-5dof`, else the pose
 * nearest zero of `robot` (default: the scene's DH robot). A URDF robot's joints are known
 * only from its model (once the scene is loaded): without `robot`, nothing changes.
 */
function defaultEndpoints(scene, robot = null) {
  if (scene.robot === 'pi-5dof') {
    setEndpoint('start', { joints: PAPER_QUERY.start });
    setEndpoint('goal', { joints: PAPER_QUERY.goal });
    return;
  }
  const arm = robot || (isUrdfRobot(scene.robot) ? null : resolveRobot(scene.robot));
  if (!arm) return;
  const mid = arm.joints.map((j) => +(Math.max(j.min, Math.min(j.max, 0))).toFixed(3));
  setEndpoint('start', { joints: mid });
  setEndpoint('goal', { joints: mid });
}

/** Whether the start and goal fit `robot` (joint vectors of its length, or points). */
function endpointsFit(robot) {
  try {
    return ['start', 'goal'].every((w) => {
      const ep = readEndpoint(w);
      return !ep.joints || ep.joints.length === robot.dof;
    });
  } catch {
    return false;
  }
}

// ---------- endpoints ----------

function setEndpoint(which, ep) {
  if (ep.joints) {
    $(`${which}-mode`).value = 'joints';
    $(`${which}-value`).value = ep.joints.join(', ');
  } else {
    $(`${which}-mode`).value = 'position';
    const extra = [];
    if (ep.phi !== undefined) extra.push(`phi=${ep.phi}`);
    if (ep.elbow) extra.push(`elbow=${ep.elbow}`);
    if (ep.shoulder) extra.push(`shoulder=${ep.shoulder}`);
    $(`${which}-value`).value = [ep.position.join(', '), ...extra].join('; ');
  }
  updateMarkers();
}

/** An endpoint from the form: `joints` or `position` (optionally `; phi=..; elbow=..; shoulder=..`). */
function readEndpoint(which) {
  const mode = $(`${which}-mode`).value;
  const text = $(`${which}-value`).value;
  if (mode === 'joints') return { joints: parseNumbers(text, `${which} joints`) };
  const [pos, ...opts] = text.split(';');
  const p = parseNumbers(pos, `${which} point`);
  if (p.length !== 3) throw new ApiError({ code: 'client_input', title: 'Invalid input', detail: `${which} point: expected x, y, z` });
  const ep = { position: p };
  for (const o of opts) {
    const [k, v] = o.split('=').map((s) => s.trim());
    if (!k) continue;
    if (k === 'phi') ep.phi = parseNumbers(v, `${which} phi`)[0];
    else if (k === 'elbow' || k === 'shoulder') ep[k] = v;
    else throw new ApiError({ code: 'client_input', title: 'Invalid input', detail: `${which}: unknown option ${k}` });
  }
  return ep;
}

function endpointPoint(which) {
  try {
    const ep = readEndpoint(which);
    if (ep.position) return ep.position;
    if (st.robot && ep.joints.length === st.robot.dof) return endEffector(st.robot, ep.joints);
  } catch { /* not drawable yet */ }
  return null;
}

function updateMarkers() {
  view.setMarkers({ start: endpointPoint('start'), goal: endpointPoint('goal') });
}

for (const which of ['start', 'goal']) {
  $(`${which}-value`).addEventListener('change', () => {
    updateMarkers();
    if (!st.timeline && which === 'start') poseFromStart();
  });
  $(`${which}-mode`).addEventListener('change', updateMarkers);
  $(`${which}-pick`).addEventListener('click', () => {
    const on = st.picking !== which;
    st.picking = on ? which : null;
    $('start-pick').classList.toggle('active', st.picking === 'start');
    $('goal-pick').classList.toggle('active', st.picking === 'goal');
    $('view-hint').textContent = on ? `click in the view to set the ${which} point (roadmap point, or the plane z = pick z)` : '';
  });
}

view.pickHandler = (p) => {
  if (!st.picking) return;
  const which = st.picking;
  setEndpoint(which, { position: p.map((x) => +x.toFixed(3)) });
  $(`${which}-pick`).click(); // leaves pick mode
};
$('pick-z').addEventListener('change', () => { view.pickZ = Number($('pick-z').value) || 0; });

// ---------- pose ----------

function buildSliders() {
  const box = $('pose-sliders');
  box.replaceChildren();
  if (!st.robot) return;
  st.robot.joints.forEach((j, i) => {
    const lab = document.createElement('label');
    const name = document.createElement('span');
    name.textContent = `q${i + 1}`;
    if (j.name) name.title = j.name;
    const r = Object.assign(document.createElement('input'), { type: 'range', min: j.min, max: j.max, step: 0.01, value: 0 });
    r.dataset.joint = i;
    const val = document.createElement('span');
    val.className = 'val';
    r.addEventListener('input', () => {
      pause();
      const q = (view.pose || new Array(st.robot.dof).fill(0)).slice();
      q[i] = Number(r.value);
      setPose(q);
    });
    lab.append(name, r, val);
    box.append(lab);
  });
}

function setPose(q) {
  if (!st.robot) return;
  view.setPose(q);
  $('pose-sliders').querySelectorAll('input').forEach((r) => {
    const i = Number(r.dataset.joint);
    r.value = q[i];
    r.nextSibling.textContent = q[i].toFixed(2);
  });
}

function poseFromStart() {
  if (!st.robot) return;
  let q = null;
  try {
    const ep = readEndpoint('start');
    if (ep.joints && ep.joints.length === st.robot.dof) q = ep.joints;
  } catch { /* fall back to zeros */ }
  setPose(q || st.robot.joints.map((j) => Math.max(j.min, Math.min(j.max, 0))));
}

$('pose-to-start').addEventListener('click', () => view.pose && setEndpoint('start', { joints: view.pose.map((x) => +x.toFixed(4)) }));
$('pose-to-goal').addEventListener('click', () => view.pose && setEndpoint('goal', { joints: view.pose.map((x) => +x.toFixed(4)) }));

// ---------- scenes ----------

/**
 * Draws `scene` (or nothing): its obstacles and its robot, a DH robot from the scene's
 * definition, a URDF robot from `model` (its GET /v1/scenes/{id}/robot answer; without it
 * the arm is not drawn).
 */
function drawScene(scene, model = null) {
  st.scene = scene;
  st.robot = null;
  const urdf = !!scene && isUrdfRobot(scene.robot);
  if (scene) {
    try {
      if (model) st.robot = treeRobot(model);
      else if (!urdf) st.robot = resolveRobot(scene.robot);
    } catch (e) {
      showError(e);
    }
  }
  const reach = st.robot ? st.robot.reach : 30;
  view.setExtent(reach > 0 ? reach : 30);
  view.setObstacles(scene ? scene.obstacles : []);
  view.setRobot(st.robot);
  $('view-hint').textContent = !scene
    ? 'scene definition not known to this page: obstacles and arm are not drawn'
    : (urdf && !st.robot ? 'URDF robot: the arm is drawn once the scene is loaded' : '');
  buildSliders();
  poseFromStart();
  updateMarkers();
}

function resetPlan() {
  pause();
  st.plan = null;
  st.timeline = null;
  st.time = 0;
  view.setPath(null);
  setStatus($('plan-status'), 'none', 'no plan');
  kvTable($('plan-result'), []);
  $('play').disabled = true;
  $('scrub').disabled = true;
  $('scrub').value = 0;
  updateTimeLabel();
}

function resetRoadmap() {
  st.roadmap = null;
  view.setRoadmap(null);
  $('roadmap-info').textContent = '';
}

function showSceneStatus(body) {
  st.sceneId = body.scene_id;
  st.sceneStatus = body.status;
  $('scene-id-input').value = body.scene_id;
  const short = body.scene_id.slice(0, 12);
  if (body.status === 'building') {
    setStatus($('scene-status'), 'building', `building ${short}… ${((performance.now() - st.buildStart) / 1000).toFixed(1)} s`);
  } else if (body.status === 'ready') {
    setStatus($('scene-status'), 'ready', `ready ${short}`);
  } else {
    setStatus($('scene-status'), 'failed', `failed ${short}`);
  }
  st.stats = body.stats || null;
  if (body.stats) {
    const s = body.stats;
    const t = s.timing_ms || {};
    kvTable($('scene-stats'), [
      ['points', s.points], ['nodes', s.nodes], ['candidate edges', s.candidate_edges],
      ['kept edges', s.kept_edges], ['self-motion edges', s.self_motion_edges],
      ['components', s.components], ['largest component', s.largest_component],
      ['table size', `${(s.table_bytes / 1048576).toFixed(1)} MiB`], ['engine', s.engine],
      ...['sampling', 'delaunay', 'continuation', 'edges', 'tables', 'total'].map((k) => [`${k} (ms)`, fmt(t[k], 1)]),
    ]);
  } else {
    kvTable($('scene-stats'), []);
  }
  if (body.status === 'failed' && body.error) showError(new ApiError({ ...body.error, method: 'GET', path: `/v1/scenes/${short}…` }));
  if (body.status === 'ready' && $('show-roadmap').checked && !st.roadmap) loadRoadmap();
}

/**
 * The robot model of scene `status` (a POST or GET /v1/scenes answer) when its robot is a
 * URDF robot (`robot.tip_link` set), else null; a failed request shows its error and
 * answers null.
 */
async function fetchModel(status) {
  if (!status.robot || !status.robot.tip_link) return null;
  try {
    return (await api.robotModel(status.scene_id)).body;
  } catch (e) {
    showError(e);
    return null;
  }
}

function stopPolling() {
  if (st.pollTimer) clearTimeout(st.pollTimer);
  st.pollTimer = null;
  st.pollSeq++;
}

function poll(id) {
  stopPolling();
  const seq = st.pollSeq;
  const tick = async () => {
    try {
      const r = await api.scene(id);
      if (seq !== st.pollSeq) return;
      showSceneStatus(r.body);
      if (r.body.status === 'building') st.pollTimer = setTimeout(tick, POLL_MS);
    } catch (e) {
      if (seq !== st.pollSeq) return;
      setStatus($('scene-status'), 'error', `status unknown: ${e.code}`);
      showError(e);
    }
  };
  st.pollTimer = setTimeout(tick, POLL_MS);
}

async function loadScene() {
  const text = $('scene-json').value;
  clearError();
  stopPolling();
  st.buildStart = performance.now();
  setStatus($('scene-status'), 'building', 'sending…');
  try {
    const r = await api.createScene(text); // the service judges the JSON, malformed or not
    const scene = JSON.parse(text);
    const model = await fetchModel(r.body);
    resetPlan();
    resetRoadmap();
    drawScene(scene, model);
    // A URDF robot's joints were not known before its model came.
    if (model && st.robot && !endpointsFit(st.robot)) {
      defaultEndpoints(scene, st.robot);
      poseFromStart();
    }
    rememberScene(r.body.scene_id, text);
    showSceneStatus(r.body);
    if (r.body.status === 'building') poll(r.body.scene_id);
  } catch (e) {
    setStatus($('scene-status'), 'error', `rejected: ${e.code || 'error'}`);
    showError(e);
  }
}

async function openScene(id) {
  id = id.trim();
  if (!id) return;
  clearError();
  stopPolling();
  st.buildStart = performance.now();
  try {
    const r = await api.scene(id);
    resetPlan();
    resetRoadmap();
    // The service answers the scene's definition (canonical: roadmap defaults written
    // out); an older service does not, and then this page's own memory of it may help.
    const text = r.body.scene ? JSON.stringify(r.body.scene, null, 2) : knownScene(r.body.scene_id);
    if (text) {
      $('scene-json').value = text;
      $('example').value = '';
      rememberScene(r.body.scene_id, text);
    }
    drawScene(text ? JSON.parse(text) : null, await fetchModel(r.body));
    if (st.robot && !endpointsFit(st.robot)) {
      defaultEndpoints(st.scene, st.robot);
      poseFromStart();
    }
    showSceneStatus(r.body);
    if (r.body.status === 'building') poll(r.body.scene_id);
  } catch (e) {
    // Nothing of the previous scene stays on screen: it is not the one asked for.
    resetPlan();
    resetRoadmap();
    st.sceneId = null;
    st.sceneStatus = 'none';
    st.stats = null;
    kvTable($('scene-stats'), []);
    drawScene(null);
    $('view-hint').textContent = '';
    setStatus($('scene-status'), 'error', `open failed: ${e.code}`);
    showError(e);
  }
}

$('load-scene').addEventListener('click', loadScene);
$('open-scene').addEventListener('click', () => openScene($('scene-id-input').value));

// ---------- roadmap ----------

async function loadRoadmap() {
  if (!st.sceneId || st.sceneStatus !== 'ready') {
    $('roadmap-info').textContent = 'when the scene is ready';
    return;
  }
  const limit = Math.max(1, Math.min(30000, Number($('roadmap-limit').value) || 5000));
  $('roadmap-info').textContent = 'loading…';
  const id = st.sceneId;
  try {
    const r = await api.roadmap(id, limit);
    if (id !== st.sceneId) return;
    st.roadmap = r.body;
    view.setRoadmap(r.body);
    view.setRoadmapVisible($('show-roadmap').checked);
    const t = r.body.totals;
    $('roadmap-info').textContent = `${r.body.points.length}/${t.points} points, ${r.body.edges.length}/${t.edges} edges${r.body.truncated ? ' (truncated)' : ''}`;
  } catch (e) {
    $('roadmap-info').textContent = `failed: ${e.code}`;
    showError(e);
  }
}

$('show-roadmap').addEventListener('change', () => {
  view.setRoadmapVisible($('show-roadmap').checked);
  if ($('show-roadmap').checked && !st.roadmap) loadRoadmap();
});
$('roadmap-limit').addEventListener('change', () => {
  if ($('show-roadmap').checked) loadRoadmap();
});

// ---------- planning ----------

async function plan() {
  clearError();
  let req;
  try {
    req = {
      start: readEndpoint('start'),
      goal: readEndpoint('goal'),
      options: {
        optimize: $('opt-optimize').checked,
        timeout_ms: Math.round(Number($('opt-timeout').value)),
        step: Number($('opt-step').value),
        wait_ms: 30000,
      },
    };
  } catch (e) {
    showError(e);
    return;
  }
  if (st.sceneId) {
    req.scene_id = st.sceneId;
  } else {
    // No scene loaded yet: send the textarea's scene inline (the service builds it).
    try {
      req.scene = JSON.parse($('scene-json').value);
    } catch (e) {
      showError(new ApiError({ code: 'client_json', title: 'Scene JSON', detail: `the scene is not JSON: ${e.message}` }));
      return;
    }
  }
  resetPlan();
  setStatus($('plan-status'), 'building', 'planning…');
  $('plan-btn').disabled = true;
  const t0 = performance.now();
  try {
    const r = await api.plan(req);
    const ms = performance.now() - t0;
    if (!st.sceneId && req.scene) {
      drawScene(req.scene);
      rememberScene(r.body.scene_id, JSON.stringify(req.scene, null, 2));
      st.sceneId = r.body.scene_id;
      $('scene-id-input').value = r.body.scene_id;
      openScene(r.body.scene_id);
    }
    showPlan(r.body, ms);
  } catch (e) {
    setStatus($('plan-status'), 'error', `error: ${e.code}`);
    showError(e);
  } finally {
    $('plan-btn').disabled = false;
  }
}

function showPlan(res, roundTripMs) {
  st.plan = res;
  const t = res.timing_us || {};
  const rows = [['status', res.status], ['method', res.method], ['cache', res.cache]];
  if (res.path) {
    rows.push(
      ['waypoints', res.path.waypoints.length],
      ['Cartesian length', fmt(res.path.cartesian_length)],
      ['joint length (rad)', fmt(res.path.joint_length)],
      ['max joint step (rad)', fmt(res.path.max_joint_step)],
    );
  }
  // The total, then every stage that took time (the stages sum to the total; a stage of
  // 0 us adds nothing, and leaving it out keeps the result above the fold).
  rows.push(['total (µs)', t.total ?? '']);
  rows.push(...['connect', 'table', 'local', 'optimize', 'refine', 'shortcut', 'verify', 'other']
    .filter((k) => t[k]).map((k) => [`${k} (µs)`, t[k]]));
  rows.push(['round trip (ms)', roundTripMs.toFixed(1)]);
  if (res.detail) rows.push(['detail', res.detail]);
  kvTable($('plan-result'), rows);
  if (res.status !== 'found' || !res.path) {
    setStatus($('plan-status'), 'no_path', `no path${res.detail ? `: ${res.detail}` : ''}`);
    return;
  }
  setStatus($('plan-status'), 'found', `found: ${res.path.waypoints.length} waypoints, ${fmt(res.path.cartesian_length, 2)} long`);
  const wps = res.path.waypoints;
  const trace = st.robot && wps[0].joints.length === st.robot.dof
    ? densify(wps).map((q) => endEffector(st.robot, q))
    : wps.map((w) => w.position);
  view.setPath(trace, wps.map((w) => w.position));
  st.timeline = new Timeline(wps, Number($('speed').value));
  st.time = 0;
  $('play').disabled = false;
  $('scrub').disabled = false;
  play();
}

$('plan-btn').addEventListener('click', plan);

// ---------- animation ----------

function updateTimeLabel() {
  const d = st.timeline ? st.timeline.duration : 0;
  $('time-label').textContent = `${st.time.toFixed(2)} / ${d.toFixed(2)} s`;
  if (st.timeline && document.activeElement !== $('scrub')) {
    $('scrub').value = d > 0 ? Math.round((st.time / d) * 1000) : 0;
  }
}

function play() {
  if (!st.timeline) return;
  if (st.time >= st.timeline.duration) st.time = 0;
  st.playing = true;
  st.lastTick = null;
  $('play').textContent = 'Pause';
}

function pause() {
  st.playing = false;
  $('play').textContent = 'Play';
}

$('play').addEventListener('click', () => (st.playing ? pause() : play()));
$('scrub').addEventListener('input', () => {
  if (!st.timeline) return;
  pause();
  st.time = (Number($('scrub').value) / 1000) * st.timeline.duration;
  if (st.robot) setPose(st.timeline.at(st.time));
  updateTimeLabel();
});
$('speed').addEventListener('change', () => {
  if (!st.timeline) return;
  const frac = st.timeline.duration > 0 ? st.time / st.timeline.duration : 0;
  st.timeline.setSpeed(Number($('speed').value));
  st.time = frac * st.timeline.duration;
  updateTimeLabel();
});

function frame(now) {
  if (st.playing && st.timeline) {
    const dt = st.lastTick === null ? 0 : Math.min(0.1, (now - st.lastTick) / 1000);
    st.lastTick = now;
    st.time += dt;
    if (st.time > st.timeline.duration + 0.6) st.time = 0; // loop, resting a moment at the goal
    if (st.robot) setPose(st.timeline.at(st.time));
    updateTimeLabel();
  }
  view.render();
  requestAnimationFrame(frame);
}

// ---------- test hooks ----------

window.__armplan = {
  state() {
    return {
      webgl: view.webgl,
      framesRendered: view.frameCount,
      scene: { id: st.sceneId, status: st.sceneStatus, stats: st.stats, known: !!st.scene },
      robot: st.robot ? { dof: st.robot.dof, kind: st.robot.kind, tip: st.robot.kind === 'tree' ? st.robot.model.links[st.robot.tip].name : null } : null,
      drawn: { ...view.counts },
      plan: st.plan ? { status: st.plan.status, waypoints: st.plan.path ? st.plan.path.waypoints.length : 0, cache: st.plan.cache } : null,
      animation: {
        time: st.time,
        duration: st.timeline ? st.timeline.duration : 0,
        playing: st.playing,
        pose: view.pose ? view.pose.slice() : null,
      },
      roadmap: st.roadmap ? { points: st.roadmap.points.length, nodes: st.roadmap.nodes.length, edges: st.roadmap.edges.length } : null,
      error: st.error ? { code: st.error.code, status: st.error.status, detail: st.error.detail, field: st.error.field } : null,
      errors: st.errors,
    };
  },
  /** The page's FK of `joints` for `robot` (a DH robot; default: the scene's, a tree robot's being its link poses): frame origins. */
  fk(joints, robot) {
    const r = robot ? resolveRobot(robot) : st.robot;
    return frames(r, joints).map((f) => ({ origin: f.origin }));
  },
  origins: (joints) => origins(st.robot, joints),
  waypoints: () => (st.plan && st.plan.path ? st.plan.path.waypoints : []),
  examples: () => EXAMPLES.map((e) => e.name),
  useExample,
};

// ---------- start ----------

fillExamples();
refreshIdList();
$('example').value = DEFAULT_EXAMPLE;
useExample(DEFAULT_EXAMPLE);
drawScene(JSON.parse($('scene-json').value));
st.scene = null; // drawn as a preview; not loaded until "Load scene"
resetPlan();
const idFromUrl = new URLSearchParams(location.search).get('scene');
if (idFromUrl) openScene(idFromUrl);
requestAnimationFrame(frame);
