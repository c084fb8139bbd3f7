// Copies the browser libraries the dashboard imports from node_modules into the web
// root's vendor/ folder (git-ignored), so that haptic-server serves them as static
// files: web/vendor/uPlot.esm.js and web/vendor/uPlot.min.css. Run by `npm ci`
// (postinstall) and by scripts/install-deps.sh; safe to run again.
import { copyFileSync, mkdirSync, existsSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
const out = join(root, 'web', 'vendor');
mkdirSync(out, { recursive: true });
const files = [
  ['node_modules/uplot/dist/uPlot.esm.js', 'uPlot.esm.js'],
  ['node_modules/uplot/dist/uPlot.min.css', 'uPlot.min.css'],
];
for (const [from, to] of files) {
  const src = join(root, from);
  if (!existsSync(src)) {
    console.error(`vendor-web: ${from} is missing; run npm ci first`);
    process.exit(1);
  }
  copyFileSync(src, join(out, to));
}
console.log(`vendor-web: copied ${files.length} files into web/vendor/`);
