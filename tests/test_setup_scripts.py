"""The set-up scripts behind `make demo` / `make test` (system libraries, Python version)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(ROOT / "scripts" / script)],
        cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True, timeout=60,
    )


def test_missing_osmesa_without_root_prints_the_exact_command_and_fails():
    r = _run("system-deps.sh", CSE1_ASSUME_MISSING="libosmesa6", CSE1_ASSUME_NONROOT="1")
    assert r.returncode == 1
    assert "sudo apt-get update && sudo apt-get install -y libosmesa6" in r.stderr
    assert "OSMesa" in r.stderr


def test_present_libraries_pass_quickly():
    if subprocess.run("ldconfig -p | grep -q libOSMesa", shell=True).returncode != 0:
        pytest.skip("OSMesa is not installed on this machine (make installs it)")
    r = _run("system-deps.sh")
    assert r.returncode == 0 and r.stdout == "" and r.stderr == ""


def test_bootstrap_refuses_an_old_python(tmp_path):
    fake = tmp_path / "python3.9"
    fake.write_text("#!/bin/sh\nif [ \"$1\" = \"--version\" ]; then echo 'Python 3.9.2'; exit 0; fi\nexit 1\n")
    fake.chmod(0o755)
    r = _run("bootstrap.sh", PYTHON=str(fake), VENV=str(tmp_path / "venv"))
    assert r.returncode == 1
    assert "Python >= 3.11" in r.stderr and "3.9.2" in r.stderr
    assert not (tmp_path / "venv").exists()
