"""Long validation (``make validate``): the paper's claims on the suspension droplets (Figures 2, 3).

``make validate`` runs ``dropsph validate suspension`` and passes its record through
``DROPSPH_SUSPENSION_RECORD``; run alone, the test makes its own (four 2-s runs).
"""

import json
import os
from pathlib import Path

import pytest

from dropsph.validation import validate_suspension

pytestmark = pytest.mark.validation


def test_suspension_claims_of_the_paper(tmp_path):
    path = os.environ.get("DROPSPH_SUSPENSION_RECORD")
    record = json.loads(Path(path).read_text()) if path else validate_suspension(tmp_path)
    assert len(record["checks"]) == 11
    failed = [c for c in record["checks"] if not c["passed"]]
    assert not failed, failed
    assert Path(record["figure"]).stat().st_size > 10_000
