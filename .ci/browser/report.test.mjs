// Real-browser test of report.html: Debian's chromium (/usr/bin/chromium) driven by
// playwright-core (no browser download). Run by .ci/run after `rps3 simulate` wrote the
// reports named in RPS3_REPORTS (comma-separated absolute paths; the first is a regular run,
// the second a run that exits 4) and, in RPS3_FORWARD, the report of `rps3 forward`.
// Screenshots go to RPS3_SHOTS.
import { test } from "node:test";
import assert from "node:assert/strict";
import { mkdirSync } from "node:fs";
import { join } from "node:path";
import { chromium } from "playwright-core";

const reports = (process.env.RPS3_REPORTS || "").split(",").filter(Boolean);
const shots = process.env.RPS3_SHOTS || "target/browser";
mkdirSync(shots, { recursive: true });

const ARGS = [
  "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
  // WebGL through the software rasteriser (no GPU in CI).
  "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
];

async function open(path) {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    args: ARGS,
  });
  const context = await browser.newContext({ viewport: { width: 1400, height: 1000 }, offline: true });
  const blocked = [];
  // Network blocked: anything but the file itself (and data:/blob: URLs it makes) is aborted
  // and recorded.
  await context.route("**/*", (route) => {
    const url = route.request().url();
    if (url.startsWith("file:")) return route.continue();
    blocked.push(url);
    return route.abort();
  });
  const page = await context.newPage();
  const problems = [];
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("requestfailed", (r) => {
    if (!/^(data|blob):/.test(r.url())) problems.push(`request failed: ${r.url()}`);
  });
  await page.goto("file://" + path, { waitUntil: "load" });
  await page.waitForFunction(() => window.rps3Report && window.rps3Report.ready, null, { timeout: 60000 });
  return { browser, page, problems, blocked };
}

// Decode two PNG screenshots in the page and compare them: (non-background fraction of a,
// distinct colours of a, fraction of pixels that differ between a and b).
async function pixels(page, a, b) {
  return page.evaluate(async ([a64, b64]) => {
    async function load(b64) {
      const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      const bmp = await createImageBitmap(new Blob([bytes], { type: "image/png" }));
      const c = new OffscreenCanvas(bmp.width, bmp.height);
      const ctx = c.getContext("2d");
      ctx.drawImage(bmp, 0, 0);
      return ctx.getImageData(0, 0, bmp.width, bmp.height).data;
    }
    const A = await load(a64);
    const B = b64 ? await load(b64) : null;
    const bg = [A[0], A[1], A[2]];
    let off = 0, diff = 0;
    const colours = new Set();
    const n = A.length / 4;
    for (let i = 0; i < A.length; i += 4) {
      if (Math.abs(A[i] - bg[0]) + Math.abs(A[i + 1] - bg[1]) + Math.abs(A[i + 2] - bg[2]) > 24) off++;
      if (colours.size < 5000) colours.add((A[i] << 16) | (A[i + 1] << 8) | A[i + 2]);
      if (B && Math.abs(A[i] - B[i]) + Math.abs(A[i + 1] - B[i + 1]) + Math.abs(A[i + 2] - B[i + 2]) > 24) diff++;
    }
    return { nonBackground: off / n, colours: colours.size, changed: B ? diff / n : 0 };
  }, [a.toString("base64"), b ? b.toString("base64") : null]);
}

test("report.html of a regular run: offline, no errors, 3D renders, slider drives view and plots", { timeout: 180000 }, async () => {
  assert.ok(reports[0], "RPS3_REPORTS names the report");
  const { browser, page, problems, blocked } = await open(reports[0]);
  try {
    const st = await page.evaluate(() => ({ ...window.rps3Report }));
    assert.equal(st.webgl, true, "WebGL context");
    assert.equal(st.frame, 0);
    // The controls the interface promises: a range input labelled "time" beside a play button.
    const slider = page.locator('input[type=range][aria-label="time"]');
    assert.equal(await slider.count(), 1);
    const play = page.locator("#play");
    assert.equal(await play.getAttribute("aria-label"), "play", "starts paused");
    const adjacent = await page.evaluate(() => document.getElementById("play").nextElementSibling.getAttribute("aria-label"));
    assert.equal(adjacent, "time");
    await page.waitForTimeout(400);
    assert.equal(await page.evaluate(() => window.rps3Report.frame), 0, "paused: no motion");

    const view = page.locator("#view3d canvas");
    const plot = page.locator("#plot-0 canvas");
    const v0 = await view.screenshot();
    const p0 = await plot.screenshot();
    const s0 = await pixels(page, v0);
    assert.ok(s0.nonBackground > 0.03, `3D canvas not blank: ${JSON.stringify(s0)}`);
    assert.ok(s0.colours > 50, `3D canvas shaded: ${JSON.stringify(s0)}`);

    const max = parseInt(await slider.getAttribute("max"), 10);
    const k = Math.round(max * 0.37);
    await slider.evaluate((el, k) => {
      el.value = String(k);
      el.dispatchEvent(new Event("input", { bubbles: true }));
    }, k);
    assert.equal(await page.evaluate(() => window.rps3Report.frame), k);
    const v1 = await view.screenshot();
    const p1 = await plot.screenshot();
    const dv = await pixels(page, v0, v1);
    const dp = await pixels(page, p0, p1);
    assert.ok(dv.changed > 0.0005, `the 3D view moved with the slider: ${JSON.stringify(dv)}`);
    assert.ok(dp.changed > 0.0005, `the plot cursor moved with the slider: ${JSON.stringify(dp)}`);
    assert.match(await page.locator("#tnow").textContent(), /^t = 0\.3\d\d s$/);

    // Reaction arrows on demand change the view.
    await page.locator("#reactions").check();
    const v2 = await view.screenshot();
    assert.ok((await pixels(page, v1, v2)).changed > 0.0002, "reaction arrows drawn");

    // Play advances the frame, pause stops it.
    await play.click();
    await page.waitForTimeout(600);
    await play.click();
    const f = await page.evaluate(() => window.rps3Report.frame);
    assert.notEqual(f, k, "playback advanced");
    assert.equal(await play.getAttribute("aria-label"), "play");

    await page.screenshot({ path: join(shots, "report.png"), fullPage: true });
    assert.deepEqual(problems, [], "no console or page errors");
    assert.deepEqual(blocked, [], "nothing fetched from the network");
  } finally {
    await browser.close();
  }
});

test("report.html of a run that exits 4 shows its failures", { timeout: 120000 }, async (t) => {
  if (!reports[1]) return t.skip("no failing run given");
  const { browser, page, problems, blocked } = await open(reports[1]);
  try {
    const box = page.locator("#failures");
    assert.equal(await box.isVisible(), true);
    assert.match(await box.textContent(), /failed sample/);
    assert.match(await page.locator("#subtitle").textContent(), /exit code 4/);
    await page.screenshot({ path: join(shots, "report-failed.png"), fullPage: true });
    assert.deepEqual(problems, []);
    assert.deepEqual(blocked, []);
  } finally {
    await browser.close();
  }
});

// The forward-dynamics report (RPS3_FORWARD: report.html of `rps3 forward`): offline, no
// errors, the 3D view renders and follows the slider, the joints open coloured by stuck /
// sliding, the plots include motion, drive forces, friction and the stuck flags, and the
// stick/slip events are listed with their times and joints.
test("report.html of a forward run: stuck/sliding joints, motion and friction plots, events", { timeout: 180000 }, async (t) => {
  const path = process.env.RPS3_FORWARD;
  if (!path) return t.skip("RPS3_FORWARD not given");
  const { browser, page, problems, blocked } = await open(path);
  try {
    const st = await page.evaluate(() => ({ ...window.rps3Report }));
    assert.equal(st.webgl, true, "WebGL context");
    assert.equal(await page.locator("#colour").inputValue(), "state", "joints coloured by stuck/sliding");
    const titles = await page.locator("#plots").textContent();
    for (const w of ["Motion", "Drive forces", "Prismatic friction", "Stuck joints", "Energy balance"]) {
      assert.ok(titles.includes(w), `plot "${w}" present`);
    }
    const view = page.locator("#view3d canvas");
    const plot = page.locator("#plot-0 canvas");
    const v0 = await view.screenshot();
    const p0 = await plot.screenshot();
    const s0 = await pixels(page, v0);
    assert.ok(s0.nonBackground > 0.03 && s0.colours > 50, `3D canvas rendered: ${JSON.stringify(s0)}`);
    const slider = page.locator('input[type=range][aria-label="time"]');
    const max = parseInt(await slider.getAttribute("max"), 10);
    const k = Math.round(max * 0.6);
    await slider.evaluate((el, k) => {
      el.value = String(k);
      el.dispatchEvent(new Event("input", { bubbles: true }));
    }, k);
    assert.equal(await page.evaluate(() => window.rps3Report.frame), k);
    const dv = await pixels(page, v0, await view.screenshot());
    const dp = await pixels(page, p0, await plot.screenshot());
    assert.ok(dv.changed > 0.0005, `the 3D view moved with the slider: ${JSON.stringify(dv)}`);
    assert.ok(dp.changed > 0.0005, `the plot cursor moved with the slider: ${JSON.stringify(dp)}`);
    // Events: a table of t, joint, kind (stick/slip/reverse or failure) with joint names.
    const rows = page.locator("#events tr.seek");
    const n = await rows.count();
    assert.ok(n > 0, "stick/slip events listed");
    const first = await rows.nth(0).locator("td").allTextContents();
    assert.match(first[0], /^-?\d/, "event time");
    assert.match(first[1] + first[2], /(R|P|S)[123]|failure/, "event joint or failure");
    // Clicking an event moves the slider to its time (within one drawn row).
    const last = await rows.nth(n - 1).locator("td").allTextContents();
    await rows.nth(n - 1).click();
    const tnow = parseFloat((await page.locator("#tnow").textContent()).replace(/^t = /, ""));
    const dt = (parseFloat(await page.evaluate(() => window.rps3Report.tEnd)) || 1) / Math.max(max, 1);
    assert.ok(Math.abs(tnow - parseFloat(last[0])) <= 2 * dt + 1e-3, `slider at the event: ${tnow} vs ${last[0]}`);
    await page.screenshot({ path: join(shots, "report-forward.png"), fullPage: true });
    assert.deepEqual(problems, [], "no console or page errors");
    assert.deepEqual(blocked, [], "nothing fetched from the network");
  } finally {
    await browser.close();
  }
});
