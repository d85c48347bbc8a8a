#!/usr/bin/env bash
# The ctest test python.pytest: build a small corpus with the gtbuild binary,
# then run pytest on python/tests against it (conftest.py says what is where).
#   bash python/tests/run_pytest.sh GTBUILD PYTHON WORKDIR
set -euo pipefail
gtbuild=$1 python=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
if ! "$python" -c 'import numpy, cv2, pytest' 2>/dev/null; then
  echo "run_pytest.sh: $python cannot import numpy, cv2 and pytest;" \
       "bash scripts/install-deps.sh installs python3-numpy python3-opencv python3-pytest" >&2
  exit 1
fi
rm -rf "$work"
mkdir -p "$work"
# Three sequences (one of each scene; one from raw/ bursts), 2-3 objects each, 640x480 (the OCID
# loader's fixed size).
"$gtbuild" --quiet synth --out "$work/data" --reference "$work/ref" --sequences 3 --objects 2-3 --seed 20 \
  --raw-share 0.34
# A class name for object 2 of indoor-table/seq000 (three objects with this seed), so that the
# classes are tested (a set_class edit).
echo '{"edits": [{"op": "set_class", "label": 2, "class": "mug"}]}' >"$work/data/indoor-table/seq000/edits.json"
common=(--set Motion.Action=warn --set Output.Report=false --set Output.Overlay=false)
"$gtbuild" --quiet build "$work/data" --out "$work/ocid" --layout ocid --set Output.AmodalMasks=true "${common[@]}"
"$gtbuild" --quiet build "$work/data" --out "$work/plain" "${common[@]}"
cd "$work"
PYTHONDONTWRITEBYTECODE=1 GTBUILD_TEST_CORPUS="$work" exec "$python" -m pytest -q -p no:cacheprovider "$here"
