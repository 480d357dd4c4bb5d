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
//     replay. Every time the page draws its curve, while training and at the end, the test reads
//     what it drew: each evaluation point must be where its true step puts it (the native run's
//     --stats: the steps after that update), read back from the canvas's pixels, and the axes may
//     grow but never shrink. Every live replay the program wrote must be kept, and on CartPole the
//     learning is played back in order when training ends. A screenshot of the Pendulum run is
//     saved to web/screenshot.png. The page's faults stay fixed: every column of the statistics
//     fits its box, no key=value token of the result line is broken, the curve has its y label,
//     and Pendulum's curve grows while it trains.
//  3. The page as a lab: three runs with values changed in the form (--set, from the URL) give the
//     native program's result line with the same --set; two experiments of tutorial chapter 5,
//     opened from their links, show the seed=1 line the chapter quotes; two runs compared on one
//     chart are named by what differs (web/compare.png).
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
// What the native program says of a run: the steps after each update (--stats) and each
// periodic evaluation's update and mean return, as printed (one decimal, what the page reads).
function nativeTruth(program, seed) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ppo-web-truth-'));
  const stats = path.join(dir, 'stats.csv');
  const output = run(path.join(root, program), ['--seed', seed, '--stats', stats], root);
  const steps = {};
  fs.readFileSync(stats, 'utf8').trim().split('\n').slice(1).forEach((l) => { const [u, s] = l.split(','); steps[+u] = +s; });
  fs.rmSync(dir, { recursive: true, force: true });
  const evaluations = [...output.matchAll(/^\s+update (\d+): evaluation over \d+ episodes, mean return (\S+)$/gm)].map((m) => [+m[1], +m[2]]);
  return { steps, evaluations };
}

// Runs in the page before its own script: after every drawing of the curve (the page sets the
// canvas's data-axis each time) it keeps what the page says it drew and whether the canvas holds
// an evaluation's orange dot where the true step puts it: four pixels 4 px from its centre (the
// dot's radius is 6; the 2 px line between dots cannot cover all four).
function recordDrawings(truthSteps) {
  window.drawings = [];
  document.addEventListener('DOMContentLoaded', () => {
    const canvas = document.getElementById('curve');
    new MutationObserver(() => {
      const axis = JSON.parse(canvas.dataset.axis), drawn = JSON.parse(canvas.dataset.evaluations);
      const g = canvas.getContext('2d');
      const orangeAt = (x, y) => { const p = g.getImageData(Math.round(x), Math.round(y), 1, 1).data; return p[0] > 200 && p[1] > 60 && p[1] < 110 && p[2] < 40; };
      const atTrueStep = drawn.map(([update, , mean]) => {
        const x = axis.left + (axis.right - axis.left) * truthSteps[update] / axis.xMax;
        const y = axis.top + (axis.bottom - axis.top) * (axis.yMax - mean) / (axis.yMax - axis.yMin);
        return [[4, 0], [-4, 0], [0, 4], [0, -4]].every(([dx, dy]) => orangeAt(x + dx, y + dy));
      });
      const logged = (document.getElementById('log').textContent.match(/: evaluation over /g) || []).length;
      window.drawings.push({ state: document.body.dataset.state, axis, drawn, atTrueStep, logged, progress: +canvas.dataset.progress });
    }).observe(canvas, { attributes: true, attributeFilter: ['data-axis'] });
  });
}

// takenWhileTraining: how many times the page took in the program's output before its result
// line; a run over before the second has no drawing with evaluations to show while it trains.
function checkDrawings(what, drawings, truth, takenWhileTraining) {
  const mean = Object.fromEntries(truth.evaluations);
  const running = drawings.filter((d) => d.state === 'running');
  const midRun = running.filter((d) => d.drawn.length > 0);
  if (takenWhileTraining >= 2)
    check(midRun.length > 0, what + ': evaluation points drawn while training (' + midRun.length + ' of ' + drawings.length + ' drawings)');
  else console.log(`  (${what}: its output taken in once before the end: no drawing while training to check)`);
  const misplaced = [];
  drawings.forEach((d, i) => d.drawn.forEach(([update, steps, m], j) => {
    if (steps !== truth.steps[update] || m !== mean[update] || !d.atTrueStep[j])
      misplaced.push(`drawing ${i} (${d.state}): update ${update} drawn at step ${steps}, return ${m}; true step ${truth.steps[update]}, return ${mean[update]}` +
                     (d.atTrueStep[j] ? '' : '; no orange dot there on the canvas'));
  }));
  check(misplaced.length === 0, what + ': every evaluation point drawn at its true step, while training and at the end',
        '  ' + misplaced.slice(0, 5).join('\n  '));
  const late = running.filter((d) => d.drawn.length !== d.logged);
  check(late.length === 0, what + ': every evaluation printed so far is drawn, while training',
        late.slice(0, 3).map((d) => `  ${d.logged} printed, ${d.drawn.length} drawn`).join('\n'));
  const last = drawings[drawings.length - 1];
  check(last && last.drawn.length === truth.evaluations.length, what + ': at the end, all ' + truth.evaluations.length + ' evaluations drawn');
  const shrunk = [];
  for (let i = 1; i < drawings.length; i++) {
    const a = drawings[i - 1].axis, b = drawings[i].axis;
    if (b.xMax < a.xMax || b.yMin > a.yMin || b.yMax < a.yMax)
      shrunk.push(`drawing ${i} (${drawings[i].state}): x up to ${a.xMax} -> ${b.xMax}, y ${a.yMin}..${a.yMax} -> ${b.yMin}..${b.yMax}`);
  }
  check(shrunk.length === 0, what + ': the curve\'s axes never shrink (' + drawings.length + ' drawings)', '  ' + shrunk.slice(0, 5).join('\n  '));
}

// The page's faults a learner met, each checked where it showed.
async function checkFaults(page, what) {
  const fit = await page.evaluate(() => {
    const box = document.getElementById('stats-box'), table = document.getElementById('stats');
    return { table: table.scrollWidth, box: box.clientWidth, columns: table.rows[0] ? table.rows[0].cells.length : 0 };
  });
  check(fit.columns > 0 && fit.table <= fit.box, what + ': every column of the statistics fits its box (' + fit.columns + ' columns)',
        `  table ${fit.table} px wide, box ${fit.box} px`);
  const broken = await page.evaluate(() => Array.from(document.querySelectorAll('#result span'))
    .filter((s) => s.getClientRects().length !== 1).map((s) => s.textContent));
  const tokens = await page.evaluate(() => document.querySelectorAll('#result span').length);
  check(tokens > 10 && broken.length === 0, what + ': no token of the result line is broken across lines (' + tokens + ' tokens)', '  ' + broken.join(' '));
  const yLabel = await page.evaluate(() => {  // dark pixels left of the tick labels, mid-height: the rotated "return"
    const c = document.getElementById('curve'), g = c.getContext('2d'), mid = Math.round(c.height / 2);
    const d = g.getImageData(6, mid - 40, 20, 80).data;
    let dark = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 128 && d[i] < 120) dark++;
    return dark;
  });
  check(yLabel > 20, what + ': the curve\'s y axis is labelled (' + yLabel + ' dark pixels where its label goes)');
  const graph = await page.evaluate(() => { const img = document.querySelector('#graph-box img'); return img ? img.naturalWidth : 0; });
  check(graph > 0, what + ': one sample\'s graph (--graph) is shown');
}

// Runs the page at `query` to its end; returns what it shows.
async function pageRun(browser, url, query) {
  const page = await browser.newPage({ viewport: { width: 1360, height: 1100 } });
  await page.goto(url + '?' + query);
  await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 60000 });
  await page.waitForFunction(() => document.body.dataset.state !== 'running', null, { timeout: 600000 });
  const shown = {
    state: await page.evaluate(() => document.body.dataset.state),
    result: (await page.textContent('#result')).trim(),
    command: (await page.textContent('#command')).trim(),
  };
  return { page, shown };
}
// The native program's result line for the page's command ("./ppo_cartpole --seed 1 --set ..."),
// run as the page shows it.
function nativeOf(command) {
  const words = command.split(/\s+/);
  return resultLine(run(path.join(root, words[0].replace('./', '')), words.slice(1).concat(['--quiet']), root));
}
// Chapter 5's experiments with a change and VERBOSE=1: the command's changes, its link, and the
// seed=1 result line the chapter quotes.
function chapterExperiments() {
  const text = fs.readFileSync(path.join(root, 'tutorial', '05-hyperparameter-tuning.md'), 'utf8');
  const found = [];
  for (const block of text.matchAll(/```console check\n([\s\S]*?)\n```\n(.*)/g)) {
    const links = [...block[2].matchAll(/\[([^\]]+)\]\(\.\.\/web\/index\.html\?([^)]+)\)/g)];
    for (const command of block[1].split(/^\$ /m).slice(1)) {
      const m = /^VERBOSE=1 tutorial\/experiment\.sh \S+\.cpp ([^\n(]*?)\s*(\(\d[^)]*\))?\n/.exec(command);
      const seed1 = /^result .* seed=1 .*$/m.exec(command);
      if (!m || !m[1] || /--/.test(m[1]) || !seed1) continue;
      const link = links.find((l) => l[1] === m[1]);
      if (link) found.push({ changes: m[1], query: link[2].replace(/&amp;/g, '&'), quoted: seed1[0] });
    }
  }
  return found;
}

async function labTests(browser, fileUrl) {
  // Values changed in the form (from the URL's set=NAME=VALUE): the native program with the same --set.
  const settings = [
    'program=ppo_cartpole&seed=1&set=clip_range=0.1',
    'program=ppo_pendulum&seed=2&set=learning_rate_critic=1e-2&set=normalize_rewards=false&flags=--steps%2016384',
    'program=ppo_cartpole&preset=cleanrl&seed=2&set=update_epochs=2&set=gamma=0.95&flags=--steps%204096%20--eval-episodes%205',
  ];
  for (const query of settings) {
    const { page, shown } = await pageRun(browser, fileUrl, query + '&run=1');
    const what = 'the page, ' + shown.command;
    const sets = [...query.matchAll(/(?:^|&)set=([^&]+)/g)].map((m) => '--set ' + decodeURIComponent(m[1]));
    check(sets.every((s) => shown.command.includes(s)), what + ': the form passed every value of the URL as --set', '  ' + sets.join(' '));
    const native = nativeOf(shown.command);
    check(shown.state === 'done' && withoutTimings(shown.result) === withoutTimings(native), what + ': the native result line with the same --set',
          `  native: ${withoutTimings(native)}\n  page:   ${withoutTimings(shown.result)}`);
    await page.close();
  }
  // Two of chapter 5's experiments, from their links: the seed=1 line the chapter quotes.
  const experiments = chapterExperiments();
  check(experiments.length >= 2, 'tutorial chapter 5: experiments with their seed=1 line and a link to the page (' + experiments.length + ')');
  for (const e of experiments.slice(0, 2)) {
    const { page, shown } = await pageRun(browser, fileUrl, e.query);
    check(withoutTimings(shown.result) === withoutTimings(e.quoted), `chapter 5's ${e.changes}, on the page: the seed=1 line the chapter quotes`,
          `  chapter: ${withoutTimings(e.quoted)}\n  page:    ${withoutTimings(shown.result)}`);
    await page.close();
  }
  // Two runs on one chart, named by what differs.
  const { page } = await pageRun(browser, fileUrl, 'program=ppo_cartpole&seed=1&run=1');
  await page.evaluate(() => { const i = document.querySelector('[data-name="clip_range"]'); i.value = '0.1'; i.oninput(); });
  await page.click('#train');
  await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 60000 });
  await page.waitForFunction(() => document.body.dataset.state !== 'running', null, { timeout: 600000 });
  const legend = await page.evaluate(() => document.body.dataset.legend);
  check(legend === JSON.stringify(['defaults', 'clip_range=0.1']), 'two runs kept on one chart, named by what differs', '  legend: ' + legend);
  await page.locator('#curve-box').screenshot({ path: path.join(root, 'web', 'compare.png') });
  console.log('saved web/compare.png');
  await page.close();
}

async function browserTests() {
  const { chromium } = require('playwright-core');
  // --no-sandbox: CI runs as root, where Chromium's sandbox refuses to start.
  const browser = await chromium.launch({ executablePath: chromiumPath, args: ['--no-sandbox'] });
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
    const truth = nativeTruth(program, seed);
    const page = await browser.newPage({ viewport: { width: 1360, height: 1100 } });
    await page.addInitScript(recordDrawings, truth.steps);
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
    const takes = (await page.evaluate(() => document.body.dataset.outputTaken)).split(',').map((t) => t.split(':'));
    checkDrawings(what, await page.evaluate(() => window.drawings), truth, takes.filter((t) => t.length === 1).length);
    // The program writes a live replay after update 1 and after every update that evaluates.
    const written = [...new Set([1].concat(truth.evaluations.map((e) => e[0])))].join(',');
    const kept = await page.evaluate(() => Array.from(document.querySelectorAll('#episodes button'), (b) => b.textContent));
    const keptUpdates = kept.filter((t) => /^update /.test(t)).map((t) => /^update (\d+)/.exec(t)[1]).join(',');
    check(keptUpdates === written, what + ': every live replay the program wrote is kept (updates ' + written + ')', '  kept: ' + keptUpdates);
    const livesTaken = (await page.evaluate(() => document.body.dataset.livesTaken)).split(',').filter((x) => x).length;
    check(livesTaken === written.split(',').length, what + `: each live replay was taken in with the output (${livesTaken} of ${written.split(',').length})`);
    check(kept.length > 0 && /^trained: /.test(kept[kept.length - 1]), what + ': the trained agent\'s episode is kept last', '  ' + kept.slice(-1));
    // Each program's WebAssembly compiled once, by the page's first worker of it, and trained one
    // update at load (exit 0) before this run: every later worker ran that compiled module.
    const compiled = await page.evaluate(() => document.body.dataset.compiled), warmed = await page.evaluate(() => document.body.dataset.warmedUp);
    check(compiled === 'ppo_cartpole,ppo_pendulum' || compiled === 'ppo_pendulum,ppo_cartpole',
          what + ': each program compiled once for the page, every later run given the compiled module', '  compiled: ' + compiled);
    const other = program === 'ppo_cartpole' ? 'ppo_pendulum' : 'ppo_cartpole';
    check(warmed === `${other}:0,${program}:0`, what + ': each program warmed up at load, one update, exit 0, the chosen one last',
          '  warmed up: ' + warmed);
    // The current policy plays while training from LIVE_AFTER_MS on; a run over sooner is only
    // played back. (Near that moment either may be right: not checked.)
    const live = await page.evaluate(() => document.body.dataset.liveShown);
    const trainedMs = +(await page.evaluate(() => document.body.dataset.trainedMs)), liveAfter = await page.evaluate(() => LIVE_AFTER_MS);
    if (trainedMs < liveAfter)
      check(live === '', what + `: over in ${trainedMs} ms, under ${liveAfter}: no live replay shown while training, only played back`, '  shown after updates ' + live);
    else if (trainedMs > liveAfter + 100)
      check(live !== '', what + `: ${trainedMs} ms of training: the current policy was shown while training (after updates ${live})`);
    else console.log(`  (${what}: ${trainedMs} ms of training, too near ${liveAfter} ms to say whether a live replay was due)`);
    // What the program printed reaches the page in batches, at most every REFRESH_MS while it
    // trains (the result line and the end at once), and all of it, in order: the log is the
    // native program's output for the same command line, timings aside.
    const refresh = await page.evaluate(() => REFRESH_MS);
    const tooSoon = takes.filter((t, i) => i > 0 && t.length === 1 && +t[0] - +takes[i - 1][0] < refresh - 1);
    check(takes.length >= 2 && tooSoon.length === 0,
          what + `: the output was taken in at most every ${refresh} ms while training (${takes.length} times in ${trainedMs} ms)`,
          '  taken at (ms from the start): ' + takes.map((t) => t.join(':')).join(', '));
    const logged = (await page.textContent('#log')).split('\n');
    const command = logged[0].replace(/^\$ \.\//, '').split(' ');
    const masked = (lines) => lines.filter((l) => l !== '').map((l) => l.startsWith('result ') ? withoutTimings(l) :
      l.replace(/steps\/s +\d+/, 'steps/s *').replace(/\d+\.\d+ s\b/g, '* s'));
    const printed = masked(run(path.join(root, command[0]), command.slice(1), root).split('\n'));
    const mismatch = masked(logged.slice(1)).findIndex((l, i, shownLines) => l !== printed[i] || shownLines.length !== printed.length);
    check(mismatch < 0, what + `: the log is the native output of '${command.join(' ')}', line for line (${printed.length} lines)`,
          `  line ${mismatch + 1}: page '${masked(logged.slice(1))[mismatch]}', native '${printed[mismatch]}'`);
    if (program === 'ppo_cartpole') {
      // The learning played back: the kept episodes from update 1 on, in order (three of them).
      await page.waitForFunction(() => (document.body.dataset.filmShown || '').split(',').length >= 3, null, { timeout: 30000 });
      const film = (await page.evaluate(() => document.body.dataset.filmShown)).split(',').map(Number);
      const inOrder = film[0] === 1 && film.every((u, i) => i === 0 || u > film[i - 1]) && film.every((u) => written.split(',').includes(String(u)));
      check(inOrder, what + ': when training ends, the learning is played back in order (after updates ' + film.join(',') + ', ...)');
    }
    await checkFaults(page, what);
    if (program === 'ppo_pendulum') {
      const most = Math.max(...(await page.evaluate(() => window.drawings)).filter((d) => d.state === 'running').map((d) => d.progress));
      check(most >= 3, what + ': the training curve grows while training (' + most + ' progress points before the end)');
      await page.waitForTimeout(1500);  // the replay plays a little
      await page.screenshot({ path: path.join(root, 'web', 'screenshot.png'), fullPage: false });
      console.log('saved web/screenshot.png');
    }
    await page.close();
  }
  // The seed field reaches the program as it was typed, so the program's own check answers a bad
  // one as it does natively (exit 2, naming --seed); an empty field leaves the program's default.
  // (It was parseInt(...) || 0: 1e30 ran seed 1 and an empty field seed 0, both silently.)
  const page = await browser.newPage();
  await page.goto(fileUrl);
  for (const [typed, expected] of [['1e30', ['--seed', '1e30']], ['7', ['--seed', '7']], ['', []]]) {
    const argv = await page.evaluate((value) => { document.getElementById('seed').value = value; return commandLine(); }, typed);
    const seedFlags = argv.indexOf('--seed') >= 0 ? argv.slice(argv.indexOf('--seed'), argv.indexOf('--seed') + 2) : [];
    check(JSON.stringify(seedFlags) === JSON.stringify(expected), `the seed field '${typed}' is passed as ${JSON.stringify(expected)}`,
          JSON.stringify(argv));
  }
  await page.close();
  await labTests(browser, fileUrl);
  await browser.close();
  server.close();
}

browserTests().catch((e) => { failed++; console.log('FAILED  the browser tests: ' + (e && e.stack || e)); }).finally(() => {
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
});
