// The replay in a real browser: headless Chromium (Debian's), driven by
// playwright-core. Runs `dangerfield sim` on a short scenario, opens its
// replay.html from disk, and checks what a user would: no console error, the
// robot, the person and the plot are there, moving the time slider moves the
// robot and the plot's cursor, play advances time. Saves a screenshot.
//   node replay_test.mjs --cli DANGERFIELD --scenario S.yaml --out DIR
//        [--chromium /usr/bin/chromium] [--screenshot FILE] [--shot-time S]
//   node replay_test.mjs --page DIR/replay.html [...]   (a page already written)
// Exit codes: 0 pass, 1 fail, 77 skipped (no Chromium).
import { spawnSync } from 'node:child_process';
import { accessSync, constants, existsSync, mkdirSync, statSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const browserPath = args.chromium || '/usr/bin/chromium';
try {
  accessSync(browserPath, constants.X_OK);
} catch {
  console.log(`SKIP: no Chromium at ${browserPath}; install Debian's chromium (scripts/install-deps.sh)`);
  process.exit(77);
}
for (const need of args.page ? [] : ['cli', 'scenario', 'out'])
  if (!args[need]) {
    console.error(`usage: missing --${need}`);
    process.exit(2);
  }

let failures = 0;
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
};

// The run.
if (!args.page) {
  mkdirSync(args.out, { recursive: true });
  const sim = spawnSync(args.cli, ['sim', args.scenario, '--out', args.out], { encoding: 'utf8' });
  if (sim.status !== 0) {
    console.error(sim.stdout, sim.stderr);
    console.error(`FAIL dangerfield sim exited with ${sim.status}`);
    process.exit(1);
  }
}
const page_path = resolve(args.page || join(args.out, 'replay.html'));
check(existsSync(page_path), `the page ${page_path} exists`);
if (!existsSync(page_path)) process.exit(1);
console.log(`     ${(statSync(page_path).size / 1e6).toFixed(2)} MB`);

const browser = await chromium.launch({
  executablePath: browserPath,
  headless: true,
  // Root in CI needs --no-sandbox; WebGL without a GPU: SwiftShader.
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, offline: true });
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => {
    if (!r.url().startsWith('file:')) requests.push(r.url());
  });
  await page.goto(pathToFileURL(page_path).href);
  await page.waitForFunction(() => window.dangerfieldViewer !== undefined, null, { timeout: 30000 });
  await page.waitForTimeout(300);

  const scene = await page.evaluate(() => window.dangerfieldViewer.scene());
  const replay = await page.evaluate(() => ({
    links: window.DANGERFIELD_REPLAY.links.length,
    frames: window.DANGERFIELD_REPLAY.frames,
    duration: window.DANGERFIELD_REPLAY.duration_s,
    cellTriangles: window.DANGERFIELD_REPLAY.cell.triangles,
  }));
  check(scene.robotLinks === replay.links && replay.links > 0, `the robot's ${replay.links} links are in the scene`);
  check(scene.personParts === 10, 'the person: 4 arm capsules, torso, head, 4 leg capsules');
  check(scene.target && scene.slice, 'the target waypoint and the field slice');
  // The machine-tending cell: two boxes (12 triangles each) and the machine (108).
  check(
    scene.cellTriangles === replay.cellTriangles && replay.cellTriangles === 132,
    `the cell: ${scene.cellTriangles} of ${replay.cellTriangles} triangles drawn (132 expected)`,
  );
  check(scene.plotWidth > 100, 'the DF plot is drawn');
  check(replay.frames > 100, `${replay.frames} frames`);

  // The slider: click it with the mouse where the arm is furthest from where it starts.
  const far = await page.evaluate(() => {
    const { links_mm } = window.dangerfieldViewer.arrays();
    const per = links_mm.length / window.DANGERFIELD_REPLAY.frames;
    let best = 0;
    let bestMove = -1;
    for (let i = 0; i < window.DANGERFIELD_REPLAY.frames; ++i) {
      let m = 0;
      for (let k = 0; k < per; ++k) m = Math.max(m, Math.abs(links_mm[i * per + k] - links_mm[k]));
      if (m > bestMove) [best, bestMove] = [i, m];
    }
    return best / (window.DANGERFIELD_REPLAY.frames - 1);
  });
  const before = await page.evaluate(() => ({
    frame: window.dangerfieldViewer.frame(),
    ends: window.dangerfieldViewer.linkEnds(),
    cursor: window.dangerfieldViewer.cursorX(),
    time: document.getElementById('time').textContent,
  }));
  const box = await page.locator('#slider').boundingBox();
  await page.mouse.click(box.x + far * box.width, box.y + box.height / 2);
  await page.waitForTimeout(200);
  const after = await page.evaluate(() => ({
    frame: window.dangerfieldViewer.frame(),
    ends: window.dangerfieldViewer.linkEnds(),
    cursor: window.dangerfieldViewer.cursorX(),
    time: document.getElementById('time').textContent,
    state: window.dangerfieldViewer.state(),
    personVisible: window.dangerfieldViewer.scene().personVisible,
  }));
  let moved = 0;
  before.ends.forEach((e, i) => e.forEach((v, k) => (moved = Math.max(moved, Math.abs(v - after.ends[i][k])))));
  check(after.frame > before.frame, `the slider moved the replay: frame ${before.frame} -> ${after.frame} (${after.time})`);
  check(moved > 0.01, `the robot's pose changed (largest link end move ${moved.toFixed(3)} m)`);
  check(after.cursor - before.cursor > 10, `the plot's cursor followed (${before.cursor.toFixed(0)} -> ${after.cursor.toFixed(0)} px)`);
  check(after.state.length > 0, `the state is shown (${after.state})`);

  // A time with the person in the cell: the person is drawn.
  // With --people N: every one of them is in the scene, all drawn at once.
  const people = Number(args.people || 1);
  const seen = await page.evaluate((n) => {
    const v = window.dangerfieldViewer;
    const times = window.DANGERFIELD_REPLAY.duration_s;
    let most = 0;
    let sp = 0;
    for (let k = 1; k <= 40; ++k) {
      v.seek((k / 41) * times);
      most = Math.max(most, v.scene().peopleVisible);
      sp = Math.max(sp, v.scene().protectiveSeparation);
    }
    return { most, sp, slots: v.scene().people };
  }, replay.frames);
  check(seen.sp > 0.05 && seen.sp < 3, `S_p is drawn about the arm (up to ${seen.sp.toFixed(2)} m)`);
  check(seen.slots === people, `${seen.slots} people in the scene (${people} expected)`);
  check(seen.most === people, `the people are drawn when tracked (${seen.most} at once at most)`);

  // Clicking the plot seeks there, and play advances time.
  const plotBox = await page.locator('#plot-canvas').boundingBox();
  await page.mouse.click(plotBox.x + 0.25 * plotBox.width, plotBox.y + plotBox.height / 2);
  const t_plot = await page.evaluate(() => window.dangerfieldViewer.time());
  check(Math.abs(t_plot - 0.25 * replay.duration) < 0.1 * replay.duration, `clicking the plot seeks (t = ${t_plot.toFixed(1)} s)`);
  await page.click('#play');
  await page.waitForTimeout(700);
  await page.click('#play');
  const t_played = await page.evaluate(() => window.dangerfieldViewer.time());
  check(t_played > t_plot + 0.2, `play advances time (${t_plot.toFixed(2)} -> ${t_played.toFixed(2)} s)`);

  // A picture of the moment of the largest field (the person nearest), for people and the README.
  await page.evaluate((t) => {
    const v = window.dangerfieldViewer;
    if (t >= 0) return v.seek(t);
    const { df, t: times } = window.dangerfieldViewer.arrays();
    let best = 0;
    for (let i = 0; i < df.length; ++i) if (df[i] > df[best]) best = i;
    v.seek(times[best]);
  }, Number(args['shot-time'] ?? -1));
  await page.waitForTimeout(300);
  if (args.screenshot) {
    await page.screenshot({ path: args.screenshot });
    console.log(`     screenshot ${args.screenshot}`);
  }
  check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
  check(requests.length === 0, `no network requests${requests.length ? ': ' + requests.join(' ') : ''}`);
} finally {
  await browser.close();
}
console.log(failures === 0 ? 'PASS' : `${failures} check(s) failed`);
process.exit(failures === 0 ? 0 : 1);
