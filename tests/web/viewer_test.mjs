// End-to-end test of the browser viewer (issue #15): armplan-server on a free port, the page in
// Debian's headless chromium driven by playwright-core. It plans the seed example through the
// page, checks the animation against the plan (steps, the drawn tool at the last step, the
// clearance curve against the reported minimum), makes an invalid field show the service's error
// next to it, and leaves screenshots for a person to look at.
//
//   node viewer_test.mjs ARMPLAN_SERVER OUTPUT_DIR
import { spawn } from 'node:child_process';
import { mkdirSync } from 'node:fs';
import assert from 'node:assert/strict';
import { chromium } from 'playwright-core';

const [serverPath, outDir] = process.argv.slice(2);
if (!serverPath || !outDir) {
  console.error('usage: node viewer_test.mjs ARMPLAN_SERVER OUTPUT_DIR');
  process.exit(2);
}
mkdirSync(outDir, { recursive: true });
const chromiumPath = process.env.ARMPLAN_CHROMIUM ?? '/usr/bin/chromium';

function startServer() {
  const server = spawn(serverPath, ['--port', '0', '--workers', '2', '--log-format', 'json'], { stdio: ['ignore', 'ignore', 'pipe'] });
  return new Promise((resolve, reject) => {
    let log = '';
    const timer = setTimeout(() => reject(new Error(`armplan-server did not say where it listens:\n${log}`)), 20000);
    server.stderr.on('data', (chunk) => {
      log += chunk;
      const m = /"event":"listening"[^\n]*"port":(\d+)/.exec(log);
      if (m) {
        clearTimeout(timer);
        resolve({ server, url: `http://127.0.0.1:${m[1]}` });
      }
    });
    server.on('exit', (code) => reject(new Error(`armplan-server exited (${code}):\n${log}`)));
  });
}

const failures = [];
async function check(name, body) {
  try {
    await body();
    console.log(`ok   ${name}`);
  } catch (err) {
    failures.push(name);
    console.log(`FAIL ${name}\n${err.stack ?? err}`);
  }
}

const { server, url } = await startServer();
// The flags a closed network needs (no background connections, no component updates), and
// SwiftShader for WebGL in a headless browser without a GPU.
const browser = await chromium.launch({
  executablePath: chromiumPath,
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1100 } });
  const problems = [];
  page.on('pageerror', (err) => problems.push(`page error: ${err.message}`));
  page.on('console', (msg) => msg.type() === 'error' && !/status of 4\d\d/.test(msg.text()) && problems.push(`console: ${msg.text()}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()}`));
  // The API's refusals are the test's own doing; anything else the page asks for must exist.
  page.on('response', (r) => r.status() >= 400 && !r.url().endsWith('/v1/plan') && problems.push(`${r.status()}: ${r.url()}`));
  const outside = [];
  page.on('request', (r) => !r.url().startsWith(url) && outside.push(r.url()));

  await page.goto(`${url}/`);
  await page.evaluate(() => window.armplanViewer.ready);

  await check('the page loads the seed example into the form', async () => {
    assert.equal(await page.inputValue('#example'), 'seed-direct');
    assert.equal(await page.inputValue('[name="/dt"]'), '0.2');
    assert.equal(await page.inputValue('[name="/direct/terminal_time"]'), '5');
    assert.equal(await page.locator('.obstacle').count(), 2);
  });

  await page.click('#plan');
  await page.waitForFunction(() => window.armplanViewer.lastResponse !== undefined, null, { timeout: 60000 });
  const response = await page.evaluate(() => window.armplanViewer.lastResponse);

  await check('the seed example plans through the page', async () => {
    assert.equal(response.status, 200, JSON.stringify(response.body).slice(0, 400));
    assert.equal(response.body.status, 'optimal');
    assert.match(await page.textContent('#banner'), /planned: optimal/);
  });

  await check('the animation has the plan\'s steps, and the drawn arm ends where the response puts it', async () => {
    const plan = response.body;
    assert.equal(Number(await page.getAttribute('#time', 'max')), plan.steps);
    assert.equal(plan.joints.length, plan.steps + 1);
    await page.evaluate((s) => window.armplanViewer.setStep(s), plan.steps);
    const drawn = await page.evaluate(() => window.armplanViewer.toolWorldPosition());
    const expected = plan.end_effector[plan.steps];
    const gap = Math.hypot(...drawn.map((v, k) => v - expected[k]));
    assert.ok(gap < 1e-6, `drawn tool ${drawn} vs response ${expected}: ${gap} m apart`);
    // And at a step in the middle, by dragging the slider's value there.
    const middle = Math.floor(plan.steps / 2);
    await page.locator('#time').fill(String(middle));
    const mid = await page.evaluate(() => window.armplanViewer.toolWorldPosition());
    const midGap = Math.hypot(...mid.map((v, k) => v - plan.end_effector[middle][k]));
    assert.ok(midGap < 1e-6, `step ${middle}: ${midGap} m apart`);
    assert.match(await page.textContent('#time-label'), new RegExp(`step ${middle} / ${plan.steps}`));
  });

  await check('the plots show the plan: one distance point per step, the nearest approach at the reported clearance', async () => {
    const plan = response.body;
    const distancePoints = await page.getAttribute('#plot-distance polyline[data-series="tool to target"]', 'data-points');
    assert.equal(Number(distancePoints), plan.steps + 1);
    const velocityLines = await page.locator('#plot-velocities polyline').count();
    assert.equal(velocityLines, plan.joints[0].length);
    const marker = await page.textContent('#plot-clearance .marker text');
    assert.match(marker, new RegExp(`nearest ${Number((plan.min_clearance * 1000).toPrecision(4))} mm`));
    // The page's own clearance curve (its kinematics, 10 samples a step) never dips below the
    // reported minimum by more than the report's accuracy (0.1 mm) and comes within 1 mm of it.
    const curve = (await page.evaluate(() => window.armplanViewer.series('plot-clearance')))['whole arm'];
    assert.equal(curve.ys.length, plan.steps * 10 + 1);
    const pageMin = Math.min(...curve.ys);
    assert.ok(pageMin >= plan.min_clearance - 1e-4, `page ${pageMin} m < reported ${plan.min_clearance} m`);
    assert.ok(pageMin <= plan.min_clearance + 1e-3, `page ${pageMin} m, reported ${plan.min_clearance} m`);
  });

  await page.screenshot({ path: `${outDir}/viewer-seed-direct.png` });

  await check('an invalid field shows the service\'s error next to it', async () => {
    await page.fill('[name="/dt"]', '-0.2');
    await page.click('#plan');
    await page.waitForFunction(() => window.armplanViewer.lastResponse?.status === 400, null, { timeout: 20000 });
    const body = await page.evaluate(() => window.armplanViewer.lastResponse.body);
    assert.equal(body.error.field, '/dt');
    const shown = await page.textContent('label.field[data-pointer="/dt"] .field-error');
    assert.equal(shown, body.error.message);
    assert.ok(await page.locator('label.field[data-pointer="/dt"]').evaluate((e) => e.classList.contains('invalid')));
    assert.match(await page.textContent('#banner'), /400 invalid_request \(\/dt\)/);
    // The plan still on show is not this request's, and says so.
    assert.ok(await page.isVisible('#stale-note'));
  });

  await check('an obstacle\'s invalid member shows its error in its row', async () => {
    await page.fill('[name="/dt"]', '0.2');
    await page.fill('[name="/obstacles/1/radius"]', '-1');
    await page.click('#plan');
    await page.waitForFunction(() => window.armplanViewer.lastResponse?.body?.error?.field === '/obstacles/1/radius', null, { timeout: 20000 });
    const shown = await page.textContent('label.field[data-pointer="/obstacles/1/radius"] .field-error');
    assert.ok(shown.length > 0);
    assert.equal(await page.textContent('label.field[data-pointer="/dt"] .field-error'), '');
  });

  await page.screenshot({ path: `${outDir}/viewer-invalid-field.png` });

  await check('a 7-joint preset with a box, a plane and MPC plans and animates', async () => {
    await page.selectOption('#example', 'panda-pose-mpc');
    await page.waitForFunction(() => document.querySelector('[name="/method"]').value === 'mpc');
    await page.click('[data-add="box"]');
    await page.fill('[name="/obstacles/2/center"]', '0.0, -0.5, 0.3');
    await page.click('#plan');
    await page.waitForFunction(() => window.armplanViewer.lastResponse?.body?.method === 'mpc', null, { timeout: 60000 });
    const r = await page.evaluate(() => window.armplanViewer.lastResponse);
    assert.equal(r.status, 200, JSON.stringify(r.body).slice(0, 400));
    assert.equal(r.body.obstacles.length, 3);
    assert.equal(r.body.obstacles[2].type, 'box');
    assert.equal(Number(await page.getAttribute('#time', 'max')), r.body.steps);
    await page.evaluate((s) => window.armplanViewer.setStep(s), r.body.steps);
    const drawn = await page.evaluate(() => window.armplanViewer.toolWorldPosition());
    const gap = Math.hypot(...drawn.map((v, k) => v - r.body.end_effector[r.body.steps][k]));
    assert.ok(gap < 1e-6, `${gap} m apart`);
    assert.equal(await page.locator('#plot-joints polyline').count(), 7);
    assert.ok(!(await page.isVisible('#stale-note')));
    // The page's clearance to the plane, the sphere and the box agrees with the service's.
    const curve = (await page.evaluate(() => window.armplanViewer.series('plot-clearance')))['whole arm'];
    const pageMin = Math.min(...curve.ys);
    assert.ok(pageMin >= r.body.min_clearance - 1e-4 && pageMin <= r.body.min_clearance + 1e-3,
      `page ${pageMin} m, reported ${r.body.min_clearance} m`);
  });

  await page.screenshot({ path: `${outDir}/viewer-panda-mpc.png` });

  await check('the page ran without errors and fetched nothing from elsewhere', async () => {
    assert.deepEqual(problems, []);
    assert.deepEqual(outside, []);
  });
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
if (failures.length) {
  console.log(`${failures.length} check(s) failed: ${failures.join('; ')}`);
  process.exit(1);
}
console.log(`all checks passed; screenshots in ${outDir}`);
