// Bundles the viewer (three.js included) into one HTML template:
//   node build.mjs OUT.html
// The template still holds the /*@@REPLAY_DATA@@*/ marker that `dangerfield
// sim` replaces with the run's data. Nothing is fetched at build or view time.
import { build } from 'esbuild';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = process.argv[2];
if (!out) {
  console.error('usage: node build.mjs OUT.html');
  process.exit(2);
}

const result = await build({
  entryPoints: [join(here, 'src', 'main.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: ['es2020'],
  write: false,
  legalComments: 'none',
  logLevel: 'warning',
});
// A script element ends at the first "</script": never inside the bundle.
const js = result.outputFiles[0].text.replaceAll('</script', '<\\/script');
const page = readFileSync(join(here, 'src', 'replay.html'), 'utf8');
if (!page.includes('/*@@VIEWER@@*/') || !page.includes('/*@@REPLAY_DATA@@*/'))
  throw new Error('src/replay.html: a marker is missing');
mkdirSync(dirname(out), { recursive: true });
writeFileSync(out, page.replace('/*@@VIEWER@@*/', () => js));
console.log(`wrote ${out} (${(js.length / 1024).toFixed(0)} kB of script)`);
