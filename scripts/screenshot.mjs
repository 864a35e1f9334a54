// Headless screenshot of a Rerun recording, for the README.
// Rerun's web viewer (served by `rerun --serve-web`) opens the .rrd over HTTP from a small
// CORS-enabled file server; headless Chromium (Debian's, software rendering) is driven with
// playwright-core and waits for the data before the shot.
// Usage: node scripts/screenshot.mjs VIEWER_URL OUT.png [WAIT_MS]
// (scripts/screenshot.sh starts the servers and calls this.)
import { chromium } from "playwright-core";

const [url, out, wait = "20000"] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--ignore-gpu-blocklist", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"],
});
const page = await browser.newPage({ viewport: { width: 1600, height: 900 } });
await page.goto(url);
await page.waitForTimeout(Number(wait));
await page.screenshot({ path: out });
await browser.close();
console.log(`wrote ${out}`);
