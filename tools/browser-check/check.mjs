// Opens each hoverlab HTML report from disk (file://) in Debian's headless Chromium (through
// playwright-core, no browser download) and fails unless, on every page:
//   - every figure rendered (each chart holder has a drawn canvas; a report.md beside it names
//     as many figures as the page rendered), and every aligned figure opens framed on its data
//     (the x axis spans its x values, with a margin of at most one unit or a tenth of the span),
//   - on every figure: a click on a legend entry hides (or shows) that series and a second one
//     undoes it, the value read-out changes when the mouse moves over the plot, and a drag on
//     the plot zooms the x axis (the first figure is left zoomed for the screenshot),
//   - no console error or page error occurred, and no request left the file (any URL that is
//     not file:, data: or blob: is blocked and counted).
// Two screenshots of each page go to --screens DIR: NAME-top.png as it opens, and NAME.png
// scrolled to its first figure after the toggles and zooms.
//
//   node check.mjs --screens DIR REPORT.html [REPORT.html ...]
import { chromium } from "playwright-core";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { pathToFileURL } from "node:url";

const args = process.argv.slice(2);
let screens = null;
const pages = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--screens") screens = args[++i];
  else pages.push(args[i]);
}
if (!screens || pages.length === 0) {
  console.error("usage: node check.mjs --screens DIR REPORT.html [REPORT.html ...]");
  process.exit(2);
}
fs.mkdirSync(screens, { recursive: true });

const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "hoverlab-chromium-"));
const context = await chromium.launchPersistentContext(userDataDir, {
  executablePath,
  headless: true,
  viewport: { width: 1200, height: 1400 },
  args: [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
  ],
});

const local = (url) => /^(file|data|blob|about):/.test(url);
let failures = 0;
const fail = (file, msg) => {
  failures++;
  console.error(`FAIL ${file}: ${msg}`);
};

function screenshotName(file) {
  const abs = path.resolve(file);
  const parts = abs.split(path.sep).filter(Boolean);
  return parts.slice(-3).join("__").replace(/\.html$/, "") + ".png";
}

function figuresNamedInMarkdown(file) {
  const md = path.join(path.dirname(file), path.basename(file, ".html") + ".md");
  if (!fs.existsSync(md)) return null;
  return (fs.readFileSync(md, "utf8").match(/^!\[/gm) || []).length;
}

for (const file of pages) {
  const failuresBefore = failures;
  const page = await context.newPage();
  const errors = [];
  const outside = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.route("**/*", (route) => {
    const url = route.request().url();
    if (local(url)) return route.continue();
    outside.push(url);
    return route.abort();
  });
  const url = pathToFileURL(path.resolve(file)).href;
  try {
    await page.goto(url, { waitUntil: "load", timeout: 60000 });
  } catch (e) {
    fail(file, `did not load: ${e}`);
    await page.close();
    continue;
  }
  const state = await page.evaluate(() => {
    const holders = Array.from(document.querySelectorAll("div.chart"));
    const drawn = holders.filter((h) => {
      const c = h.querySelector("canvas");
      return h.getAttribute("data-rendered") === "1" && c && c.width > 0 && c.height > 0;
    });
    return {
      holders: holders.length,
      drawn: drawn.length,
      data: document.querySelectorAll("script.chart-data").length,
      missing: holders.filter((h) => !drawn.includes(h)).map((h) => h.id),
    };
  });
  if (state.holders === 0) fail(file, "no figure on the page");
  if (state.drawn !== state.holders || state.data !== state.holders)
    fail(file, `${state.drawn} of ${state.holders} figures rendered (${state.data} with data); not rendered: ${state.missing.join(", ")}`);
  const named = figuresNamedInMarkdown(file);
  if (named !== null && named !== state.drawn)
    fail(file, `report.md names ${named} figures, the page rendered ${state.drawn}`);

  // every aligned chart opens on its data: the x axis spans the data's x values with at most a
  // margin of one unit or a tenth of their span (a bar chart of one group once opened on 0–100,
  // its bars squeezed against the left edge)
  const framing = await page.evaluate(() => window.hoverlabCharts.map((u, k) => {
    if (u.mode === 2) return null;
    const xs = u.data[0].filter((v) => v != null);
    if (xs.length === 0) return null;
    const lo = Math.min(...xs), hi = Math.max(...xs), margin = Math.max(1, 0.1 * (hi - lo));
    const { min, max } = u.scales.x;
    return min <= lo && max >= hi && lo - min <= margin && max - hi <= margin ? null : `figure ${k + 1}: x axis ${min}–${max} for data ${lo}–${hi}`;
  }).filter((m) => m !== null));
  for (const m of framing) fail(file, `${m} (the figure does not open on its data)`);

  // the page as it opens (title, first table), before any interaction
  await page.screenshot({ path: path.join(screens, screenshotName(file).replace(/\.png$/, "-top.png")) });
  // every chart: toggle its first data series from the legend (and back), show a value on
  // hover, zoom the x axis by a drag; the first chart is left zoomed for the screenshot
  const n = state.drawn === state.holders ? state.holders : 0;
  for (let i = n - 1; i >= 0; i--) {
    const where = `figure ${i + 1}`;
    const holder = page.locator("div.chart").nth(i);
    await holder.scrollIntoViewIfNeeded();
    const entry = holder.locator(".u-legend .u-series").nth(1);
    if ((await entry.count()) === 0) {
      fail(file, `${where} has no legend entry to toggle`);
      continue;
    }
    // the legend's second entry: series 1 of an aligned chart, series 2 of an x-y chart (whose
    // legend has no entry for x)
    const si = await page.evaluate(([k, el]) => {
      const u = window.hoverlabCharts[k];
      return 1 + u.series.length - u.root.querySelectorAll(".u-legend .u-series").length;
    }, [i, null]);
    const shown = () => page.evaluate(([k, s]) => window.hoverlabCharts[k].series[s].show, [i, si]);
    const before = await shown();
    await entry.click();
    if ((await shown()) === before) fail(file, `${where}: clicking the legend did not toggle the series`);
    await entry.click();
    if ((await shown()) !== before) fail(file, `${where}: a second click did not toggle the series back`);
    const over = holder.locator(".u-over");
    const box = await over.boundingBox();
    if (!box) {
      fail(file, `${where} has no plot area`);
      continue;
    }
    const y = box.y + box.height / 2;
    // the legend's value (aligned charts) or the read-out (x-y charts), off and over the plot
    const shownValue = () => holder.evaluate((el) => {
      const v = el.querySelectorAll(".u-legend .u-series")[1];
      const cell = v && v.querySelector(".u-value");
      const ro = el.querySelector(".readout");
      return (cell ? cell.textContent : "") + "|" + (ro ? ro.textContent : "");
    });
    await page.mouse.move(box.x - 40, box.y - 40);
    const off = await shownValue();
    await page.mouse.move(box.x + box.width * 0.5, y);
    const on = await shownValue();
    if (on === off) fail(file, `${where}: no value shown on hover (${off} → ${on})`);
    const scale = () => page.evaluate((k) => {
      const x = window.hoverlabCharts[k].scales.x;
      return [x.min, x.max];
    }, i);
    const range = await scale();
    await page.mouse.move(box.x + box.width * 0.3, y);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.45, y, { steps: 4 });
    await page.mouse.move(box.x + box.width * 0.6, y, { steps: 4 });
    await page.mouse.up();
    const zoomed = await scale();
    const span = (r) => r[1] - r[0];
    if (!(span(zoomed) < 0.6 * span(range)))
      fail(file, `${where}: dragging did not zoom the x axis (${range} → ${zoomed})`);
  }
  if (n > 0) {
    await page.mouse.move(0, 0);
    await page.locator("div.chart").first().evaluate((el) => el.scrollIntoView({ block: "start" }));
    await page.evaluate(() => window.scrollBy(0, -120));
  }
  await page.screenshot({ path: path.join(screens, screenshotName(file)) });
  if (errors.length) fail(file, `console errors: ${errors.join(" | ")}`);
  if (outside.length) fail(file, `requests leaving the file: ${outside.join(", ")}`);
  console.log(`${failures > failuresBefore ? "FAILED" : "ok"} ${file}: ${state.drawn}/${state.holders} figures`);
  await page.close();
}
await context.close();
fs.rmSync(userDataDir, { recursive: true, force: true });
if (failures) {
  console.error(`${failures} failure(s)`);
  process.exit(1);
}
console.log(`all ${pages.length} report(s) pass; screenshots in ${screens}`);
