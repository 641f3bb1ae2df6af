"""Packaging contracts: one version number, Dask only behind ``--scheduler``."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

import rstar_exec

ROOT = Path(__file__).resolve().parents[1]


def test_rstar_version_is_the_installed_distributions() -> None:
    out = subprocess.run(
        [str(Path(sys.executable).parent / "rstar"), "--version"],
        capture_output=True,
        text=True,
        check=False,
    )
    installed = version("rstar-exec")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"rstar, version {installed}"
    assert rstar_exec.__version__ == installed


def test_the_installed_version_is_pyprojects() -> None:
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert version("rstar-exec") == declared, "stale install: run pip install -e ."


def test_no_module_imports_dask_outside_the_scheduler_path() -> None:
    # Import every module of both packages with Dask made unimportable: none may need it.
    code = """
import importlib, pkgutil, sys
sys.modules['dask'] = None
sys.modules['distributed'] = None
import rstar_exec, vv
for pkg in (rstar_exec, vv):
    for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + '.'):
        importlib.import_module(info.name)
print('ok')
"""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")


def test_scheduler_without_dask_says_which_extra_to_install() -> None:
    code = """
import sys
sys.modules['distributed'] = None
from rstar_exec.errors import ConfigError
from vv.runner import _run_dask
try:
    _run_dask([], 'tcp://127.0.0.1:1', lambda done, total: None)
except ConfigError as exc:
    print(exc)
"""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    assert "rstar-exec[dask]" in out.stdout


@pytest.mark.parametrize("name", ["LICENSE", "constraints.txt"])
def test_shipped_files_exist(name: str) -> None:
    assert (ROOT / name).is_file()


def test_license_is_the_declared_one() -> None:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["license"] == "BSD-3-Clause"
    assert "BSD 3-Clause License" in (ROOT / "LICENSE").read_text()
