// The viewer page: load or edit a request, POST it to /v1/plan, and play the plan in 3D with its
// plots. It uses only the service's documented endpoints (GET /v1/presets, POST /v1/plan) and
// its own files under /viewer/.
import { RequestForm } from './request_form.js';
import { PlanScene } from './scene.js';
import { linePlot, COLOURS } from './plots.js';
import { clearanceAt, sampleGrid, jointsAt } from './kinematics.js';

const $ = (id) => document.getElementById(id);
const fmt = (v, digits = 4) => (Number.isFinite(v) ? Number(v.toPrecision(digits)).toString() : '–');
const mm = (m) => `${fmt(m * 1000, 4)} mm`;

const state = { plan: null, request: null, plots: [], playing: false, speed: 1 };

async function getJson(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return r.json();
}

function showBanner(kind, text) {
  const banner = $('banner');
  banner.className = kind;
  banner.textContent = text;
}

function showRequestJson(request) {
  state.request = request;
  markStale();
  if (document.activeElement !== $('json')) $('json').value = JSON.stringify(request, null, 2);
  $('json-error').textContent = '';
}

// The plan on show is of the request last planned: say so when the form no longer is that request.
function markStale() {
  const stale = Boolean(state.plan) && JSON.stringify(state.request) !== JSON.stringify(state.plannedRequest);
  $('stage').classList.toggle('stale', stale);
  $('stale-note').hidden = !stale;
}

function summary(plan) {
  const rows = [
    ['status', plan.status],
    ['method', plan.method],
    ['steps', plan.steps],
    ['duration', `${fmt(plan.steps * plan.dt)} s`],
    ['cost', fmt(plan.cost)],
    ['final distance', mm(plan.final_distance)],
    ['min clearance', Number.isFinite(plan.min_clearance) ? mm(plan.min_clearance) : 'no obstacles'],
    ['min self-clearance', Number.isFinite(plan.min_self_clearance) ? mm(plan.min_self_clearance) : '–'],
    ['collision', `${plan.collision.model}, ${plan.collision.continuous ? 'continuous' : 'at the steps'}`],
    ['solve', `${fmt(plan.timing.solve_ms, 3)} ms, ${plan.solver.iterations} iterations`],
  ];
  const table = $('summary');
  table.replaceChildren();
  for (const [k, v] of rows) {
    const tr = table.insertRow();
    tr.insertCell().textContent = k;
    tr.insertCell().textContent = String(v);
  }
}

function drawPlots(plan) {
  const times = plan.joints.map((_, i) => i * plan.dt);
  const dense = sampleGrid(plan.steps, 10);
  const denseTimes = dense.map((s) => s * plan.dt);
  const n = plan.joints[0].length;
  const plots = [];
  plots.push(linePlot($('plot-distance'), {
    title: 'Distance to target', xLabel: 'time (s)', yLabel: 'distance (m)',
    series: [{ name: 'tool to target', xs: times, ys: plan.distance_to_target, colour: COLOURS[0] }],
  }));
  if (plan.obstacles.length > 0) {
    const series = [{
      name: plan.collision.model === 'end_effector' ? 'tool point' : 'whole arm',
      xs: denseTimes, ys: dense.map((s) => clearanceAt(plan, jointsAt(plan, s)).clearance), colour: COLOURS[0],
    }];
    // A tool-only plan says nothing of its links: show what they do.
    if (plan.collision.model === 'end_effector') {
      const armPlan = { ...plan, collision: { ...plan.collision, model: 'arm' } };
      series.push({ name: 'whole arm (not planned for)', xs: denseTimes, ys: dense.map((s) => clearanceAt(armPlan, jointsAt(plan, s)).clearance), colour: COLOURS[1] });
    }
    const near = plan.min_clearance_at;
    plots.push(linePlot($('plot-clearance'), {
      title: 'Clearance along the motion', xLabel: 'time (s)', yLabel: 'clearance (m)', series,
      lines: [{ y: 0, label: 'contact', colour: '#c0392b' }],
      marker: near ? { x: near.time, y: plan.min_clearance, label: `nearest ${mm(plan.min_clearance)}` } : undefined,
    }));
  } else {
    $('plot-clearance').replaceChildren();
  }
  const jointSeries = (values) => Array.from({ length: n }, (_, j) => ({ name: `joint ${j + 1}`, xs: times, ys: values.map((q) => q[j]), colour: COLOURS[j % COLOURS.length] }));
  const limits = (lo, hi) => Array.from({ length: n }, (_, j) => [
    { y: lo[j], colour: COLOURS[j % COLOURS.length] }, { y: hi[j], colour: COLOURS[j % COLOURS.length] }]).flat();
  plots.push(linePlot($('plot-joints'), {
    title: 'Joint angles (dashed: limits)', xLabel: 'time (s)', yLabel: 'angle (rad)',
    series: jointSeries(plan.joints), lines: limits(plan.arm.joint_min, plan.arm.joint_max),
  }));
  // Velocities are held over each step: drawn as steps.
  const held = plan.controls.length ? [...plan.controls, plan.controls[plan.controls.length - 1]] : [];
  plots.push(linePlot($('plot-velocities'), {
    title: 'Joint velocities (dashed: limits)', xLabel: 'time (s)', yLabel: 'velocity (rad/s)',
    series: jointSeries(held).map((s) => ({ ...s, step: true })), lines: limits(plan.arm.velocity_min, plan.arm.velocity_max),
  }));
  state.plots = plots;
}

function setStep(s) {
  const plan = state.plan;
  if (!plan) return;
  const slider = $('time');
  slider.value = String(s);
  state.scene.setTime(s);
  const t = s * plan.dt;
  $('time-label').textContent = `step ${fmt(s, 4)} / ${plan.steps} · t = ${t.toFixed(2)} s`;
  for (const p of state.plots) p.setCursor(t);
}

function play() {
  if (!state.plan) return;
  state.playing = !state.playing;
  $('play').textContent = state.playing ? 'pause' : 'play';
  if (Number($('time').value) >= state.plan.steps) setStep(0);
  let last = performance.now();
  const tick = (now) => {
    if (!state.playing) return;
    const s = Number($('time').value) + ((now - last) / 1000) * state.speed / state.plan.dt;
    last = now;
    if (s >= state.plan.steps) {
      setStep(state.plan.steps);
      state.playing = false;
      $('play').textContent = 'play';
      return;
    }
    setStep(s);
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}

function showPlan(plan, request) {
  state.plan = plan;
  state.plannedRequest = request;
  markStale();
  state.playing = false;
  $('play').textContent = 'play';
  const slider = $('time');
  slider.max = String(plan.steps);
  slider.disabled = false;
  $('play').disabled = false;
  $('nearest').disabled = !plan.min_clearance_at;
  state.scene.show(plan, request);
  summary(plan);
  drawPlots(plan);
  setStep(0);
}

async function sendPlan() {
  const request = state.form.read();
  state.form.clearErrors();
  showBanner('busy', 'planning…');
  $('plan').disabled = true;
  try {
    const response = await fetch('/v1/plan', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(request) });
    const body = await response.json();
    state.lastResponse = { status: response.status, body };
    if (response.ok) {
      showPlan(body, request);
      showBanner('ok', `planned: ${body.status}, ${body.steps} steps in ${fmt(body.timing.total_ms, 3)} ms`);
    } else {
      const e = body.error ?? { code: 'unknown', message: JSON.stringify(body) };
      const where = e.field !== undefined ? ` (${e.field === '' ? 'the request' : e.field})` : '';
      showBanner('error', `${response.status} ${e.code}${where}: ${e.message}`);
      if (e.field && !state.form.showError(e.field, e.message)) $('json-error').textContent = `${e.field}: ${e.message}`;
    }
  } catch (err) {
    showBanner('error', `the service did not answer: ${err.message}`);
  } finally {
    $('plan').disabled = false;
  }
}

async function loadExample(name) {
  const request = await getJson(`/viewer/examples/${encodeURIComponent(name)}.json`);
  state.form.load(request);
  state.form.clearErrors();
  showBanner('', `loaded example ${name}`);
}

async function main() {
  state.scene = new PlanScene($('view'));
  const [presets, examples] = await Promise.all([getJson('/v1/presets'), getJson('/viewer/examples.json')]);
  state.form = new RequestForm($('form'), presets.presets, showRequestJson);
  const select = $('example');
  for (const name of examples) {
    const o = document.createElement('option');
    o.value = o.textContent = name;
    select.append(o);
  }
  select.addEventListener('change', () => select.value && loadExample(select.value));
  $('form').addEventListener('submit', (e) => e.preventDefault());
  $('plan').addEventListener('click', sendPlan);
  $('play').addEventListener('click', play);
  $('time').addEventListener('input', () => setStep(Number($('time').value)));
  $('speed').addEventListener('change', () => { state.speed = Number($('speed').value); });
  $('nearest').addEventListener('click', () => state.plan && setStep(state.plan.min_clearance_at.time / state.plan.dt));
  $('apply-json').addEventListener('click', () => {
    try {
      state.form.load(JSON.parse($('json').value));
      state.form.clearErrors();
    } catch (err) {
      $('json-error').textContent = `not JSON: ${err.message}`;
    }
  });
  const first = examples.includes('seed-direct') ? 'seed-direct' : examples[0];
  select.value = first;
  await loadExample(first);
}

// For scripts and the end-to-end test (tests/web): the page's state, read-only in spirit.
window.armplanViewer = {
  ready: main().catch((err) => showBanner('error', `the viewer could not start: ${err.message}`)),
  get plan() { return state.plan; },
  get lastResponse() { return state.lastResponse; },
  setStep,
  // The series a plot draws, by the id of its element ("plot-clearance", ...): {name: {xs, ys}}.
  series: (id) => Object.fromEntries((state.plots.find((p) => p.svg.parentElement?.id === id)?.plot.series ?? [])
    .map((s) => [s.name, { xs: s.xs, ys: s.ys }])),
  toolWorldPosition: () => state.scene.toolWorldPosition(),
};
