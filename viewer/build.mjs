// Bundles the viewer and three.js into one classic script (global PenumbraViewer) that
// `penumbra bake --html` inlines into its page: no module loading, no network when viewing.
// Usage: node build.mjs OUTFILE
import * as esbuild from 'esbuild';
import { fileURLToPath } from 'node:url';
import path from 'node:path';

const here = path.dirname(fileURLToPath(import.meta.url));
const out = process.argv[2] ?? path.join(here, 'dist', 'penumbra-viewer.js');
await esbuild.build({
  entryPoints: [path.join(here, 'src', 'viewer.js')],
  bundle: true,
  format: 'iife',
  globalName: 'PenumbraViewer',
  minify: true,
  legalComments: 'eof',  // three.js's MIT notice stays in the bundle
  target: ['es2020'],
  outfile: out,
  logLevel: 'warning',
});
console.log(`viewer bundle: ${out}`);
