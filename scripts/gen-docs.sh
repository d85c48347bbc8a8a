#!/usr/bin/env bash
# Regenerate the parts of docs/ that the program itself knows (the item table).
#   bash scripts/gen-docs.sh [build/gtbuild]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/gtbuild}
{
  cat docs/configuration.head.md
  "$bin" config --markdown
} > docs/configuration.md
echo "wrote docs/configuration.md"
