"""The one run store for every expensive step (model ensembles, integrator.accuracy measurements,
OpenFOAM runs, LIGGGHTS ensembles, poured beds, restitution calibrations, sweep blocks).

It lives in ``lagrangian_model`` because that is the one package both ``dem_validation`` and
``scripts`` may import, and it is built on :mod:`lagrangian_model.storage` (root, locks,
manifests, code hash): pure standard library, no subprocess.

Layout under :func:`root`:

- ``<kind>/<key>/``: a complete entry; its marker ``.saltation-entry`` is written last and lists
  what the key was made of and every file of the entry with its size and SHA-256.
- ``<kind>/.<key>.tmp-<pid>-*``: an entry being built by process ``pid`` (hidden, no marker).
- ``<kind>/<key>.failed/``: the last failed build of that key, kept so that an error can name
  its log; it is never reused, and the next successful build removes it.
- ``<kind>/.<key>.lock``: builders of one key take turns (the second reuses the first's entry).
- ``scratch/<kind>-<pid>-*``: per-process work directories (:func:`scratch`); after an error
  they are moved to ``failed/``.

An entry is reused only when it is intact: its marker is valid, its key is the hash of the
record it lists, and it holds exactly the listed files, unchanged. Anything else at an entry's
place in the store (a truncated, edited or missing file, a missing marker) counts as absent:
it is built again, said in one line on stderr.

The key is a hash of the step kind, its validated inputs (any JSON-able value, see
:func:`jsonable`), the template texts it renders, a hash of the code that computes it and the
solver versions, so a change in any of them gives a new entry and an old entry is never reused
for new inputs.
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import secrets
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Callable

from lagrangian_model.errors import InputError
from lagrangian_model.storage import manifest, roots
from lagrangian_model.storage.code import code_hash  # noqa: F401  (the code part of a step's key)
from lagrangian_model.storage.locks import exclusive_lock, give_umask_mode, remove_stale

ENV = "SALTATION_RUNS"
MARKER = ".saltation-entry"
FORMAT = 2   # bump when the entry layout changes (2: the marker lists the entry's files)


def root() -> Path:
    """Absolute root of the run store (``lagrangian_model.storage.roots``): ``$SALTATION_RUNS``,
    else ``${XDG_CACHE_HOME:-~/.cache}/saltation/runs``, else a private per-user temporary
    directory; InputError naming SALTATION_RUNS when none can be used."""
    return roots.resolve(ENV, "runs")


def jsonable(value):
    """``value`` as plain JSON data, for hashing: dataclasses and pydantic models become dicts,
    paths strings, tuples lists, arrays (anything with ``tolist``) lists, non-finite floats the
    strings 'inf', '-inf', 'nan'. Raises TypeError for anything else."""
    if value is None or isinstance(value, (bool, str, int)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if hasattr(value, "model_dump"):
        return jsonable(value.model_dump())
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        items = [jsonable(v) for v in value]
        return sorted(items, key=json.dumps) if isinstance(value, (set, frozenset)) else items
    if hasattr(value, "tolist"):
        return jsonable(value.tolist())
    if hasattr(value, "__index__"):
        return int(value)
    if hasattr(value, "__float__"):
        return jsonable(float(value))
    raise TypeError(f"cannot use a {type(value).__name__} as a run-store input")


def _key(record: dict) -> str:
    return hashlib.sha256(json.dumps(record, sort_keys=True, allow_nan=False).encode()).hexdigest()[:20]


@dataclasses.dataclass(frozen=True)
class Step:
    """One expensive step: its kind, its key and what the key was computed from."""

    kind: str
    key: str
    record: dict   # format, kind, inputs, template hashes, code hash, solver versions (JSON)

    @property
    def path(self) -> Path:
        """Where the complete entry lives (under the current :func:`root`)."""
        return root() / self.kind / self.key


def step(kind: str, inputs, *, templates: dict[str, str] | None = None, code: str, solvers: dict) -> Step:
    """The store step for ``kind`` with these inputs.

    ``inputs``: the step's validated inputs (see :func:`jsonable`); ``templates``: name -> text
    of every template the step renders; ``code``: a hash of the code that computes it
    (:func:`code_hash`); ``solvers``: name -> version of every external program it runs
    (``lagrangian_model.storage.versions``).
    """
    if not kind or "/" in kind or kind.startswith("."):
        raise ValueError(f"bad step kind {kind!r}")
    texts = dict(sorted((templates or {}).items()))
    record = {"format": FORMAT, "kind": kind, "inputs": jsonable(inputs), "code": code,
              "solvers": jsonable(solvers),
              "templates": {name: hashlib.sha256(text.encode()).hexdigest() for name, text in texts.items()}}
    return Step(kind, _key(record), record)


def entry_problem(path: Path, key: str | None = None) -> str | None:
    """Why ``path`` is not an intact complete entry (of ``key``, if given), a phrase; None when it is."""
    path = Path(path)
    if path.is_symlink() or not path.is_dir():
        return "it is not a directory" if path.exists() or path.is_symlink() else "it does not exist"
    data, why = manifest.problem(path, MARKER)
    if why is not None:
        return why
    record = {k: v for k, v in data.items() if k not in ("key", "files", "dirs")}
    try:
        intact = record.get("format") == FORMAT and _key(record) == data.get("key")
    except (TypeError, ValueError):
        intact = False
    if not intact:
        return f"its {MARKER} marker does not match the key it names"
    if key is not None and data["key"] != key:
        return f"it is the entry of another key ({data['key']})"
    return None


def entry_key(path: Path) -> str | None:
    """The key of the intact complete entry at ``path`` (see :func:`entry_problem`), or None."""
    if entry_problem(path) is not None:
        return None
    return manifest.read(Path(path), MARKER)["key"]


def _rewrite_paths(exc: BaseException, old: Path, new: Path) -> None:
    """Point the messages of ``exc`` at ``new`` where they name ``old`` (a renamed work dir)."""
    exc.args = tuple(a.replace(str(old), str(new)) if isinstance(a, str) else a for a in exc.args)


def _seal(work: Path, record: dict, key: str) -> None:
    """Write the marker, last: from now on the directory counts as complete once renamed."""
    give_umask_mode(work)
    manifest.write(work, MARKER, dict(record, key=key))


def _keep_failed(work: Path, failed: Path, exc: BaseException) -> None:
    """Move a failed work directory to ``failed`` (replacing an older one) for its logs; an
    empty one (the step refused its inputs before running anything) is just removed."""
    if not any(work.iterdir()):
        work.rmdir()
        return
    shutil.rmtree(failed, ignore_errors=True)
    try:
        os.rename(work, failed)
    except OSError:
        shutil.rmtree(work, ignore_errors=True)
        return
    _rewrite_paths(exc, work, failed)


@contextlib.contextmanager
def _store_errors(where: Path, in_store: bool):
    """The store's own file operations: an OSError (a store another user owns, a full disk)
    becomes one line naming SALTATION_RUNS (or the directory given)."""
    try:
        yield
    except OSError as exc:
        field = ENV if in_store else str(where)
        advice = f"; set {ENV} to a directory you may write" if in_store else ""
        raise InputError(field, f"cannot write the run store at {exc.filename or where}: "
                                f"{exc.strerror or exc}{advice}") from None


def _replaceable(final: Path, in_store: bool) -> str | None:
    """Whether what is at ``final`` may be replaced by a new entry: None for nothing there or a
    complete entry of another key; the damage (said on stderr) for a damaged entry; InputError
    for a directory that is not an entry (only the store's own places are ours whatever they hold)."""
    if not (final.exists() or final.is_symlink()):
        return None
    if final.is_dir() and not final.is_symlink() and not any(final.iterdir()):
        return None
    why = entry_problem(final)
    if why is None:
        return None                         # a complete entry of another key (a given directory)
    ours = in_store or (final.is_dir() and not final.is_symlink() and (final / MARKER).exists())
    if not ours:
        raise InputError(str(final), "exists and is not a complete run-store entry: refusing to replace it")
    sys.stderr.write(f"saltation: note: the run-store entry {final} is damaged ({why}); building it again\n")
    return why


def build(final: Path, builder: Callable[[Path], None], record: dict, key: str,
          in_store: bool = False) -> tuple[Path, bool]:
    """The complete entry at ``final`` for ``key``: reused if there and intact, else made by ``builder``.

    ``builder(work)`` writes everything into the empty directory ``work``; when it returns, the
    marker (``record``, ``key`` and the manifest of the files) is written last and ``work`` is
    renamed to ``final``. If it raises, ``work`` becomes ``<final>.failed`` (messages naming
    files in ``work`` are rewritten to name them there) and the error propagates; an interrupt
    (KeyboardInterrupt, SIGTERM, SystemExit) leaves nothing. Builders of one ``final`` take
    turns under a lock, so a second one waits and reuses the first's entry. A damaged entry is
    built again (one line on stderr); at a given directory (``in_store`` false) anything but an
    entry of ours is refused (InputError). Returns (final, reused).
    """
    final = Path(final)
    if entry_problem(final, key) is None:
        return final, True
    parent = final.parent
    with contextlib.ExitStack() as held:
        with _store_errors(parent, in_store):
            parent.mkdir(parents=True, exist_ok=True)
            held.enter_context(exclusive_lock(parent / f".{final.name}.lock"))
        if entry_problem(final, key) is None:
            return final, True
        remove_stale(parent, f".{final.name}.tmp-")
        _replaceable(final, in_store)
        with _store_errors(parent, in_store):
            work = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-{os.getpid()}-", dir=parent))
        failed = parent / f"{final.name}.failed"
        try:
            builder(work)
            _seal(work, record, key)
        except Exception as exc:
            _keep_failed(work, failed, exc)
            raise
        except BaseException:
            shutil.rmtree(work, ignore_errors=True)
            raise
        try:
            with _store_errors(parent, in_store):
                _swap_in(work, final)
        except BaseException:
            shutil.rmtree(work, ignore_errors=True)
            raise
        shutil.rmtree(failed, ignore_errors=True)
    return final, False


def _swap_in(work: Path, final: Path) -> None:
    """Rename the sealed ``work`` to ``final``, moving whatever was there aside and deleting it."""
    if final.exists() or final.is_symlink():
        old = final.parent / f".{final.name}.tmp-{os.getpid()}-old-{secrets.token_hex(4)}"
        os.rename(final, old)
        os.rename(work, final)
        if old.is_dir() and not old.is_symlink():
            shutil.rmtree(old, ignore_errors=True)
        else:
            old.unlink()
    else:
        os.rename(work, final)


def fetch(s: Step, builder: Callable[[Path], None]) -> tuple[Path, bool]:
    """The store entry of step ``s`` (see :func:`build`): (its path, whether it was reused)."""
    return build(s.path, builder, s.record, s.key, in_store=True)


@contextlib.contextmanager
def scratch(kind: str):
    """A fresh per-process work directory ``<root>/scratch/<kind>-<pid>-<random>``.

    Removed when the block succeeds or is interrupted; after an error it is moved to
    ``<root>/failed/<name>`` (messages naming files in it are rewritten) so its logs can be
    read. Work directories left by dead processes are removed first.
    """
    base = root() / "scratch"
    with _store_errors(base, True):
        base.mkdir(parents=True, exist_ok=True)
        remove_stale(base, f"{kind}-")
        work = Path(tempfile.mkdtemp(prefix=f"{kind}-{os.getpid()}-", dir=base))
    try:
        yield work
    except Exception as exc:
        (base.parent / "failed").mkdir(exist_ok=True)
        _keep_failed(work, base.parent / "failed" / work.name, exc)
        raise
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    shutil.rmtree(work, ignore_errors=True)
