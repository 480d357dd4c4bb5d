// make bench-web: both programs' defaults, native against the page in headless Chromium, and
// against a native build limited to 128-bit vectors (-march=x86-64-v2: SSE4.2, two doubles a
// vector, as WebAssembly's SIMD), one seed after another (for each seed: native, 128-bit native,
// the page), and the medians of the result line's train_seconds (time to solve: training until an
// evaluation passes, or the budget ends), rollout_us_per_step and update_us_per_sample.
// Wall times on a shared machine are noisy: read the medians, and run it more than once.
// usage: node tests/web/bench_web.js SEED...   (NODE_PATH must find playwright-core; NATIVE_128_DIR
// names the folder of the 128-bit programs, build/x86-64-v2 by default, skipped if absent)
'use strict';
const { execFileSync } = require('child_process');
const fs = require('fs');
const path = require('path');

const root = path.resolve(__dirname, '..', '..');
const seeds = process.argv.slice(2).length ? process.argv.slice(2) : ['1', '2', '3', '4', '5'];
const dir128 = path.resolve(root, process.env.NATIVE_128_DIR || 'build/x86-64-v2');
const field = (line, key) => { const m = new RegExp(' ' + key + '=(\\S+)').exec(line); return m ? m[1] : ''; };
const median = (xs) => { const s = xs.slice().sort((a, b) => a - b), n = s.length; return n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2; };
const timings = / (train_seconds|rollout_us_per_step|update_us_per_sample)=\S*/g;
const keys = ['train_seconds', 'rollout_us_per_step', 'update_us_per_sample'];

(async () => {
  const { chromium } = require('playwright-core');
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: ['--no-sandbox'] });
  const page = await browser.newPage();
  const url = 'file://' + path.join(root, 'web', 'index.html');
  const tables = [];
  for (const program of ['ppo_cartpole', 'ppo_pendulum']) {
    const builds = [['native', path.join(root, program)]];
    if (fs.existsSync(path.join(dir128, program))) builds.push(['native 128-bit', path.join(dir128, program)]);
    const lines = Object.fromEntries(builds.map(([name]) => [name, []]).concat([['Chromium', []]]));
    for (const seed of seeds) {
      for (const [name, binary] of builds)
        lines[name].push(execFileSync(binary, ['--seed', seed, '--quiet'], { encoding: 'utf8' }).trim().split('\n').pop());
      await page.goto(`${url}?program=${program}&seed=${seed}&run=1`);
      await page.waitForFunction(() => document.body.dataset.state === 'done' || document.body.dataset.state === 'failed', null, { timeout: 900000 });
      lines.Chromium.push((await page.textContent('#result')).trim());
      const reference = lines.native[lines.native.length - 1].replace(timings, '');
      const differ = Object.keys(lines).filter((name) => lines[name][lines[name].length - 1].replace(timings, '') !== reference);
      console.log(`${program} seed ${seed}: ` + Object.keys(lines).map((name) => `${name} ${field(lines[name][lines[name].length - 1], 'train_seconds')} s`).join(', ') +
                  `, ${field(lines.native[lines.native.length - 1], 'env_steps')} steps` + (differ.length ? ` (RESULT LINES DIFFER: ${differ.join(', ')})` : ''));
    }
    tables.push([program, Object.fromEntries(Object.entries(lines).map(([name, ls]) => [name, keys.map((k) => median(ls.map((l) => +field(l, k))))]))]);
  }
  await browser.close();
  console.log(`\nmedians over seeds ${seeds.join(', ')} (wall times vary on a shared machine); in brackets, Chromium's time over each native build's:`);
  for (const [program, builds] of tables) {
    console.log(`${program}:`);
    keys.forEach((key, k) => {
      const web = builds.Chromium[k];
      const cells = Object.entries(builds).map(([name, v]) => `${name} ${v[k]}` + (name === 'Chromium' ? '' : ` (${(web / v[k]).toFixed(1)}x)`));
      console.log(`  ${key.padEnd(21)} ${cells.join(', ')}`);
    });
  }
})().catch((e) => { console.error(e); process.exit(1); });
