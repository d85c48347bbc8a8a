#!/usr/bin/env bash
# Regenerate docs/report.png: the report of a real build of a small synthetic
# corpus, as headless chromium shows it (1280 px wide, the first 3000 px).
#   bash tests/browser/screenshot.sh [build/gtbuild] [docs/report.png]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=$(realpath "${1:-build/gtbuild}")
png=$(realpath -m "${2:-docs/report.png}")
command -v chromium >/dev/null || { echo "screenshot.sh: chromium is not installed (scripts/install-deps.sh)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"  # relative paths: the page shows "data", not a temporary directory
"$bin" -q synth --out data --reference ref --sequences 4 --objects 3-6 --seed 7
"$bin" -q build data --out out --reference ref
chromium --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --disable-background-networking \
  --disable-component-update --disable-sync --no-first-run --user-data-dir="$work/profile" --hide-scrollbars \
  --window-size=1280,3000 --virtual-time-budget=5000 --screenshot="$png" \
  "file://$work/out/report/index.html" 2>/dev/null
echo "wrote $png"
