"""The specs behind docs/RESULTS.md (docs/sweeps/) pass the whole validation."""
import glob
import os
import subprocess

import pytest

from conftest import ROOT, STOCHZ

SPECS = sorted(glob.glob(os.path.join(ROOT, "docs", "sweeps", "*.yaml")) +
               glob.glob(os.path.join(ROOT, "docs", "sweeps", "*.json")))


def test_there_are_the_results_specs():
    names = {os.path.basename(s) for s in SPECS}
    assert {"paper1_fig4.yaml", "paper1_cache.yaml", "paper2.yaml", "paper3.yaml",
            "paper4_large_terrain.yaml"} <= names


@pytest.mark.parametrize("spec", SPECS, ids=[os.path.basename(s) for s in SPECS])
def test_spec_validates(tmp_path, spec):
    p = subprocess.run([STOCHZ, "sweep", os.path.relpath(spec, ROOT), "--out", str(tmp_path / "out"), "--dry-run"],
                       cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert " points, " in p.stdout
    assert not (tmp_path / "out").exists()
