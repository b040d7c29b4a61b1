"""The benchmarks of ``saltation bench NAME``: one module each in this package, registered by name.

A benchmark module defines

- ``HELP``: one line on what it measures;
- ``OPTIONS``: flag -> default of every command-line option it uses (flags of :data:`OPTIONS`
  below and the scene options of :data:`SCENE_FLAGS`; ``--out`` and ``--json`` go to all);
- ``run(args) -> dict``: validate every input (one InputError naming the option, before any
  measurement), reserve ``--out``/NAME, measure, write (:func:`save`) and return the result;
- ``render(result) -> str``: the readable table.

A new benchmark is its module and one line in :data:`BENCHMARKS`; ``saltation bench`` refuses an
option the named benchmark does not use (exit 2), so no option is silently ignored.
"""
from __future__ import annotations

import importlib
from pathlib import Path

from scripts.scene_options import SCENE_OPTIONS

# benchmark name -> its module in scripts.bench (imported when that benchmark is named)
BENCHMARKS = {
    "throughput": "throughput",
    "accuracy-cost": "accuracy_cost",
    "scaling": "scaling",
    "effects": "effects",
    "basset": "basset",
    "transport": "transport",
    "dem-transport": "dem_transport",
}

# the benchmarks' own options: flag -> (type, help); bool: a switch. Defaults are each benchmark's.
OPTIONS = {
    "--target-error": (float, "relative hop-length error the integrators are matched at"),
    "--grains": (int, "grains of the hops runs"),
    "--hops": (int, "hops per grain of the hops runs"),
    "--seed": (int, "random seed (default: each scene's run.seed)"),
    "--quiet": (bool, "no progress on stderr"),
    "--stiff-diameters": (str, "grain diameters (m) of the stiff crossover, comma-separated"),
    "--no-startup": (bool, "skip the cold/warm start-up runs"),
    "--levels": (str, "which levels, comma-separated"),
    "--dem-impacts": (int, "LIGGGHTS impactors per DEM setting"),
    "--openfoam-case": (Path, "the channel case of the mesh study"),
}
SCENE_FLAGS = ("--case", *(flag for flag, *_ in SCENE_OPTIONS))


def dest(flag: str) -> str:
    """The argparse attribute of ``flag`` (``--target-error`` -> ``target_error``)."""
    return flag.lstrip("-").replace("-", "_")


def module(name: str):
    """The module of the benchmark ``name`` (a key of :data:`BENCHMARKS`)."""
    return importlib.import_module(f"scripts.bench.{BENCHMARKS[name]}")


def scene_defaults(*left_out: str) -> dict:
    """flag -> None for the scene options (but ``left_out``), for a benchmark's ``OPTIONS``."""
    return {flag: None for flag in SCENE_FLAGS if flag not in left_out}


def save(out: Path, name: str, result: dict, writer=None, case=None, seed=None, extra=None) -> dict:
    """Write ``result`` into the reserved ``out`` (under the output contract): the files of
    ``writer(result, tmp) -> [names]``, ``<name>.json`` and ``provenance.json`` (of the case file
    ``case`` and ``seed``, plus ``extra``); returns ``result`` with ``files`` and ``out``."""
    from scripts.output import atomic_directory, provenance, write_json

    with atomic_directory(out) as tmp:
        result["files"] = [*(writer(result, tmp) if writer is not None else []), f"{name}.json"]
        write_json(tmp / f"{name}.json", result)
        write_json(tmp / "provenance.json", provenance(Path(case) if case else None, seed, extra))
    result["out"] = str(out)
    return result
