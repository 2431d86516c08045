// Shared by the viewer tests: the penumbra binary from the build (ctest sets PENUMBRA_BINARY)
// and a scratch directory. A missing prerequisite skips the file with exit code 77 and one line
// saying what is missing (ctest's SKIP_RETURN_CODE).
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';

export function skip(reason) {
  console.log(`SKIP: ${reason}`);
  process.exit(77);
}

export const penumbra = process.env.PENUMBRA_BINARY;
if (!penumbra || !fs.existsSync(penumbra)) skip('PENUMBRA_BINARY does not name the penumbra binary (run through ctest)');

export const scratch = fs.mkdtempSync(path.join(os.tmpdir(), 'penumbra-viewer-test-'));

export function run(...args) {
  return execFileSync(penumbra, args.map(String), { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
}
