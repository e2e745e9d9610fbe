// scripts/render-glb's views (tests/js/render_glb.mjs) on a real GLB of `hoidini demo-animation`:
// front, side and hand each write a contact sheet of the asked grid, the three differ, and an
// unknown view fails without writing one. Needs chromium and npm ci in tests/js (scripts/install-deps).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const cli = process.env.HOIDINI_CLI;

// The width and height of a PNG, from its IHDR chunk.
function pngSize(file) {
  const b = readFileSync(file);
  assert.equal(b.subarray(1, 4).toString(), 'PNG', `${file} is not a PNG`);
  return [b.readUInt32BE(16), b.readUInt32BE(20)];
}

test('the front, side and hand views each render the asked grid, and differ', { timeout: 240000 }, () => {
  assert.ok(cli, 'set HOIDINI_CLI to the hoidini command line');
  const dir = mkdtempSync(join(tmpdir(), 'render-glb-'));
  try {
    const glb = join(dir, 'mug.glb');
    execFileSync(cli, ['demo-animation', '--object', 'mug', '--frames', '60', '--out', glb, '--json', join(dir, 'mug.json')]);
    const sheets = {};
    for (const view of ['front', 'side', 'hand']) {
      const png = join(dir, `${view}.png`);
      execFileSync('node', [join(here, 'render_glb.mjs'), glb, png, '3', '1', view], { stdio: 'pipe' });
      assert.deepEqual(pngSize(png), [3 * 320, 360], view);
      sheets[view] = readFileSync(png);
    }
    assert.ok(!sheets.front.equals(sheets.side) && !sheets.front.equals(sheets.hand) && !sheets.side.equals(sheets.hand));
    const bad = spawnSync('node', [join(here, 'render_glb.mjs'), glb, join(dir, 'top.png'), '3', '1', 'top']);
    assert.notEqual(bad.status, 0, 'an unknown view fails');
    assert.match(String(bad.stderr), /view must be front, side or hand/);
    assert.ok(!existsSync(join(dir, 'top.png')), 'and writes no sheet');
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
