// The baked walkthrough page in headless Chromium: its first frame at W x H against
// `penumbra render --method explicit --width W --height H -o X.png` of the scene's first camera
// (mean absolute difference of the 8-bit sRGB channels <= 3 %), and the same comparison fails
// against a visibly different image (an exposure twice as high).
import test from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { run, scratch, skip } from './support.mjs';

const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
if (!fs.existsSync(chromiumPath)) skip(`no Chromium at ${chromiumPath} (Debian package chromium; scripts/setup.sh)`);
// playwright-core needs Node 20 or newer (Debian 12's own nodejs is 18).
if (Number(process.versions.node.split('.')[0]) < 20) skip(`Node ${process.versions.node} is older than playwright-core's minimum (20)`);
const { chromium } = await import('playwright-core');

const W = 160, H = 120;
const flags = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'];

// Mean absolute difference of two PNGs' RGB channels, in [0, 1], decoded by the browser.
async function meanAbsDiff(page, a, b) {
  return page.evaluate(async ([a64, b64]) => {
    const pixels = async (b64) => {
      const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      const img = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
      const c = new OffscreenCanvas(img.width, img.height);
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return { w: img.width, h: img.height, d: g.getImageData(0, 0, img.width, img.height).data };
    };
    const [p, q] = [await pixels(a64), await pixels(b64)];
    if (p.w !== q.w || p.h !== q.h) return { error: `sizes ${p.w}x${p.h} vs ${q.w}x${q.h}` };
    let s = 0;
    for (let i = 0; i < p.d.length; i += 4) for (let k = 0; k < 3; ++k) s += Math.abs(p.d[i + k] - q.d[i + k]);
    return { mad: s / (255 * 3 * p.w * p.h) };
  }, [a.toString('base64'), b.toString('base64')]);
}

test('viewer first frame of builtin:table matches the explicit render', async () => {
  const html = path.join(scratch, 'table.html'), glb = path.join(scratch, 'table.glb');
  const png = path.join(scratch, 'table-explicit.png'), bright = path.join(scratch, 'table-bright.png');
  run('bake', 'builtin:table', '-o', glb, '--html', html, '--width', W, '--height', H, '--threads', 2);
  run('render', 'builtin:table', '--method', 'explicit', '--width', W, '--height', H, '--threads', 2, '-o', png);
  const stats = path.join(scratch, 'bake.json');
  run('bake', 'builtin:table', '-o', glb, '--width', W, '--height', H, '--threads', 2, '--stats', stats);
  const exposure = JSON.parse(fs.readFileSync(stats, 'utf8')).exposure;
  run('render', 'builtin:table', '--method', 'explicit', '--width', W, '--height', H, '--threads', 2,
    '--exposure', 2 * exposure, '-o', bright);

  const context = await chromium.launchPersistentContext(fs.mkdtempSync(path.join(scratch, 'profile-')), {
    executablePath: chromiumPath, headless: true, args: flags, viewport: { width: W, height: H }, offline: true,
  });
  try {
    const page = await context.newPage();
    const problems = [];
    page.on('pageerror', (e) => problems.push(String(e)));
    page.on('requestfailed', (r) => problems.push(`request ${r.url()}`));
    await page.goto(`file://${html}#noui`);
    await page.waitForFunction(() => window.penumbraReady || window.penumbraError, null, { timeout: 120000 });
    assert.equal(await page.evaluate(() => window.penumbraError ?? null), null);
    const shot = await page.screenshot({ type: 'png' });
    fs.writeFileSync(path.join(scratch, 'viewer.png'), shot);
    const same = await meanAbsDiff(page, shot, fs.readFileSync(png));
    const other = await meanAbsDiff(page, shot, fs.readFileSync(bright));
    console.log(`viewer vs explicit PNG: mean abs diff ${(100 * same.mad).toFixed(2)} %; vs twice the exposure ` +
      `${(100 * other.mad).toFixed(2)} % (${scratch})`);
    assert.deepEqual(problems, []);
    assert.ok(same.mad <= 0.03, JSON.stringify(same));
    assert.ok(other.mad > 0.03, JSON.stringify(other));
  } finally {
    await context.close();
  }
});
