"""Long validation (``make validate``): the paper's claims on the suspension droplets (Figures 2, 3).

``make validate`` runs ``dropsph validate suspension`` and passes its record through
``DROPSPH_SUSPENSION_RECORD``; run alone, the test makes its own (five 2-s runs: the four cases
and ``suspension-small-weak`` with ``flow.liquid_solid`` changed by 0.1 %).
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
    assert len(record["checks"]) == 14  # 9 distinct claims, 5 runs that must finish with no particle detached
    robust = [c for c in record["checks"] if "finishes without a numerical failure" in c["name"]]
    assert len(robust) == 5 and any("perturbed" in c["name"] for c in robust)
    failed = [c for c in record["checks"] if not c["passed"]]
    assert not failed, failed
    assert Path(record["figure"]).stat().st_size > 10_000
