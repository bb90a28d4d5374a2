#!/bin/sh
# Regenerates the example figures of docs/figures.md from the Co212-F preset:
#   sh docs/img/regenerate.sh
# Vector figures are committed as SVG, the two raster ones (view, surface) as PNG.
set -e
cd "$(dirname "$0")/../.."
out=target/docs-img
rm -rf "$out"
cargo run --release --quiet -- run configs/jobs/paper-Co212F-16-31um.json --out "$out" --figures
for f in psd section porosity-x porosity-z segments; do cp "$out/figures/$f.svg" docs/img/; done
for f in view surface; do cp "$out/figures/$f.png" docs/img/; done
# The web page's screenshots (page-job.png, page-viewer.png): the 904L preset in headless
# Chromium (needs the Debian packages chromium and chromium-driver); the release binary the
# first command built runs the job.
cargo run --release --quiet --example page_screenshots
