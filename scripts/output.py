"""Result directories that appear only when complete, and their provenance record."""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from importlib import metadata
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent


@contextlib.contextmanager
def atomic_directory(final: Path):
    """Yield a temporary directory beside ``final``; on success it replaces ``final``.

    On any exception the temporary directory is removed, so a crash never leaves a
    half-written result that looks whole.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=final.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` as sorted, indented JSON (byte-identical for identical data)."""
    Path(path).write_text(json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")


def code_version() -> str:
    """``git describe`` of the checkout, or the package version outside git."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=REPO_ROOT,
                             capture_output=True, text=True, timeout=5)
        if out.returncode == 0:
            return out.stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        pass
    return metadata.version("saltation-cfd-dem")


def file_sha256(path: Path) -> str:
    """SHA-256 hex digest of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def debian_package_version(name: str) -> str | None:
    """Installed version of a Debian package (e.g. openfoam, liggghts), or None."""
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", name], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def provenance(case_file: Path | None, seed: int | None, extra: dict | None = None) -> dict:
    """Provenance record: case hash, code version, package and solver versions, seed, command line."""
    packages = {}
    for name in ("numpy", "scipy", "numba", "meshio", "pyvista", "matplotlib"):
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            packages[name] = None
    record = {
        "code_version": code_version(),
        "python": platform.python_version(),
        "packages": packages,
        "solvers": {name: debian_package_version(name) for name in ("openfoam", "liggghts")},
        "seed": seed,
        "command_line": sys.argv,
        "case_file": str(case_file) if case_file else None,
        "case_sha256": file_sha256(case_file) if case_file else None,
    }
    record.update(extra or {})
    return record
