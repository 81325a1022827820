"""Long validation (``make validate``): the surface tension model against capillary theory.

``make validate`` runs ``dropsph validate capillarity`` and passes its record through
``DROPSPH_CAPILLARITY_RECORD``; run alone, the test makes its own (about 30 minutes).
"""

import json
import os
from pathlib import Path

import pytest

from dropsph.capillarity_validation import validate_capillarity

pytestmark = pytest.mark.validation


def test_capillarity_against_theory(tmp_path):
    path = os.environ.get("DROPSPH_CAPILLARITY_RECORD")
    record = json.loads(Path(path).read_text()) if path else validate_capillarity(tmp_path)
    names = [c["name"] for c in record["checks"]]
    assert len(names) == 31, names
    failed = [c for c in record["checks"] if not c["passed"]]
    assert not failed, failed
