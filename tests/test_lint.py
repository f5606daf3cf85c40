"""One linter authority (ruff, configured in ruff.toml) and generated docs kept current."""

from __future__ import annotations

import subprocess
import sys

from fd_bringup.procs import REPO


def test_ruff_clean():
    out = subprocess.run([sys.executable, '-m', 'ruff', 'check', 'src', 'tests', 'scripts'],
                         cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]


def test_parameter_docs_current():
    out = subprocess.run([sys.executable, 'scripts/gen_param_docs.py', '--check'], cwd=REPO,
                         capture_output=True, text=True)
    assert out.returncode == 0, 'docs/parameters.md is stale: run scripts/gen_param_docs.py'
