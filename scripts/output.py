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

from lagrangian_model.errors import InputError

REPO_ROOT = Path(__file__).resolve().parent.parent


RESULT_MARKER = "provenance.json"  # every result directory holds one


def check_output_dir(final: Path) -> Path:
    """Refuse an output path before any work is done: a file, or a non-empty directory that is
    not an earlier result of ours (it would be replaced). Raises InputError naming --out."""
    final = Path(final)
    if final.exists() and not final.is_dir():
        raise InputError("--out", f"{final} exists and is not a directory")
    if final.is_dir() and any(final.iterdir()) and not (final / RESULT_MARKER).is_file():
        raise InputError("--out", f"{final} is a non-empty directory that is not an earlier result "
                                  f"(no {RESULT_MARKER}); choose another or empty it")
    for parent in final.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError("--out", f"{parent} is not a directory")
            break
    return final


@contextlib.contextmanager
def atomic_directory(final: Path):
    """Yield a temporary directory beside ``final``; on success it replaces ``final``.

    ``final`` must pass :func:`check_output_dir` (an earlier result is replaced, nothing
    else). On any exception the temporary directory is removed, so a crash never leaves a
    half-written result that looks whole. The directory gets the umask's permissions.
    """
    final = check_output_dir(final)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=final.parent))
    except OSError as exc:
        raise InputError("--out", f"cannot create {final}: {exc.strerror}") from None
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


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
