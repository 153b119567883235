// The live view in a real browser: starts demtrackd on the simulated
// trainee (its view on a free port), opens the page in Debian's chromium
// (headless, driven over the DevTools protocol by playwright-core) and
// checks what an operator would see:
//   - the page and everything it loads without a console error;
//   - the WebSocket connects and frames arrive;
//   - the Agent's joints move between two looks;
//   - the device table has one row per device of the status JSON (nine on
//     the standard station: two gloves, seven trackers);
//   - during the automatic calibration, its step, countdown and the ghost
//     in the step's pose are shown;
//   - a control action is refused with a reason while calibration runs.
// Then the same page from `demtrack replay` of a short simulated recording:
// it loads without a console error, its Agent moves, and it lists the
// recorded devices and the recording's calibration step as it replays.
// Screenshots go to OUT/view.png and OUT/view-replay.png.
//
// Usage: node check.mjs DEMTRACKD DEMTRACK OUT   (chromium: $CHROMIUM or /usr/bin/chromium)
import { spawn } from "node:child_process";
import { existsSync, mkdirSync, writeFileSync } from "node:fs";
import { join, resolve } from "node:path";
import { chromium } from "playwright-core";

const [demtrackd, demtrack, outArg] = process.argv.slice(2);
const out = resolve(outArg);
mkdirSync(out, { recursive: true });
const browserPath = process.env.CHROMIUM || "/usr/bin/chromium";
const failures = [];
const t0 = Date.now();
const check = (ok, what) => {
  console.log(`${ok ? "ok  " : "FAIL"} [${((Date.now() - t0) / 1000).toFixed(1)} s] ${what}`);
  if (!ok) failures.push(what);
};

// A page with every console error, failed request and HTTP error collected.
async function openPage(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const consoleErrors = [];
  page.on("console", (m) => {
    if (m.type() === "error") consoleErrors.push(m.text());
  });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  page.on("requestfailed", (r) => consoleErrors.push(`request failed: ${r.url()}`));
  page.on("response", (r) => {
    if (r.status() >= 400) consoleErrors.push(`HTTP ${r.status()}: ${r.url()}`);
  });
  await page.goto(url, { waitUntil: "load" });
  return { page, consoleErrors };
}

// Runs a program, collecting its output; resolves with its exit code.
function start(program, args) {
  const child = spawn(program, args, { stdio: ["ignore", "pipe", "pipe"] });
  const p = { child, log: "" };
  child.stdout.on("data", (d) => (p.log += d));
  child.stderr.on("data", (d) => (p.log += d));
  p.exited = new Promise((r) => child.on("exit", (code) => r(code)));
  return p;
}

// Joints that moved more than 0.1 mm between two looks `frames` frames apart.
async function jointsMoved(page, frames) {
  const before = await page.evaluate(() => window.demtrackView.jointPositions());
  const f0 = await page.evaluate(() => window.demtrackView.frames);
  await until(() => page.evaluate(([n, k]) => window.demtrackView.frames > n + k, [f0, frames]),
    `${frames} more frames`);
  const after = await page.evaluate(() => window.demtrackView.jointPositions());
  let moved = 0;
  for (let i = 0; i < before.length; i++) {
    if (Math.hypot(...before[i].map((v, k) => v - after[i][k])) > 1e-4) moved++;
  }
  return { before, moved };
}

// Poll until fn() is truthy; the wait is bounded, the check is not timed.
async function until(fn, what, ms = 15000) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error(`gave up waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

const config = join(out, "view-test.toml");
writeFileSync(config, `
[source]
kind = "simulated"
[simulation]
seed = 1
session_s = 60
auto_calibrate = true
station = "standard"
[user.body]
height = 1.75
[fusion]
output_rate_hz = 100
[[output.vmc]]
address = "127.0.0.1"
port = 9
[status]
socket = "${join(out, "demtrackd.sock")}"
terminal = false
[view]
port = 0
`);

const daemon = start(demtrackd, ["-c", config, "--duration", "30", "--no-status-view"]);
// The recording for the replay part, made meanwhile (calibration prelude + 1 s).
const recording = join(out, "replay.mcap");
const sim = start(demtrack, ["sim", "-o", recording, "--duration", "1"]);
let replay = null;

let browser;
try {
  const url = await until(() => (daemon.log.match(/live view at (http:\/\/\S+\/)/) || [])[1], "the view's address in the log");
  console.log(`view at ${url} [${((Date.now() - t0) / 1000).toFixed(1)} s]`);
  browser = await chromium.launch({
    executablePath: browserPath,
    headless: true,
    // Headless chromium renders WebGL in software by itself (no GPU in CI);
    // forcing ANGLE's SwiftShader backend only made the page load 4 s slower.
    args: ["--no-sandbox"],
  });
  check(true, "chromium started");
  const { page, consoleErrors } = await openPage(browser, url);
  check(true, "page loaded");

  await until(() => page.evaluate(() => window.demtrackView && window.demtrackView.connected), "the WebSocket");
  check(true, "WebSocket connected");
  await until(() => page.evaluate(() => window.demtrackView.frames > 10), "frames");
  const joints = await page.evaluate(() => window.demtrackView.scene.joints.length);
  check(joints === 61, `scene has every joint (61: 9 body + 2 × 26 OpenXR hand), got ${joints}`);

  // Calibration runs from the start (the full plan, 25.8 s): its step,
  // countdown and the ghost in the step's pose.
  const cal = await until(() => page.evaluate(() => {
    const s = window.demtrackView.status;
    if (!s || s.calibration.state !== "running") return null;
    return {
      step: document.getElementById("calib-step").textContent,
      state: document.getElementById("calib-state").textContent,
      countdown: document.getElementById("calib-countdown").textContent,
      pose: s.calibration.pose,
      ghost: window.demtrackView.ghostPose,
      instruction: s.calibration.step,
    };
  }), "a running calibration");
  check(cal.step.length > 0 && cal.step === cal.instruction, `calibration step shown: "${cal.step}"`);
  check(/step \d+ of \d+/.test(cal.state), `calibration step number shown: "${cal.state}"`);
  check(/^\d+ s$/.test(cal.countdown), `calibration countdown shown: "${cal.countdown}"`);
  check(cal.pose !== "" && cal.ghost === cal.pose, `ghost in the step's pose (${cal.pose}), ghost: ${cal.ghost}`);

  // Joints move: two looks a few frames apart differ.
  const { before, moved } = await jointsMoved(page, 20);
  check(before.length === 61 && moved > 10, `joints move between two looks: ${moved} of ${before.length}`);
  const hipsZ = before[0] ? before[0][2] : 0;
  check(Math.abs(hipsZ - 0.53 * 1.75) < 1e-3, `hips stand at the standing height: ${hipsZ.toFixed(3)} m`);

  // The device table: one row per device of the status JSON.
  const statusDevices = await (await fetch(`${url}api/status`)).json().then((s) => s.devices.length);
  const rows = await until(() => page.evaluate(() => document.querySelectorAll("#devices tbody tr").length), "device rows");
  check(rows === statusDevices && rows === 9, `device table lists ${rows} devices (status JSON: ${statusDevices})`);
  const outputs = await page.evaluate(() => document.querySelectorAll("#outputs tbody tr").length);
  check(outputs >= 2, `outputs table lists the VMC output and the view (${outputs} rows)`);

  const shot = join(out, "view.png");
  await page.screenshot({ path: shot });
  check(existsSync(shot), `screenshot saved: ${shot}`);
  // Control while calibration runs: refused with a reason (asked from
  // here, not the page: the page would log the 409 as a console error).
  const r = await fetch(`${url}api/calibrate`, { method: "POST" });
  const body = await r.json();
  check(r.status === 409 && /running/.test(body.reason || ""),
    `start calibration refused while one runs: ${r.status} ${body.reason}`);
  check(consoleErrors.length === 0, `no console error${consoleErrors.length ? ": " + consoleErrors.join(" | ") : ""}`);
  await page.close();

  // The same page from `demtrack replay`.
  check((await sim.exited) === 0, "demtrack sim wrote the recording");
  replay = start(demtrack, ["replay", recording, "--no-vmc", "--view-port", "0"]);
  const replayUrl = await until(() => (replay.log.match(/live view at (http:\/\/\S+\/)/) || [])[1],
    "the replay's view address");
  const rp = await openPage(browser, replayUrl);
  await until(() => rp.page.evaluate(() => window.demtrackView && window.demtrackView.frames > 10),
    "frames from the replay");
  check(true, "replay: page loaded, WebSocket connected, frames arrive");
  const replayed = await jointsMoved(rp.page, 20);
  check(replayed.moved > 10, `replay: joints move between two looks: ${replayed.moved} of ${replayed.before.length}`);
  const source = await until(() => rp.page.evaluate(() => window.demtrackView.status && window.demtrackView.status.source),
    "the replay's status");
  check(source === "replay", `replay: the status says ${source}`);
  // The recorded devices and the recording's calibration as it replays
  // (the sim recording starts with the full plan).
  const replayRows = await until(() => rp.page.evaluate(() => {
    const n = document.querySelectorAll("#devices tbody tr").length;
    return n > 0 ? n : null;
  }), "the replay's device rows");
  check(replayRows === 9, `replay: device table lists the ${replayRows} recorded devices`);
  const replayCal = await until(() => rp.page.evaluate(() => {
    const t = document.getElementById("calib-state").textContent;
    return /step \d+ of \d+/.test(t) ? t : null;
  }), "the replay's calibration state");
  check(true, `replay: calibration state shown: "${replayCal}"`);
  await rp.page.screenshot({ path: join(out, "view-replay.png") });
  check(rp.consoleErrors.length === 0,
    `replay: no console error${rp.consoleErrors.length ? ": " + rp.consoleErrors.join(" | ") : ""}`);
} catch (e) {
  check(false, String(e));
} finally {
  if (browser) await browser.close();
  daemon.child.kill("SIGTERM");
  const code = await daemon.exited;
  check(code === 0, `demtrackd stopped cleanly (exit ${code})`);
  writeFileSync(join(out, "demtrackd.log"), daemon.log);
  if (replay) {
    replay.child.kill("SIGTERM");
    const rc = await replay.exited;
    check(rc === 130 || rc === 0, `demtrack replay stopped (exit ${rc}: interrupted, or played to the end)`);
    writeFileSync(join(out, "replay.log"), replay.log);
  }
}
if (failures.length) {
  console.log(`view browser test: ${failures.length} failure(s); demtrackd's log in ${join(out, "demtrackd.log")}`);
  process.exit(1);
}
console.log("view browser test: passed");
