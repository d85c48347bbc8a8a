"""The corpus the tests read: built by python/tests/run_pytest.sh (the ctest test python.pytest)
with the gtbuild binary into $GTBUILD_TEST_CORPUS:

  data/   gtbuild synth --sequences 3 (one of them raw/ bursts), 640x480
  ref/    its exact reference (labels, true depth, amodal masks)
  ocid/   gtbuild build data --layout ocid --set Output.AmodalMasks=true
  plain/  gtbuild build data (no OCID layout)
"""

import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))  # the gtbuild package
sys.path.insert(0, os.path.dirname(__file__))  # ocid_reference


@pytest.fixture(scope="session")
def corpus_dir():
    d = os.environ.get("GTBUILD_TEST_CORPUS")
    if not d or not os.path.isdir(os.path.join(d, "ocid")):
        pytest.fail("GTBUILD_TEST_CORPUS is not set to a corpus built by python/tests/run_pytest.sh")
    return d
