// make bench-web: time to solve (the result line's train_seconds: training until an evaluation
// passes, or the budget ends) of both programs' defaults, native against the page in headless
// Chromium, one seed after another (native, then the page, for each seed), and the medians.
// Wall times on a shared machine are noisy: read the medians, and run it more than once.
// usage: node tests/web/bench_web.js SEED...   (NODE_PATH must find playwright-core)
'use strict';
const { execFileSync } = require('child_process');
const path = require('path');

const root = path.resolve(__dirname, '..', '..');
const seeds = process.argv.slice(2).length ? process.argv.slice(2) : ['1', '2', '3', '4', '5'];
const field = (line, key) => { const m = new RegExp(' ' + key + '=(\\S+)').exec(line); return m ? m[1] : ''; };
const median = (xs) => { const s = xs.slice().sort((a, b) => a - b), n = s.length; return n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2; };

(async () => {
  const { chromium } = require('playwright-core');
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: ['--no-sandbox'] });
  const page = await browser.newPage();
  const url = 'file://' + path.join(root, 'web', 'index.html');
  const rows = [];
  for (const program of ['ppo_cartpole', 'ppo_pendulum']) {
    const native = [], web = [];
    for (const seed of seeds) {
      const n = execFileSync(path.join(root, program), ['--seed', seed, '--quiet'], { encoding: 'utf8' }).trim().split('\n').pop();
      await page.goto(`${url}?program=${program}&seed=${seed}&run=1`);
      await page.waitForFunction(() => document.body.dataset.state === 'done' || document.body.dataset.state === 'failed', null, { timeout: 900000 });
      const w = (await page.textContent('#result')).trim();
      const same = n.replace(/ (train_seconds|rollout_us_per_step|update_us_per_sample)=\S*/g, '') ===
                   w.replace(/ (train_seconds|rollout_us_per_step|update_us_per_sample)=\S*/g, '');
      console.log(`${program} seed ${seed}: native ${field(n, 'train_seconds')} s, Chromium ${field(w, 'train_seconds')} s, ` +
                  `${field(n, 'env_steps')} steps${same ? '' : ' (RESULT LINES DIFFER)'}`);
      native.push(+field(n, 'train_seconds'));
      web.push(+field(w, 'train_seconds'));
    }
    rows.push([program, median(native), median(web)]);
  }
  await browser.close();
  console.log(`\ntime to solve, median over seeds ${seeds.join(', ')} (wall times vary on a shared machine):`);
  console.log('program        native   Chromium   ratio');
  for (const [p, n, w] of rows) console.log(`${p.padEnd(13)} ${n.toFixed(2).padStart(6)} s ${w.toFixed(2).padStart(7)} s   ${(w / n).toFixed(1)}x`);
})().catch((e) => { console.error(e); process.exit(1); });
