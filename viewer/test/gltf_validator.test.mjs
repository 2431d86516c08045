// `penumbra bake` output against the Khronos glTF validator: no errors, in both containers, on
// several scenes (multi-emitter baking is covered by tests/io/gltf_test.cpp); a damaged file is reported (the check can fail).
import test from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { run, scratch } from './support.mjs';

const validator = (await import('gltf-validator')).default;

async function validate(file) {
  return validator.validateBytes(new Uint8Array(fs.readFileSync(file)), { maxIssues: 50 });
}
function errors(report) {
  return JSON.stringify(report.issues.messages.filter((m) => m.severity === 0).slice(0, 5));
}

for (const [scene, ext] of [['builtin:table', 'glb'], ['builtin:table', 'gltf'], ['builtin:cornell', 'glb'], ['builtin:desk-chair', 'glb']]) {
  test(`${scene} as .${ext}: 0 validator errors`, async () => {
    const out = path.join(scratch, `${scene.replace(/\W/g, '_')}.${ext}`);
    run('bake', scene, '-o', out, '--threads', 2);
    const report = await validate(out);
    assert.equal(report.issues.numErrors, 0, errors(report));
    assert.ok(report.info.totalTriangleCount > 1000, `triangles: ${report.info.totalTriangleCount}`);
    assert.ok(report.info.extensionsUsed.includes('KHR_materials_unlit'));
    console.log(`${scene} .${ext}: ${report.info.totalTriangleCount} triangles, ${report.issues.numWarnings} warnings, ` +
      `${report.issues.numInfos} infos`);
  });
}

test('a truncated .glb is reported', async () => {
  const out = path.join(scratch, 'cut.glb');
  run('bake', 'builtin:simple', '-o', out, '--threads', 2);
  const bytes = fs.readFileSync(out);
  fs.writeFileSync(out, bytes.subarray(0, Math.floor(bytes.length / 2)));
  const report = await validate(out);
  assert.ok(report.issues.numErrors > 0);
});
