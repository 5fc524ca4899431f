// Bundles src/app.js and its npm dependencies into dist/app.js, and the outbox's
// worker into dist/outbox_worker.js (served by the bridge; nothing is fetched from a CDN at
// run time).
import { copyFileSync } from 'node:fs';
import { build } from 'esbuild';

await build({
  entryPoints: ['src/app.js'],
  bundle: true,
  format: 'esm',
  target: 'es2022',
  outfile: 'dist/app.js',
  sourcemap: false,
  logLevel: 'warning',
});
await build({
  entryPoints: ['src/outbox_worker.js'],
  bundle: true,
  format: 'iife',
  target: 'es2022',
  outfile: 'dist/outbox_worker.js',
  logLevel: 'warning',
});
await build({
  entryPoints: ['src/xr_emulator.js'],
  bundle: true,
  format: 'iife',
  target: 'es2022',
  outfile: 'dist/xr_emulator.js',
  logLevel: 'warning',
});
copyFileSync('console.css', 'dist/console.css');
