// make test-web: the page, in a real browser, gives the native programs' numbers.
//  1. Under node, the page's compiled programs (web/ppo_*.js) against the native ones
//     (./ppo_cartpole, ./ppo_pendulum): the result lines (timings removed), the training curves
//     (--csv, 17 digits) and the saved agents (--save, byte for byte) of short runs of both
//     programs and their presets.
//  2. In headless Chromium (Debian's, driven by playwright-core; no browser is downloaded), the page
//     web/index.html trains CartPole (seed 1) and Pendulum (seed 2) in its worker, opened as a
//     file, and CartPole (seed 3) served over HTTP (from 127.0.0.1); each result line must be the
//     native program's for the same seed, timings aside.
//     The page must stay responsive meanwhile (frames are drawn while training) and show the
//     replay. A screenshot of the Pendulum run is saved to web/screenshot.png.
// Prints "N passed, N failed" and exits 1 if any failed.
'use strict';
const { execFileSync } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');

const root = path.resolve(__dirname, '..', '..');
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
let passed = 0, failed = 0;
function check(ok, what, detail) {
  if (ok) { passed++; console.log('ok      ' + what); }
  else { failed++; console.log('FAILED  ' + what + (detail ? '\n' + detail : '')); }
}
const withoutTimings = (line) => line.replace(/ (train_seconds|rollout_us_per_step|update_us_per_sample)=\S*/g, '');
function resultLine(output) {
  const lines = output.split('\n').filter((l) => l.startsWith('result '));
  return lines.length ? lines[lines.length - 1] : '(no result line)';
}
function run(program, args, cwd) {
  return execFileSync(program, args, { cwd, encoding: 'utf8', maxBuffer: 64 << 20 });
}

// ---- 1. node against native ---------------------------------------------------------------------
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'ppo-web-'));
const nodeRuns = [
  ['ppo_cartpole', ['--seed', '2', '--quiet']],
  ['ppo_cartpole', ['--preset', 'cleanrl', '--seed', '5', '--steps', '2048', '--eval-episodes', '5', '--quiet']],
  ['ppo_pendulum', ['--seed', '1', '--steps', '12288', '--eval-episodes', '20', '--quiet']],
  ['ppo_pendulum', ['--preset', 'rltools-tanh', '--seed', '4', '--steps', '8192', '--eval-episodes', '5', '--quiet']],
  ['ppo_pendulum', ['--preset', 'cleanrl', '--seed', '3', '--steps', '4096', '--eval-episodes', '5', '--quiet']],
];
nodeRuns.forEach(([program, args], i) => {
  const files = (tag) => ['--csv', `${tag}${i}.csv`, '--save', `${tag}${i}.ckpt`];
  const native = run(path.join(root, program), args.concat(files('native')), work);
  const node = run(process.execPath, [path.join(root, 'web', program + '.js')].concat(args, files('node')), work);
  const what = `node web/${program}.js ${args.join(' ')}`;
  const a = withoutTimings(resultLine(native)), b = withoutTimings(resultLine(node));
  check(a === b, what + ': the native result line', `  native: ${a}\n  node:   ${b}`);
  for (const ext of ['csv', 'ckpt']) {
    const same = fs.readFileSync(path.join(work, `native${i}.${ext}`)).equals(fs.readFileSync(path.join(work, `node${i}.${ext}`)));
    check(same, `${what}: the native ${ext === 'csv' ? 'training curve (--csv)' : 'saved agent (--save)'}`);
  }
});
fs.rmSync(work, { recursive: true, force: true });

// ---- 2. the page in Chromium --------------------------------------------------------------------
async function browserTests() {
  const { chromium } = require('playwright-core');
  // --no-sandbox: CI runs as root, where Chromium's sandbox refuses to start.
  const browser = await chromium.launch({ executablePath: chromiumPath, args: ['--no-sandbox'] });
  const page = await browser.newPage({ viewport: { width: 1360, height: 1100 } });
  // The page opened as a file, and served by a static host (a server of files on 127.0.0.1 here).
  const server = require('http').createServer((request, response) => {
    const name = path.join(root, 'web', path.basename(new URL(request.url, 'http://localhost').pathname) || 'index.html');
    fs.readFile(name, (error, data) => {
      if (error) { response.writeHead(404); response.end(); return; }
      response.writeHead(200, { 'Content-Type': name.endsWith('.html') ? 'text/html' : 'text/javascript' });
      response.end(data);
    });
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  const fileUrl = 'file://' + path.join(root, 'web', 'index.html');
  const httpUrl = `http://127.0.0.1:${server.address().port}/index.html`;
  const pageRuns = [['ppo_cartpole', '1', fileUrl], ['ppo_cartpole', '3', httpUrl], ['ppo_pendulum', '2', fileUrl]];
  for (const [program, seed, pageUrl] of pageRuns) {
    await page.goto(`${pageUrl}?program=${program}&seed=${seed}&run=1`);
    await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 60000 });
    // Frames drawn while the worker trains: the main thread is free.
    const frames = await page.evaluate(() => new Promise((resolve) => {
      let n = 0; const t0 = performance.now();
      (function tick() { n++; if (performance.now() - t0 < 300 && document.body.dataset.state === 'running') requestAnimationFrame(tick); else resolve(n); })();
    }));
    await page.waitForFunction(() => document.body.dataset.state !== 'running', null, { timeout: 600000 });
    const state = await page.evaluate(() => document.body.dataset.state);
    const shown = (await page.textContent('#result')).trim();
    const native = resultLine(run(path.join(root, program), ['--seed', seed, '--quiet'], root));
    const what = `the page (${pageUrl.split(':')[0]}), ${program} --seed ${seed}`;
    check(state === 'done', what + ': trained to the end (exit code 0)', '  state: ' + state);
    check(withoutTimings(shown) === withoutTimings(native), what + ': the native result line',
          `  native: ${withoutTimings(native)}\n  page:   ${withoutTimings(shown)}`);
    check(frames >= 2, what + ': the page drew frames while training (' + frames + ' in 300 ms or until the end)');
    const progressLines = await page.evaluate(() => document.getElementById('log').textContent.split('\n').filter((l) => /^episode /.test(l)).length);
    check(progressLines > 0, what + ': the progress lines were shown (' + progressLines + ')');
    const statsRows = await page.evaluate(() => document.getElementById('stats').rows.length - 1);
    const updates = +(/ updates=(\d+)/.exec(native) || [0, -1])[1];
    check(statsRows === updates, what + ': a row of statistics for every update (' + statsRows + ' of ' + updates + ')');
    const live = await page.evaluate(() => +(document.body.dataset.liveReplays || 0));
    check(live >= 1, what + ': the current policy was shown while training (--live-replay, ' + live + ' episode(s))');
    const replay = await page.evaluate(() => !!document.querySelector('#agent-box img'));
    check(replay, what + ': the replay of the trained agent is shown');
    if (program === 'ppo_pendulum') {
      await page.waitForTimeout(1500);  // the replay plays a little
      await page.screenshot({ path: path.join(root, 'web', 'screenshot.png'), fullPage: false });
      console.log('saved web/screenshot.png');
    }
  }
  await browser.close();
  server.close();
}

browserTests().catch((e) => { failed++; console.log('FAILED  the browser tests: ' + (e && e.stack || e)); }).finally(() => {
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
});
