// End-to-end tests of the dashboard: a real `grasplab serve` on a free port with a fresh database, and
// Debian's headless Chromium driven by playwright-core (which never downloads a browser).
//
//   node --test tests/e2e/dashboard.test.mjs            # the binary from GRASPLAB_BIN or target/debug/grasplab
//
// Screenshots at phone (390 px) and laptop (1280 px) widths go to target/e2e-screenshots/.

import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const BIN = path.resolve(ROOT, process.env.GRASPLAB_BIN ?? 'target/debug/grasplab');
const CHROMIUM = process.env.CHROMIUM_PATH ?? '/usr/bin/chromium';
const SHOTS = path.join(ROOT, 'target/e2e-screenshots');
const LAPTOP = { width: 1280, height: 900 };
const PHONE = { width: 390, height: 844 };

let tmp;
let server;
let base;
let token = '';
let browser;
let laptop;
let phone;
const serverLog = [];

/** Objects created along the way, by name. */
const ids = {};

function log(msg) {
  process.stderr.write(`[e2e] ${msg}\n`);
}

async function startServer(dbUrl) {
  server = spawn(BIN, ['serve', '--listen', '127.0.0.1:0', '--database-url', dbUrl, '--workers', '2'], {
    stdio: ['ignore', 'ignore', 'pipe'],
    env: { ...process.env, RUST_LOG: process.env.RUST_LOG ?? 'warn' },
  });
  let stderr = '';
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`the server did not start in 30 s:\n${stderr}`)), 30_000);
    server.stderr.on('data', (chunk) => {
      const text = chunk.toString();
      serverLog.push(text);
      stderr += text;
      // Without a stored token the server creates one and shows it once.
      const first = stderr.match(/shown only now:\s+(\S+)/);
      if (first && !token) token = first[1];
      const m = stderr.match(/listening on (http:\/\/[^\s]+)/);
      if (m) {
        clearTimeout(timer);
        // Give the token line (printed after the address, if at all) a moment.
        setTimeout(() => {
          const late = stderr.match(/shown only now:\s+(\S+)/);
          if (late && !token) token = late[1];
          resolve(m[1]);
        }, 300);
      }
    });
    server.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`the server exited with ${code}:\n${stderr}`));
    });
  });
}

/** The API, for setting up what a test does not exercise through the page. */
async function api(method, p, body) {
  const res = await fetch(base + p, {
    method,
    headers: {
      ...(body !== undefined ? { 'content-type': 'application/json' } : {}),
      ...(token ? { authorization: `Bearer ${token}` } : {}),
    },
    body: body !== undefined ? JSON.stringify(body) : undefined,
  });
  const text = await res.text();
  if (!res.ok) throw new Error(`${method} ${p}: ${res.status} ${text}`);
  return text ? JSON.parse(text) : null;
}

async function waitForJob(kind, id, timeoutMs = 60_000) {
  const start = Date.now();
  for (;;) {
    const job = await api('GET', `/api/${kind}/${id}`);
    if (!['queued', 'running'].includes(job.status)) return job;
    if (Date.now() - start > timeoutMs) throw new Error(`${kind} ${id} still ${job.status}`);
    await new Promise((r) => setTimeout(r, 250));
  }
}

async function shot(page, name) {
  const file = path.join(SHOTS, `${name}.png`);
  await page.screenshot({ path: file, fullPage: true });
  return file;
}

/** The same page at phone width, in a context that holds the same token. */
async function phoneShot(url, name, ready) {
  const page = await phone.newPage();
  await page.goto(base + url);
  if (ready) await ready(page);
  await page.waitForTimeout(300);
  await shot(page, `${name}-390`);
  await page.close();
}

before(async () => {
  fs.mkdirSync(SHOTS, { recursive: true });
  assert.ok(fs.existsSync(BIN), `no server binary at ${BIN} (cargo build first, or set GRASPLAB_BIN)`);
  tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'grasplab-e2e-'));
  const dbUrl = `sqlite://${tmp}/grasplab.db`;
  const created = spawnSync(BIN, ['token', 'create', '--database-url', dbUrl, '--name', 'e2e'], { encoding: 'utf8' });
  if (created.status === 0 && created.stdout.trim()) {
    token = created.stdout.trim().split('\n').pop().trim();
    log('created an API token with `grasplab token create`');
  } else {
    log(`no token from \`grasplab token create\` (status ${created.status}): ${created.stderr.trim().split('\n')[0] ?? ''}`);
  }
  base = await startServer(dbUrl);
  log(`server at ${base}${token ? ' (with a token)' : ' (no token)'}`);
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking'],
  });
  laptop = await browser.newContext({ viewport: LAPTOP });
  phone = await browser.newContext({ viewport: PHONE, deviceScaleFactor: 1, hasTouch: true });
  if (token) {
    await phone.addInitScript((t) => localStorage.setItem('grasplab.token', t), token);
  }
});

after(async () => {
  await browser?.close();
  if (server && server.exitCode === null) {
    server.removeAllListeners('exit');
    const exited = new Promise((r) => server.once('exit', r));
    server.kill('SIGTERM');
    await Promise.race([exited, new Promise((r) => setTimeout(r, 5000))]);
    if (server.exitCode === null) server.kill('SIGKILL');
  }
  if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
});

test('the dashboard is served at / and unknown API paths stay problem+json 404s', async () => {
  const home = await fetch(base + '/');
  assert.equal(home.status, 200);
  assert.match(home.headers.get('content-type'), /text\/html/);
  const html = await home.text();
  const asset = html.match(/src="(\/assets\/[^"]+\.js)"/);
  assert.ok(asset, 'index.html names its hashed script');
  const js = await fetch(base + asset[1]);
  assert.equal(js.status, 200);
  assert.match(js.headers.get('content-type'), /javascript/);
  assert.match(js.headers.get('cache-control'), /immutable/);
  const route = await fetch(base + '/regions/some-id');
  assert.equal(route.status, 200, 'a dashboard route gets index.html');
  const missing = await fetch(base + '/api/no-such-thing');
  assert.equal(missing.status, 404);
  assert.match(missing.headers.get('content-type'), /application\/problem\+json/);
});

test('specifications are created through the forms, and a server field error shows beside its field', async () => {
  const page = await laptop.newPage();
  await page.goto(base + '/specs');
  if (token) {
    await page.getByText('Settings').click();
    await page.getByRole('textbox', { name: 'API token' }).fill(token);
    await page.getByRole('button', { name: 'Save token' }).click();
    await page.getByText('token set').waitFor();
  }
  // Invalid input: the server's 422 names /spec/radius, shown beside the radius field (typed in mm, the
  // default unit, sent in metres).
  await page.getByLabel('Name', { exact: true }).fill('e2e disc');
  await page.getByLabel('Radius [mm]').fill('-10');
  await page.getByRole('button', { name: 'Store object' }).click();
  const radiusField = page.locator('.field', { has: page.getByLabel('Radius [mm]') });
  await radiusField.locator('.field-error').waitFor();
  assert.match(await radiusField.locator('.field-error').innerText(), /finite number > 0|must be/);
  assert.equal(await page.getByLabel('Radius [mm]').getAttribute('aria-invalid'), 'true');
  await shot(page, 'specs-field-error-1280');
  await page.getByLabel('Radius [mm]').fill('10');
  await page.getByRole('button', { name: 'Store object' }).click();
  await page.getByText('Object stored.').waitFor();
  await page.locator('.list td', { hasText: 'e2e disc' }).first().waitFor();
  assert.equal(await page.locator('.field-error').count(), 0);

  // A polygon drawn by clicking on the drawing plot.
  await page.getByLabel('Shape', { exact: true }).selectOption('polygon');
  await page.getByRole('button', { name: 'Clear vertices' }).click();
  await page.getByLabel(/^Vertices/).and(page.locator('textarea')).filter({ hasText: '' }).waitFor();
  for (const [fx, fy] of [
    [0.35, 0.65],
    [0.7, 0.65],
    [0.55, 0.3],
  ]) {
    // The plot is drawn anew after each vertex: measure it each time.
    await page.waitForTimeout(100);
    const box = await page.locator('.draw-plot svg').first().boundingBox();
    assert.ok(box, 'the drawing plot is shown');
    await page.mouse.click(box.x + box.width * fx, box.y + box.height * fy);
  }
  const vertices = await page.getByLabel(/^Vertices/).inputValue();
  assert.equal(vertices.split('\n').length, 3, `three vertices drawn: ${vertices}`);
  await page.getByLabel('Name', { exact: true }).fill('e2e triangle');
  await page.getByRole('button', { name: 'Store object' }).click();
  await page.locator('.list td', { hasText: 'e2e triangle' }).first().waitFor();
  await shot(page, 'specs-objects-1280');

  // A hand whose chuck parameters are left to the search.
  await page.getByRole('tab', { name: 'Hands' }).click();
  await page.getByLabel('Name', { exact: true }).fill('e2e chuck (searched)');
  await page.getByLabel('l0 [mm]').fill('');
  await page.getByLabel('l_dot [mm/s]').fill('');
  await page.getByLabel('theta_dot [deg/s]').fill('');
  await page.getByRole('button', { name: 'Store hand' }).click();
  await page.getByText('Hand stored.').waitFor();

  // R_a: the disc of radius 10 mm of section V-C.
  await page.getByRole('tab', { name: 'Error regions R_a' }).click();
  await page.getByLabel('Name', { exact: true }).fill('e2e R_a');
  await page.getByRole('button', { name: 'Store R_a' }).click();
  await page.getByText('Error region stored.').waitFor();

  // A strategy space: Fig. 16's, cut down to a few strategies.
  await page.getByRole('tab', { name: 'Strategy spaces' }).click();
  await page.getByLabel('Name', { exact: true }).fill('e2e space');
  const rows = page.locator('fieldset.space-row');
  const fill = async (i, min, max, step) => {
    await rows.nth(i).getByLabel('min').fill(min);
    await rows.nth(i).getByLabel('max').fill(max);
    await rows.nth(i).getByLabel('step').fill(step);
  };
  // In mm/s, deg/s and mm.
  await fill(0, '-3', '-2', '0.5');
  await fill(1, '0', '90', '22.5');
  await fill(2, '24', '28', '2');
  await page.getByRole('button', { name: 'Store space' }).click();
  await page.getByText('Strategy space stored.').waitFor();
  await page.locator('.list td', { hasText: 'e2e space' }).first().waitFor();
  await shot(page, 'specs-spaces-1280');
  await page.close();
  await phoneShot('/specs?tab=objects', 'specs-objects', (p) => p.locator('.list td').first().waitFor());

  for (const [kind, name] of [
    ['objects', 'e2e disc'],
    ['hands', 'e2e chuck (searched)'],
    ['error-regions', 'e2e R_a'],
    ['spaces', 'e2e space'],
  ]) {
    const list = await api('GET', `/api/${kind}?name=${encodeURIComponent(name)}`);
    assert.equal(list.total, 1, `${name} is stored`);
    ids[name] = list.items[0].id;
  }
  // What was typed in mm and deg/s reached the API in metres and radians.
  assert.equal((await api('GET', `/api/objects/${ids['e2e disc']}`)).spec.radius, 0.01);
  const space = (await api('GET', `/api/spaces/${ids['e2e space']}`)).spec;
  assert.deepEqual(space.l_dot, { min: -0.003, max: -0.002, step: 0.0005 });
  assert.ok(Math.abs(space.theta_dot.max - Math.PI / 2) < 1e-12 && Math.abs(space.theta_dot.step - Math.PI / 8) < 1e-12, JSON.stringify(space.theta_dot));
});

test('a small search runs to completion and shows its plots', { timeout: 120_000 }, async () => {
  const page = await laptop.newPage();
  await page.goto(base + '/searches');
  await page.getByLabel('Name', { exact: true }).fill('e2e search');
  await page.getByLabel('Object', { exact: true }).selectOption(ids['e2e disc']);
  await page.getByLabel(/^Hand/).selectOption(ids['e2e chuck (searched)']);
  await page.getByLabel('Error region R_a').selectOption(ids['e2e R_a']);
  await page.getByLabel('Strategy space').selectOption(ids['e2e space']);
  await page.getByLabel('R_a lattice step [mm]').fill('1');
  const started = Date.now();
  await page.getByRole('button', { name: 'Launch search' }).click();
  await page.waitForURL(/\/searches\/[0-9a-f-]{36}$/);
  const id = page.url().split('/').pop();
  await page.locator('.badge.status-completed').first().waitFor({ timeout: 90_000 });
  log(`search completed in ${((Date.now() - started) / 1000).toFixed(1)} s`);
  const job = await api('GET', `/api/searches/${id}`);
  assert.ok(job.result.optimum, 'the search found an optimum');
  // Fig. 16: one dot per trial in the objective plot.
  await page.locator('.objective-plot svg').first().waitFor();
  const trials = job.result.trials.length;
  assert.ok(trials >= 1);
  const dots = await page.locator('.objective-plot svg g[aria-label="dot"] path, .objective-plot svg g[aria-label="dot"] circle').count();
  assert.equal(dots, trials, 'a dot per trial');
  assert.equal(await page.locator('.simulations-plot svg').count() > 0, true);
  // "Simulations in all" says how much of it the chart draws (the trials) and how much the
  // tie-breaking R_g regions took.
  const inTrials = job.result.trials.reduce((sum, t) => sum + t.simulations, 0);
  const breakdown = await page.locator('.simulations-breakdown').innerText();
  assert.ok(breakdown.startsWith(job.result.evaluations.toLocaleString('en-US')), breakdown);
  assert.ok(breakdown.includes(`${inTrials.toLocaleString('en-US')} in trials`), breakdown);
  if (job.result.evaluations > inTrials) {
    assert.ok(breakdown.includes(`${(job.result.evaluations - inTrials).toLocaleString('en-US')} in the tie-breaking R_g regions`), breakdown);
  }
  assert.ok((await page.locator('.param-plot svg g[aria-label="dot"] > *').count()) >= trials);
  // Fig. 17: the optimum's R_g with its finger paths.
  await page.locator('.optimum-params').waitFor({ timeout: 30_000 });
  const optText = await page.locator('.optimum-params').innerText();
  for (const [k, v] of Object.entries(job.result.optimum.params)) {
    assert.ok(optText.includes(k), `the optimum shows ${k} (${v})`);
  }
  await page.locator('.region-plot svg g[aria-label="rect"] rect').first().waitFor();
  assert.match(await page.locator('.progress-text').first().innerText(), new RegExp(`^${job.progress.done} / `));
  await page.waitForTimeout(300);
  await shot(page, 'search-1280');
  await page.close();
  await phoneShot(`/searches/${id}`, 'search', (p) => p.locator('.region-plot svg').first().waitFor({ timeout: 30_000 }));
});

test('a bench-oracle search proposes a trial and records the outcomes told', { timeout: 90_000 }, async () => {
  const job = await api('POST', '/api/searches', {
    name: 'e2e bench search',
    object_id: ids['e2e disc'],
    hand_id: ids['e2e chuck (searched)'],
    ra_id: ids['e2e R_a'],
    space_id: ids['e2e space'],
    grid_step: 0.004,
    method: 'active',
    oracle: 'bench',
  });
  const page = await laptop.newPage();
  await page.goto(base + `/searches/${job.id}`);
  const proposal = page.locator('.proposal');
  await proposal.waitFor({ timeout: 60_000 });
  const first = Number((await proposal.innerText()).match(/trial (\d+)/)[1]);
  const points = await page.locator('.bench-points li').count();
  assert.ok(points > 0, 'the proposal lists R_a points to try');
  await shot(page, 'search-bench-1280');
  // Tell a failure at the first point: the trial is infeasible and the next one is proposed.
  await page.locator('.bench-points input[type=checkbox]').first().check();
  await page.getByRole('button', { name: `Record trial ${first}` }).click();
  await page.getByText(`Trial ${first} recorded.`).waitFor();
  const trials = await api('GET', `/api/searches/${job.id}/trials`);
  const told = trials.items.find((t) => t.index === first);
  assert.ok(told, 'the trial is stored');
  assert.equal(told.feasible, false);
  assert.equal(told.oracle, 'bench');
  await page.getByRole('button', { name: `Record trial ${first + 1}` }).or(page.locator('.badge.status-completed')).first().waitFor({ timeout: 30_000 });
  await api('POST', `/api/searches/${job.id}/cancel`);
  await page.close();
});

test('a region job pasted as a JSON document shows the server\'s field error at its line, and runs once fixed', { timeout: 60_000 }, async () => {
  const page = await laptop.newPage();
  await page.goto(base + '/regions');
  await page.getByRole('tab', { name: 'JSON document or paper example' }).click();
  const doc = (radius) =>
    [
      '{',
      '  "name": "e2e pasted region",',
      `  "object": {"shape": "disc", "radius": ${radius}},`,
      '  "fingers": {"radius": 0.005},',
      '  "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0},',
      '  "grid": {"x": [-0.02, 0.02], "y": [-0.02, 0.02], "step": 0.004}',
      '}',
    ].join('\n');
  const box = page.getByLabel('RegionSpec JSON document');
  await box.fill(doc(-0.01));
  await page.getByRole('button', { name: 'Launch region job' }).click();
  // The 422 names /object/radius: shown with its line and column in the pasted text, and the line itself.
  const error = page.locator('.doc-error[data-pointer="/object/radius"]');
  await error.waitFor();
  const text = await error.innerText();
  assert.match(text, /at line 3, column \d+/, text);
  assert.match(text, /finite number > 0|must be/, text);
  assert.match(await error.locator('.doc-snippet').innerText(), /3 \|\s+"object": \{"shape": "disc", "radius": -0.01\}/);
  assert.equal(await box.getAttribute('aria-invalid'), 'true');
  // "Select in the document" selects the offending value in the text area.
  await error.getByRole('button', { name: 'Select in the document' }).click();
  const selected = await box.evaluate((el) => el.value.slice(el.selectionStart, el.selectionEnd));
  assert.equal(selected, '"radius": -0.01');
  await shot(page, 'region-document-error-1280');
  // Not JSON at all: the place is told before anything is sent.
  await box.fill(doc(-0.01).replace('"fingers"', 'fingers'));
  await page.getByRole('button', { name: 'Launch region job' }).click();
  assert.match(await page.locator('.doc-errors .doc-error').first().innerText(), /^Line 4, column 3: expected a key in quotes/);
  await box.fill(doc(0.01));
  await page.getByRole('button', { name: 'Launch region job' }).click();
  await page.waitForURL(/\/regions\/[0-9a-f-]{36}$/);
  const job = await waitForJob('regions', page.url().split('/').pop());
  assert.equal(job.status, 'completed');
  assert.equal(job.name, 'e2e pasted region');
  assert.equal(job.spec.object.radius, 0.01);
  await page.close();
});

test('a paper example loads into the document box and runs: Table I (d) as a region job, Fig. 16 as a search document', { timeout: 90_000 }, async () => {
  const page = await laptop.newPage();
  await page.goto(base + '/regions');
  await page.getByRole('tab', { name: 'JSON document or paper example' }).click();
  const picker = page.getByLabel('Load a paper example');
  // Scenarios are listed, but cannot be launched as regions.
  assert.equal(await picker.locator('option[value="fig4-disc.json"]').isDisabled(), true);
  assert.match(await picker.locator('option[value="fig4-disc.json"]').innerText(), /Scenario \(one grasp\)/);
  await picker.selectOption('table1-d.json');
  assert.match(await page.locator('.example-about').innerText(), /Table I \(d\), a RegionSpec: /);
  const text = await page.getByLabel('RegionSpec JSON document').inputValue();
  const body = JSON.parse(text);
  const file = JSON.parse(fs.readFileSync(path.join(ROOT, 'examples/table1-d.json'), 'utf8'));
  assert.equal(body.name, 'Table I (d) (examples/table1-d.json)');
  delete body.name;
  assert.deepEqual(body, file, 'the document is the example file');
  await page.getByRole('button', { name: 'Launch region job' }).click();
  await page.waitForURL(/\/regions\/[0-9a-f-]{36}$/);
  await page.locator('.badge.status-completed').first().waitFor({ timeout: 60_000 });
  const job = await api('GET', `/api/regions/${page.url().split('/').pop()}`);
  assert.equal(job.result.total, 121 * 121);
  assert.equal(await page.locator('.permissible').innerText(), `${job.result.permissible} of ${job.result.total}`);
  await page.locator('.region-plot svg').first().waitFor();
  await shot(page, 'region-example-1280');
  // The search form lists the SearchSpecs.
  await page.goto(base + '/searches');
  await page.getByRole('tab', { name: 'JSON document or paper example' }).click();
  await page.getByLabel('Load a paper example').selectOption('fig16-search.json');
  const search = JSON.parse(await page.getByLabel('SearchSpec JSON document').inputValue());
  assert.deepEqual(Object.keys(search.space), ['l_dot', 'theta_dot', 'l0']);
  assert.equal(await page.getByLabel('Load a paper example').locator('option[value="table1-a.json"]').isDisabled(), true);
  await page.close();
});

/** A completed region job (Table I (a) or (d) on a 2 mm lattice). */
async function regionJob(name, thetaDot) {
  const hand = await api('POST', '/api/hands', {
    name: `${name} hand`,
    spec: { fingers: { radius: 0.005 }, motion: { kind: 'chuck', fingers: 3, l0: 0.03, l_dot: -0.001875, theta_dot: thetaDot } },
  });
  const job = await api('POST', '/api/regions', {
    name,
    object_id: ids['e2e disc'],
    hand_id: hand.id,
    ra_id: ids['e2e R_a'],
    grid: { x: [-0.03, 0.03], y: [-0.03, 0.03], step: 0.002 },
  });
  const done = await waitForJob('regions', job.id);
  assert.equal(done.status, 'completed');
  return done;
}

let regionA;
let regionD;

test('a region view shows cells by outcome; hover tells a cell, a click replays its grasp', { timeout: 120_000 }, async () => {
  regionA = await regionJob('e2e Table I (a)', 0);
  const page = await laptop.newPage();
  await page.goto(base + `/regions/${regionA.id}`);
  const cells = page.locator('.region-plot svg g[aria-label="rect"] rect');
  await cells.first().waitFor();
  assert.equal(await cells.count(), regionA.result.total, 'a rect per lattice point');
  // R_a is drawn as in the exported figure: dashed pink, over the object's dark solid outline.
  const ra = page.locator('.region-plot svg g.ra-outline');
  assert.equal(await ra.getAttribute('stroke'), '#d81b60');
  assert.equal(await ra.getAttribute('stroke-dasharray'), '8,5');
  const exported = await (await fetch(`${base}/api/regions/${regionA.id}/plot`, { headers: token ? { authorization: `Bearer ${token}` } : {} })).text();
  assert.match(exported, /stroke="#D81B60"/, 'the exported figure draws R_a in the same pink');
  assert.match(await page.locator('.permissible').innerText(), new RegExp(`^${regionA.result.permissible} of ${regionA.result.total}`));
  // Hover a grasped (green) cell: the read-out names its outcome.
  const green = page.locator('.region-plot svg g[aria-label="rect"] rect[fill="#66bb6a"]');
  const n = await green.count();
  assert.equal(n, regionA.result.permissible);
  await green.nth(Math.floor(n / 2)).hover();
  await page.locator('.hover-readout strong', { hasText: 'grasped' }).waitFor();
  // An interference (grey) cell reads as such.
  await page.locator('.region-plot svg g[aria-label="rect"] rect[fill="#9e9e9e"]').first().hover();
  await page.locator('.hover-readout strong', { hasText: 'interference' }).waitFor();
  // Click a grasped cell: the replay simulates it and animates.
  await green.nth(Math.floor(n / 2)).hover();
  await page.locator('.hover-readout strong', { hasText: 'grasped' }).waitFor();
  const hovered = (await page.locator('.hover-readout').innerText()).match(/x = (\S+) mm, y = (\S+) mm/);
  assert.ok(hovered, 'the read-out names the cell');
  await page.mouse.down();
  await page.mouse.up();
  // The replay is of the cell under the pointer.
  await page.getByRole('heading', { name: `Replay from x = ${hovered[1]} mm, y = ${hovered[2]} mm` }).waitFor();
  await page.locator('.replay-outcome strong', { hasText: 'grasped' }).waitFor({ timeout: 30_000 });
  await page.locator('.replay-plot svg').first().waitFor();
  const t0 = await page.locator('#replay-time').inputValue();
  await page.waitForTimeout(700);
  const t1 = await page.locator('#replay-time').inputValue();
  assert.ok(Number(t1) > Number(t0), `the animation advances (${t0} -> ${t1})`);
  await page.getByRole('button', { name: 'Pause' }).click();
  // Read the time once the pause has rendered: a frame already under way may still move it once.
  await page.getByRole('button', { name: 'Play', exact: true }).waitFor();
  const paused = await page.locator('#replay-time').inputValue();
  await page.waitForTimeout(400);
  assert.equal(await page.locator('#replay-time').inputValue(), paused, 'paused');
  await shot(page, 'region-replay-1280');
  // The keyboard way: type a pose and replay it.
  await page.getByLabel('x [mm]').fill('25');
  await page.getByLabel('y [mm]').fill('25');
  await page.getByRole('button', { name: 'Replay grasp' }).click();
  await page.getByRole('heading', { name: /Replay from x = 25 mm, y = 25 mm/ }).waitFor();
  await page.locator('.replay-outcome strong').waitFor({ timeout: 30_000 });
  await page.close();
  await phoneShot(`/regions/${regionA.id}`, 'region', (p) => p.locator('.region-plot svg rect').first().waitFor());
});

/** A bench CSV over grasped and escaped cells of a region, with one disagreement. */
function benchCsv(result) {
  const { x0, y0, step } = result.grid;
  const good = [];
  const bad = [];
  result.rows.forEach((row, k) => {
    for (let i = 0; i < row.length; i++) {
      const p = [(x0 + i * step).toFixed(4), (y0 + k * step).toFixed(4)];
      if (row[i] === 'G' && good.length < 6 && i % 3 === 0) good.push(p);
      if (row[i] === 'E' && bad.length < 6 && i % 5 === 0) bad.push(p);
    }
  });
  const lines = ['x,y,success'];
  good.forEach(([x, y], j) => lines.push(`${x},${y},${j === 0 ? 'false' : 'true'}`));
  bad.forEach(([x, y]) => lines.push(`${x},${y},false`));
  const n = good.length + bad.length;
  return { csv: lines.join('\n') + '\n', n, accuracy: (n - 1) / n };
}

test('a bench CSV uploads by file picker and by drag and drop, and its agreement numbers show', { timeout: 60_000 }, async () => {
  const { csv, n, accuracy } = benchCsv(regionA.result);
  const page = await laptop.newPage();
  await page.goto(base + `/verifications?region_id=${regionA.id}`);
  await page.getByLabel('Region job', { exact: true }).selectOption(regionA.id);
  await page.getByLabel('Bench file (CSV or JSON)', { exact: true }).setInputFiles({ name: 'bench-picker.csv', mimeType: 'text/csv', buffer: Buffer.from(csv) });
  await page.locator('.preview-rows', { hasText: String(n) }).waitFor();
  await page.getByRole('button', { name: 'Submit upload' }).click();
  await page.waitForURL(/\/verifications\/[0-9a-f-]{36}$/);
  await page.locator('.accuracy').waitFor();
  assert.equal(await page.locator('.accuracy').first().innerText(), `${(accuracy * 100).toFixed(1)} %`);
  assert.equal(await page.locator('.compared').first().innerText(), String(n));
  assert.equal(await page.locator('.confusion .fp').first().innerText(), '1', 'one predicted-permissible failure');
  await page.locator('.bench-plot svg g[aria-label="dot"]').first().waitFor();
  await shot(page, 'bench-1280');
  const pickerId = page.url().split('/').pop();

  await page.goto(base + `/verifications?region_id=${regionA.id}`);
  await page.getByLabel('Region job', { exact: true }).selectOption(regionA.id);
  await page.getByLabel('Name', { exact: true }).fill('e2e dropped');
  await page.evaluate((text) => {
    const dt = new DataTransfer();
    dt.items.add(new File([text], 'bench-dropped.csv', { type: 'text/csv' }));
    const zone = document.querySelector('.dropzone');
    for (const type of ['dragenter', 'dragover', 'drop']) {
      zone.dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: dt }));
    }
  }, csv.replace('false\n', 'true\n'));
  await page.locator('.preview-verdict.accepted').waitFor();
  await page.getByRole('button', { name: 'Submit upload' }).click();
  await page.waitForURL((u) => /\/verifications\/[0-9a-f-]{36}$/.test(u.pathname) && !u.pathname.endsWith(pickerId));
  await page.getByRole('heading', { name: 'Verification e2e dropped' }).waitFor();
  assert.equal(await page.locator('.accuracy').first().innerText(), '100.0 %', 'the dropped file agrees everywhere');
  await page.close();
  await phoneShot(`/verifications/${pickerId}`, 'bench', (p) => p.locator('.bench-plot svg').first().waitFor());
});

test('a bench CSV is previewed before it is sent: rows, poses off the lattice and duplicates, as the server then answers', { timeout: 60_000 }, async () => {
  const { x0, y0, step } = regionA.result.grid;
  const at = (i, k) => [+(x0 + i * step).toFixed(4), +(y0 + k * step).toFixed(4)];
  const rows = [at(10, 10), at(11, 10), at(12, 12), at(20, 5)].map(([x, y], j) => `${x},${y},${j % 2 ? 'no' : 'yes'}`);
  // Two poses between lattice points, simulated on their own.
  rows.push(`${+(x0 + 10.5 * step).toFixed(4)},${at(0, 15)[1]},no`, `${at(15, 0)[0]},${+(y0 + 3.5 * step).toFixed(4)},yes`);
  const clean = ['x,y,success', ...rows].join('\n') + '\n';
  // The same with the first pose again, as the sixth data row.
  const repeated = ['x,y,success', ...rows, rows[0].replace('yes', 'no')].join('\n') + '\n';
  const page = await laptop.newPage();
  await page.goto(base + `/verifications?region_id=${regionA.id}`);
  const picker = page.getByLabel('Region job', { exact: true });
  // The picker names region jobs with their lattice and result, not "unnamed (id)".
  const option = await picker.locator(`option[value="${regionA.id}"]`).innerText();
  assert.equal(option, `e2e Table I (a) — 31 × 31 at 2 mm, ${regionA.result.permissible} of ${regionA.result.total} permissible`);
  await picker.selectOption(regionA.id);
  // The list's filter is a choice of region jobs, set from the address.
  const filter = page.getByLabel('Region', { exact: true });
  assert.equal(await filter.inputValue(), regionA.id);
  assert.match(await filter.locator(`option[value="${regionA.id}"]`).innerText(), /^e2e Table I/);

  const file = page.getByLabel('Bench file (CSV or JSON)', { exact: true });
  await file.setInputFiles({ name: 'bench-repeated.csv', mimeType: 'text/csv', buffer: Buffer.from(repeated) });
  const preview = page.locator('.bench-preview');
  await preview.waitFor();
  assert.equal(await preview.locator('.preview-rows').innerText(), '7');
  assert.equal(await preview.locator('.preview-off').innerText(), '2');
  assert.equal(await preview.locator('.preview-on').innerText(), '5');
  assert.equal(await preview.locator('.preview-duplicates').innerText(), '1');
  assert.equal(await preview.locator('.preview-outside').innerText(), '0');
  const verdict = await preview.locator('.preview-verdict').innerText();
  assert.match(verdict, /will refuse/);
  assert.match(verdict, /\/outcomes\/6: repeats the pose of \/outcomes\/0/);
  await shot(page, 'bench-preview-refused-1280');
  // Nothing was sent; the server says what the preview foretold.
  assert.equal((await api('GET', `/api/verifications?region_id=${regionA.id}`)).items.filter((v) => v.name === 'bench-repeated.csv').length, 0);
  const told = await fetch(`${base}/api/verifications?region_id=${regionA.id}`, {
    method: 'POST',
    headers: { 'content-type': 'text/csv', ...(token ? { authorization: `Bearer ${token}` } : {}) },
    body: repeated,
  });
  assert.equal(told.status, 422);
  assert.deepEqual((await told.json()).errors.map((e) => e.pointer), ['/outcomes/6']);
  await page.getByRole('button', { name: 'Cancel' }).click();
  assert.equal(await preview.count(), 0);

  // The file without the repeat: accepted, and the verification counts what the preview counted.
  await file.setInputFiles({ name: 'bench-preview.csv', mimeType: 'text/csv', buffer: Buffer.from(clean) });
  await preview.locator('.preview-verdict.accepted').waitFor();
  assert.equal(await preview.locator('.preview-rows').innerText(), '6');
  assert.equal(await preview.locator('.preview-duplicates').innerText(), '0');
  await shot(page, 'bench-preview-1280');
  await page.getByRole('button', { name: 'Submit upload' }).click();
  await page.waitForURL(/\/verifications\/[0-9a-f-]{36}$/);
  const v = await api('GET', `/api/verifications/${page.url().split('/').pop()}`);
  assert.equal(v.agreement.points, 6);
  assert.equal(v.agreement.simulated_off_lattice, 2);
  await page.close();
});

test('two regions compare side by side', { timeout: 90_000 }, async () => {
  regionD = await regionJob('e2e Table I (d)', Math.PI / 4);
  const page = await laptop.newPage();
  await page.goto(base + '/compare');
  await page.getByLabel(/^First/).selectOption(regionA.id);
  await page.getByLabel(/^Second/).selectOption(regionD.id);
  await page.waitForURL(/a=.*&b=|b=.*&a=/);
  await page.locator('.side').nth(1).waitFor();
  await page.locator('.side .region-plot svg').nth(1).waitFor();
  assert.equal(await page.locator('.side').count(), 2);
  const cmp = await api('GET', `/api/compare?a=${regionA.id}&b=${regionD.id}`);
  assert.match(await page.locator('.comparison').innerText(), new RegExp(`${cmp.comparison.shared} shared poses`));
  assert.equal(await page.locator('.comparison .only-b').innerText(), String(cmp.comparison.only_b.length));
  assert.ok(cmp.comparison.only_b.length > 0, '(d) permits poses (a) does not');
  const summaries = await page.locator('.side-summary').allInnerTexts();
  assert.match(summaries[0], new RegExp(`^${regionA.result.permissible} / `));
  assert.match(summaries[1], new RegExp(`^${regionD.result.permissible} / `));
  await page.waitForTimeout(300);
  await shot(page, 'compare-1280');
  await page.close();
  await phoneShot(`/compare?a=${regionA.id}&b=${regionD.id}`, 'compare', (p) => p.locator('.side .region-plot svg').nth(1).waitFor());
  await phoneShot('/', 'home', (p) => p.locator('.count .n').first().waitFor());
});

test('a frictional hand made in the form wedges in Fig. 4 at mu_c = 0.3, and the replay draws sticking and sliding contacts', { timeout: 180_000 }, async () => {
  const page = await laptop.newPage();
  // The hand form's defaults are Fig. 4's chuck (3 fingers, l0 = 30 mm, l_dot = -1.875 mm/s, theta_dot = pi/4).
  await page.goto(base + '/specs?tab=hands');
  await page.getByLabel('Name', { exact: true }).fill('e2e Fig. 4 normal tips');
  await page.getByLabel('Fingertip friction μ_c').fill('0.3');
  await page.getByLabel('Fingertip label').fill('normal');
  await page.getByRole('button', { name: 'Store hand' }).click();
  await page.getByText('Hand stored.').waitFor();
  const hands = await api('GET', `/api/hands?name=${encodeURIComponent('e2e Fig. 4 normal tips')}`);
  assert.equal(hands.total, 1);
  assert.deepEqual(hands.items[0].spec.fingers, { radius: 0.005, friction: 0.3, tip: 'normal' });
  await page.locator('.list td', { hasText: 'μ_c = 0.3, normal tips' }).first().waitFor();

  // A small region job with this hand, launched from the region form (uniform support left blank).
  await page.goto(base + '/regions');
  await page.getByLabel('Name', { exact: true }).fill('e2e Fig. 4 mu_c 0.3');
  await page.getByLabel('Object', { exact: true }).selectOption(ids['e2e disc']);
  await page.getByLabel(/^Hand/).selectOption(hands.items[0].id);
  await page.getByLabel('x min [mm]').fill('-20');
  await page.getByLabel('x max [mm]').fill('20');
  await page.getByLabel('y min [mm]').fill('-20');
  await page.getByLabel('y max [mm]').fill('20');
  await page.getByLabel('step [mm]').fill('10');
  await page.getByRole('button', { name: 'Launch region job' }).click();
  await page.waitForURL(/\/regions\/[0-9a-f-]{36}$/);
  const id = page.url().split('/').pop();
  const job = await waitForJob('regions', id, 120_000);
  assert.equal(job.status, 'completed');
  assert.equal(job.spec.support, undefined, 'blank support fields stay out of the document');

  // Fig. 4's initial pose, typed: the replay jams with wedged fingertips.
  await page.locator('.region-plot svg').first().waitFor();
  await page.getByLabel('x [mm]').fill('9');
  await page.getByLabel('y [mm]').fill('10');
  await page.getByRole('button', { name: 'Replay grasp' }).click();
  await page.locator('.replay-outcome strong', { hasText: 'jammed' }).waitFor({ timeout: 60_000 });
  assert.match(await page.locator('.replay-facts .wedged').innerText(), /^yes/);
  const sim = await api('GET', `/api/regions/${id}/replay?x=0.009&y=0.01&theta=0`);
  assert.equal(sim.wedged, true);
  assert.equal(await page.locator('.replay-facts .ambiguous').innerText(), String(sim.ambiguous_solves));
  const modes = { sticking: 0, sliding: 0 };
  for (const s of sim.trajectory) for (const c of s.contacts) if (c.mode in modes) modes[c.mode]++;
  assert.ok(modes.sticking > 0 && modes.sliding > 0, `both modes occur: ${JSON.stringify(modes)}`);
  assert.match(await page.locator('.mode-counts .count-sticking').innerText(), new RegExp(`${modes.sticking} sticking`));
  assert.match(await page.locator('.mode-counts .count-sliding').innerText(), new RegExp(`${modes.sliding} sliding`));
  await page.locator('.contact-legend', { hasText: 'centre of friction' }).waitFor();

  // Seek to instants with each mode: the frame draws that mode's arrows and cones, the table lists it.
  // The middle of a run of samples with a pressed contact in that mode (the slider snaps to its step).
  const runOf = (mode) => {
    const has = sim.trajectory.map((s) => s.t > 0.5 && s.contacts.some((c) => c.mode === mode && c.force > 0));
    const k = has.findIndex((_, i) => i >= 4 && has.slice(i - 4, i + 5).length === 9 && has.slice(i - 4, i + 5).every(Boolean));
    return k >= 0 ? sim.trajectory[k] : null;
  };
  for (const mode of ['sticking', 'sliding']) {
    const sample = runOf(mode);
    assert.ok(sample, `a run of ${mode} samples`);
    await page.locator('#replay-time').fill(String(sample.t));
    await page.locator(`.replay-plot svg g.force-${mode}`).first().waitFor();
    await page.locator(`.replay-plot svg g.cone-${mode}`).first().waitFor();
    await page.locator(`table.contacts tr.contact-${mode}`).first().waitFor();
    assert.equal(await page.locator('.replay-plot svg g.centre-of-friction').count(), 1);
    await page.waitForTimeout(200);
    await page.locator('.replay').screenshot({ path: path.join(SHOTS, `replay-friction-${mode}-1280.png`) });
  }
  await shot(page, 'region-replay-friction-1280');

  // Feet typed in mm reach the document in metres; a foot off the disc is an error beside the feet.
  await page.goto(base + '/regions');
  await page.getByLabel('Name', { exact: true }).fill('e2e Fig. 4 on feet');
  await page.getByLabel('Object', { exact: true }).selectOption(ids['e2e disc']);
  await page.getByLabel(/^Hand/).selectOption(hands.items[0].id);
  for (const [f, v] of [['x min [mm]', '-10'], ['x max [mm]', '10'], ['y min [mm]', '-10'], ['y max [mm]', '10']]) await page.getByLabel(f).fill(v);
  await page.getByLabel('step [mm]').fill('5');
  await page.getByLabel('Pressure under the part').selectOption('points');
  const feet = page.getByLabel(/^Feet/);
  await feet.fill('50, 0, 1');
  await page.getByRole('button', { name: 'Launch region job' }).click();
  const feetField = page.locator('.field', { has: feet });
  await feetField.locator('.field-error').waitFor();
  assert.match(await feetField.locator('.field-error').innerText(), /footprint/);
  await feet.fill('5, 0, 1\n-2.5, 4.33, 2');
  await page.getByRole('button', { name: 'Launch region job' }).click();
  await page.waitForURL(/\/regions\/[0-9a-f-]{36}$/);
  const onFeet = await api('GET', `/api/regions/${page.url().split('/').pop()}`);
  const pressure = onFeet.spec.support.pressure;
  assert.equal(pressure.kind, 'points');
  const want = [[0.005, 0, 1], [-0.0025, 0.00433, 2]];
  assert.equal(pressure.points.length, 2);
  pressure.points.forEach((p, i) => p.forEach((c, k) => assert.ok(Math.abs(c - want[i][k]) < 1e-12, `foot ${i}: ${p} (m)`)));
  await page.close();
  await phoneShot(`/regions/${id}`, 'region-friction', async (p) => {
    await p.locator('.region-plot svg').first().waitFor();
    await p.getByLabel('x [mm]').fill('9');
    await p.getByLabel('y [mm]').fill('10');
    await p.getByRole('button', { name: 'Replay grasp' }).click();
    await p.locator('.replay-outcome strong', { hasText: 'jammed' }).waitFor({ timeout: 60_000 });
    await p.locator('#replay-time').fill(String(runOf('sticking').t));
  });
});

test('the unit choice shows lengths and rates in mm and deg/s, then in m and rad/s, and typed values still reach the API in SI', { timeout: 60_000 }, async () => {
  const page = await laptop.newPage();
  try {
    await page.goto(base + '/specs?tab=objects');
    const disc = page.locator('.list tr', { hasText: 'e2e disc' });
    await disc.locator('td', { hasText: 'disc r = 10 mm' }).waitFor();
    assert.equal(await page.getByLabel('Length unit').inputValue(), 'mm');
    await page.getByLabel('Length unit').selectOption('m');
    await disc.locator('td', { hasText: 'disc r = 0.01 m' }).waitFor();
    // The form follows: its label and the value typed so far, converted.
    assert.equal(await page.getByLabel('Radius [m]').inputValue(), '0.01');
    await page.getByLabel('Name', { exact: true }).fill('e2e disc typed in m');
    await page.getByLabel('Radius [m]').fill('0.012');
    await page.getByRole('button', { name: 'Store object' }).click();
    await page.locator('.list td', { hasText: 'disc r = 0.012 m' }).waitFor();
    const typed = await api('GET', `/api/objects?name=${encodeURIComponent('e2e disc typed in m')}`);
    assert.equal(typed.items[0].spec.radius, 0.012);
    await page.getByRole('tab', { name: 'Hands' }).click();
    const fig4 = page.locator('.list tr', { hasText: 'e2e Fig. 4 normal tips' });
    await fig4.locator('td', { hasText: 'θ̇ = 45 deg/s' }).waitFor();
    assert.match(await fig4.innerText(), /l0 = 0\.03 m, l̇ = -0\.001875 m\/s/);
    await page.getByLabel('Angle unit').selectOption('rad');
    await fig4.locator('td', { hasText: 'θ̇ = 0.7854 rad/s' }).waitFor();
    assert.equal(await page.getByLabel('theta_dot [rad/s]').inputValue(), '0.785398163397');
    // Kept in this browser: a new page starts in m and rad.
    await page.goto(base + `/regions/${regionA.id}`);
    await page.locator('.lattice', { hasText: '31 × 31 at 0.002 m' }).waitFor();
    assert.match(await page.locator('.measure').innerText(), /m²$/);
    await page.getByLabel('x [m]').fill('0.009');
    await page.getByLabel('y [m]').fill('0.01');
    await page.getByRole('button', { name: 'Replay grasp' }).click();
    await page.getByRole('heading', { name: 'Replay from x = 0.009 m, y = 0.01 m' }).waitFor();
    await shot(page, 'region-units-m-1280');
    // Back to mm: the same region in mm, the replay's pose too.
    await page.getByLabel('Length unit').selectOption('mm');
    await page.locator('.lattice', { hasText: '31 × 31 at 2 mm' }).waitFor();
    await page.getByRole('heading', { name: 'Replay from x = 9 mm, y = 10 mm' }).waitFor();
  } finally {
    await page.evaluate(() => localStorage.removeItem('grasplab.units')).catch(() => {});
    await page.close();
  }
});

test('a JSON bench upload with a fingertip model shows the agreement by fingertip', { timeout: 120_000 }, async () => {
  // Table I (a): bearing tips judged by the region's frictionless model, normal tips by mu_c = 0.3.
  const { x0, y0, step } = regionA.result.grid;
  const outcomes = [];
  regionA.result.rows.forEach((row, k) => {
    for (let i = 0; i < row.length; i += 4) {
      if (!'GE'.includes(row[i]) || outcomes.length >= 24 || k % 4 !== 0) continue;
      const fingertip = outcomes.length % 2 ? 'normal' : 'bearing';
      outcomes.push({ x: +(x0 + i * step).toFixed(4), y: +(y0 + k * step).toFixed(4), success: row[i] === 'G', fingertip });
    }
  });
  assert.ok(outcomes.length >= 8, `enough outcomes: ${outcomes.length}`);
  const page = await laptop.newPage();
  await page.goto(base + `/verifications?region_id=${regionA.id}`);
  await page.getByLabel('Region job', { exact: true }).selectOption(regionA.id);
  await page.getByLabel('Name', { exact: true }).fill('e2e fingertips');
  await page.getByRole('button', { name: 'Add fingertip model' }).click();
  assert.equal(await page.getByLabel('Fingertip label').inputValue(), 'normal');
  await page.getByLabel('Friction μ_c').fill('0.3');
  await page.locator('.models-json', { hasText: '{"normal":{"friction":0.3}}' }).waitFor();
  await page.screenshot({ path: path.join(SHOTS, 'bench-upload-models-1280.png'), fullPage: true });
  await page
    .getByLabel('Bench file (CSV or JSON)', { exact: true })
    .setInputFiles({ name: 'bench-fingertips.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify({ outcomes })) });
  assert.equal(await page.locator('.preview-rows').innerText(), String(outcomes.length));
  assert.match(await page.locator('.preview-tips').innerText(), /bearing \(\d+\), normal \(\d+\)|normal \(\d+\), bearing \(\d+\)/);
  await page.getByRole('button', { name: 'Submit upload' }).click();
  await page.waitForURL(/\/verifications\/[0-9a-f-]{36}$/);
  const vid = page.url().split('/').pop();
  await page.getByRole('heading', { name: 'Verification e2e fingertips' }).waitFor();
  const v = await api('GET', `/api/verifications/${vid}`);
  assert.deepEqual(Object.keys(v.agreement.by_fingertip).sort(), ['bearing', 'normal']);
  for (const o of v.outcomes) assert.equal(o.model, o.fingertip === 'normal' ? 'normal' : '', 'each label with its own model');
  const table = page.locator('table.by-fingertip');
  await table.waitFor();
  for (const [tip, c] of Object.entries(v.agreement.by_fingertip)) {
    const row = table.locator(`tr[data-fingertip="${tip}"]`);
    assert.equal(await row.locator('.tip-accuracy').innerText(), `${(c.accuracy * 100).toFixed(1)} %`);
    assert.equal(await row.locator('.tp').innerText(), String(c.true_positive));
    assert.equal(await row.locator('.fn').innerText(), String(c.false_negative));
  }
  assert.match(await table.locator('tr[data-fingertip="normal"] .model').innerText(), /its own/);
  assert.match(await table.locator('tr[data-fingertip="bearing"] .model').innerText(), /region/);
  // Bearing outcomes copy the frictionless region: they agree everywhere.
  assert.equal(v.agreement.by_fingertip.bearing.accuracy, 1);
  await page.locator('.bench-plot svg').nth(1).waitFor();
  await page.waitForTimeout(300);
  await shot(page, 'bench-fingertips-1280');
  await page.close();
  await phoneShot(`/verifications/${vid}`, 'bench-fingertips', (p) => p.locator('table.by-fingertip').waitFor());
});

test('a calibration started from a verification made at mu_c = 0.3 recovers it, the page shows the API\'s numbers, and Apply stores the hand', { timeout: 240_000 }, async () => {
  // Table I (a) on a small lattice: the region the bench is checked against has frictionless tips; the
  // bench outcomes are the cells of the same region mapped with mu_c = 0.3 (interference left out).
  const setup = {
    object: { shape: 'disc', radius: 0.01 },
    motion: { kind: 'chuck', fingers: 3, l0: 0.03, l_dot: -0.001875, theta_dot: 0 },
    grid: { x: [-0.016, 0.016], y: [-0.016, 0.016], step: 0.002 },
  };
  const region = await waitForJob('regions', (await api('POST', '/api/regions', { name: 'e2e calibration region', ...setup, fingers: { radius: 0.005 } })).id);
  const truth = await waitForJob('regions', (await api('POST', '/api/regions', { name: 'e2e bench model mu_c 0.3', ...setup, fingers: { radius: 0.005, friction: 0.3 } })).id);
  assert.equal(region.status, 'completed');
  assert.equal(truth.status, 'completed');
  const { x0, y0, step } = truth.result.grid;
  const outcomes = [];
  truth.result.rows.forEach((row, k) => {
    for (let i = 0; i < row.length; i++) {
      if (row[i] !== 'I') outcomes.push({ x: +(x0 + i * step).toFixed(6), y: +(y0 + k * step).toFixed(6), success: row[i] === 'G' });
    }
  });
  const v = await api('POST', '/api/verifications', { region_id: region.id, name: 'e2e bench at mu_c 0.3', outcomes });
  assert.ok(v.agreement.accuracy < 0.95, `the frictionless model disagrees with the bench: ${v.agreement.accuracy}`);

  const page = await laptop.newPage();
  // The token the first tests type into Settings (set here too, so this test also runs alone).
  if (token) await page.addInitScript((t) => localStorage.setItem('grasplab.token', t), token);
  await page.goto(base + '/calibrations');
  const picker = page.getByLabel('Verification', { exact: true });
  await picker.locator('option', { hasText: 'e2e bench at mu_c 0.3' }).waitFor({ state: 'attached' });
  const optionText = await picker.locator('option', { hasText: 'e2e bench at mu_c 0.3' }).innerText();
  assert.match(optionText, new RegExp(`${v.agreement.points} poses, accuracy`), 'the picker shows names and stats');
  assert.ok(!optionText.includes(v.id.slice(0, 8)), 'not the raw id');
  await picker.selectOption(v.id);
  await page.getByLabel('Name', { exact: true }).fill('e2e mu_c from the bench');
  await page.getByLabel('μ_c min').fill('0');
  await page.getByLabel('μ_c max').fill('1');
  await page.getByLabel('steps').fill('21');
  await page.getByLabel('Confidence level').fill('0.95');
  await page.screenshot({ path: path.join(SHOTS, 'calibration-start-1280.png'), fullPage: true });
  await page.getByRole('button', { name: 'Start calibration' }).click();
  await page.waitForURL(/\/calibrations\/[0-9a-f-]{36}$/);
  const id = page.url().split('/').pop();
  await page.locator('.progress-text').waitFor();
  await page.locator('.cal-estimate').waitFor({ timeout: 120_000 });
  const cal = await api('GET', `/api/calibrations/${id}`);
  assert.equal(cal.status, 'completed');
  const r = cal.result;
  assert.equal(await page.locator('.progress-text').innerText(), `${cal.progress.done} / ${cal.progress.total} profile steps`);

  // The estimate and the set: the truth recovered, and the page shows the API's numbers.
  const est = Number(await page.locator('.cal-estimate').getAttribute('data-value'));
  assert.equal(est, r.parameters.finger_friction);
  assert.ok(Math.abs(est - 0.3) <= 0.05, `estimate ${est}`);
  assert.ok(Math.abs(Number(await page.locator('.cal-estimate').innerText()) - est) < 1e-3, 'the shown estimate rounds the API\'s');
  const sets = JSON.parse(await page.locator('.cal-set').getAttribute('data-sets'));
  assert.deepEqual(sets, r.confidence.sets.finger_friction);
  assert.ok(sets.some(([a, b]) => a <= 0.3 && 0.3 <= b), `the set ${JSON.stringify(sets)} holds 0.3`);
  const shownSets = [...(await page.locator('.cal-set').innerText()).matchAll(/\[([-\d.e]+), ([-\d.e]+)\]/g)].map((m) => [Number(m[1]), Number(m[2])]);
  assert.equal(shownSets.length, r.confidence.sets.finger_friction.length);
  shownSets.forEach(([a, b], k) => {
    assert.ok(Math.abs(a - r.confidence.sets.finger_friction[k][0]) < 1e-3 && Math.abs(b - r.confidence.sets.finger_friction[k][1]) < 1e-3, `interval ${k}`);
  });
  assert.equal(Number(await page.locator('.cal-level').getAttribute('data-value')), r.confidence.level);
  assert.equal(Number(await page.locator('.cal-noise').getAttribute('data-value')), r.label_noise);
  assert.equal(await page.locator('.cal-cv').innerText(), `${(r.cross_validation.accuracy * 100).toFixed(1)} %`);
  assert.match(await page.locator('.cal-identified').innerText(), r.identified.finger_friction ? /^yes/ : /^not identified/);
  assert.equal(await page.locator('.cal-simulations').innerText(), r.simulations.toLocaleString('en-US'));
  // The agreement table, before and after.
  for (const key of ['accuracy', 'iou', 'true_positive', 'false_positive', 'true_negative', 'false_negative', 'compared']) {
    const row = page.locator(`table.cal-agreement tr[data-metric="${key}"]`);
    assert.equal(Number(await row.locator('td.before').getAttribute('data-value')), r.agreement.before[key], `before ${key}`);
    assert.equal(Number(await row.locator('td.after').getAttribute('data-value')), r.agreement.after[key], `after ${key}`);
  }
  assert.equal(await page.locator('tr[data-metric="accuracy"] td.after').innerText(), `${(r.agreement.after.accuracy * 100).toFixed(1)} %`);
  assert.equal(await page.locator('tr[data-metric="false_negative"] td.before').innerText(), String(r.agreement.before.false_negative));
  assert.ok(r.agreement.after.accuracy > r.agreement.before.accuracy);
  // The profile: a line, the threshold, a band per interval of the set, the estimate.
  const plot = page.locator('.profile-plot svg').first();
  await plot.locator('g.profile path').waitFor();
  assert.equal(await plot.locator('g.threshold line').count(), 1);
  assert.equal(await plot.locator('g.confidence-set rect').count(), r.confidence.sets.finger_friction.length);
  assert.equal(await plot.locator('g.estimate-mark circle').count(), 1);
  assert.equal(await plot.locator('g.profile-points circle').count(), r.profile.length);

  // Bench trials over R_g: before (the verification's region), after (a region job at the estimate).
  const before = page.locator('.cal-panel.before');
  const afterPanel = page.locator('.cal-panel.after .bench-plot svg');
  await before.locator('.bench-plot svg').first().waitFor();
  await afterPanel.first().waitFor({ timeout: 120_000 });
  const agreeing = (a) => `${a.true_positive + a.true_negative} of ${a.compared} trials agree`;
  assert.match(await before.locator('.panel-count').innerText(), new RegExp(agreeing(r.agreement.before)));
  assert.match(await page.locator('.cal-panel.after .panel-count').innerText(), new RegExp(agreeing(r.agreement.after)));
  // A second visit finds the same region job at the estimate (one per calibration).
  const afterJobs = (await api('GET', '/api/regions?limit=100')).items.filter((j) => j.name.includes('e2e mu_c from the bench'));
  assert.equal(afterJobs.length, 1);
  await page.waitForTimeout(300);
  await shot(page, 'calibration-1280');
  await page.reload();
  await page.locator('.cal-panel.after .bench-plot svg').first().waitFor({ timeout: 60_000 });
  assert.equal((await api('GET', '/api/regions?limit=100')).items.filter((j) => j.name.includes('e2e mu_c from the bench')).length, 1);
  const afterJob = await api('GET', `/api/regions/${afterJobs[0].id}`);
  assert.equal(afterJob.spec.fingers.friction, est);

  // Apply: a hand with the fitted friction, linked from the page.
  await page.getByLabel('Hand name').fill('e2e calibrated tips');
  await page.getByRole('button', { name: /^Apply/ }).click();
  await page.locator('.cal-applied').waitFor();
  const hands = await api('GET', `/api/hands?name=${encodeURIComponent('e2e calibrated tips')}`);
  assert.equal(hands.total, 1);
  assert.equal(hands.items[0].spec.fingers.friction, est);
  assert.equal(await page.locator('.cal-applied .applied-link').getAttribute('href'), `/api/hands/${hands.items[0].id}`);
  assert.equal(Number(await page.locator('.cal-applied .applied-friction').innerText()), est);
  await page.locator('.cal-applied').scrollIntoViewIfNeeded();
  await shot(page, 'calibration-applied-1280');

  // The list shows it; a long calibration can be cancelled from its page.
  await page.goto(base + '/calibrations');
  await page.locator('.list td a', { hasText: 'e2e mu_c from the bench' }).waitFor();
  await page.getByLabel('Verification', { exact: true }).selectOption(v.id);
  await page.getByLabel('μ_c max').fill('5');
  await page.getByLabel('steps').fill('401');
  await page.getByRole('button', { name: 'Start calibration' }).click();
  await page.waitForURL(/\/calibrations\/[0-9a-f-]{36}$/);
  const longId = page.url().split('/').pop();
  await page.locator('.badge.status-running').waitFor({ timeout: 30_000 });
  await shot(page, 'calibration-running-1280');
  await page.getByRole('button', { name: 'Cancel job' }).click();
  await page.locator('.badge.status-cancelled').waitFor({ timeout: 60_000 });
  assert.equal(await page.locator('.profile-plot').count(), 0, 'no result for a cancelled calibration');
  assert.equal((await api('GET', `/api/calibrations/${longId}`)).status, 'cancelled');
  await page.close();
  await phoneShot(`/calibrations/${id}`, 'calibration', (p) => p.locator('.cal-panel.after .bench-plot svg').first().waitFor({ timeout: 60_000 }));
});

/** Two discs and a square for two finger counts and two radii (the integration tests' small family). */
const SMALL_FAMILY = {
  parts: [
    { name: 'washer', object: { shape: 'disc', radius: 0.01 }, ra: { shape: 'disc', center: [0.0, 0.0], radius: 0.003 }, weight: 2 },
    { name: 'pin', object: { shape: 'disc', radius: 0.006 }, ra: { shape: 'disc', center: [0.0, 0.0], radius: 0.003 } },
    {
      name: 'nut',
      object: { shape: 'polygon', vertices: [[0.006, 0.0], [0.0, 0.006], [-0.006, 0.0], [0.0, -0.006]] },
      ra: { shape: 'disc', center: [0.0, 0.0], radius: 0.003 },
    },
  ],
  hands: { kind: 'chuck', fingers: [3, 4], finger_radius: [0.004, 0.006] },
  space: {
    l_dot: { min: -0.004, max: -0.002, step: 0.002 },
    theta_dot: { min: 0.0, max: 0.4, step: 0.4 },
    l0: { min: 0.022, max: 0.03, step: 0.004 },
  },
  grid_step: 0.0015,
};

test('a design pasted as a document runs; its page shows the API\'s candidates, best hand, figure and each part\'s Fig. 17', { timeout: 240_000 }, async () => {
  const page = await laptop.newPage();
  // The token, as the settings form keeps it (so that this test also runs on its own).
  await page.goto(base + '/');
  await page.evaluate((t) => localStorage.setItem('grasplab.token', t), token);
  await page.goto(base + '/designs');
  await page.getByRole('tab', { name: 'JSON document or paper example' }).click();
  // The paper-family example is offered; the small family is pasted.
  await page.getByLabel('Load a paper example').selectOption('design-family.json');
  const example = JSON.parse(await page.getByLabel('DesignSpec JSON document').inputValue());
  assert.equal(example.parts.length, 3);
  await page.getByLabel('DesignSpec JSON document').fill(JSON.stringify({ name: 'e2e design', ...SMALL_FAMILY }, null, 2));
  const started = Date.now();
  await page.getByRole('button', { name: 'Launch design' }).click();
  await page.waitForURL(/\/designs\/[0-9a-f-]{36}$/);
  const id = page.url().split('/').pop();
  await page.locator('.badge.status-completed').first().waitFor({ timeout: 200_000 });
  log(`design completed in ${((Date.now() - started) / 1000).toFixed(1)} s`);
  const job = await api('GET', `/api/designs/${id}`);
  assert.equal(job.result.certified, true);
  const rows = page.locator('table.candidates tbody tr');
  await rows.first().waitFor();
  assert.equal(await rows.count(), job.result.candidates.length, 'a row per candidate hand');
  for (const [k, c] of job.result.candidates.entries()) {
    assert.equal(await rows.nth(k).locator('td[data-label="Status"]').innerText(), c.status);
  }
  const best = job.result.best;
  assert.ok(best, 'the small family has a best hand');
  const bestText = await page.locator('.best-hand').innerText();
  assert.ok(bestText.includes(`${best.hand.fingers} fingers`), bestText);
  assert.equal(await page.locator('.design-certified').innerText(), 'yes: no candidate beats it');
  // The server's figures load: the candidates, and one Fig. 17 per part of the best hand.
  const loaded = (sel) => page.locator(sel).evaluateAll((imgs) => imgs.map((i) => i.complete && i.naturalWidth > 0));
  await page.locator('img.design-figure').waitFor();
  await page.waitForFunction(() => [...document.querySelectorAll('img.design-figure, img.part-figure')].every((i) => i.complete));
  assert.deepEqual(await loaded('img.design-figure'), [true]);
  const parts = await page.locator('img.part-figure');
  await parts.first().scrollIntoViewIfNeeded();
  await page.waitForFunction(() => [...document.querySelectorAll('img.part-figure')].every((i) => i.complete && i.naturalWidth > 0), null, { timeout: 30_000 });
  assert.deepEqual(await loaded('img.part-figure'), best.parts.map(() => true));
  const optima = await page.locator('.part-optimum').allInnerTexts();
  assert.equal(optima.length, best.parts.length);
  for (const [k, p] of best.parts.entries()) {
    for (const name of Object.keys(p.optimum.params)) assert.ok(optima[k].includes(name), `${p.name} shows ${name}`);
  }
  await shot(page, 'design-1280');
  // The list names it with its best hand.
  await page.goto(base + '/designs');
  const listed = page.locator('tr', { hasText: 'e2e design' });
  await listed.waitFor();
  assert.ok((await listed.innerText()).includes(`${best.hand.fingers} fingers`));
  await page.close();
  await phoneShot(`/designs/${id}`, 'design', (p) => p.locator('table.candidates').waitFor({ timeout: 30_000 }));
});
