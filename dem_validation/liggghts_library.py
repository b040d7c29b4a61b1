"""LIGGGHTS in memory through its C library (Debian ``libliggghts3``: ``libliggghts.so.3``), from ctypes.

Two layers, one set of calls:

- :class:`Library`: the C library in *this* process. Arrays come back as numpy views of
  LIGGGHTS's own memory (valid until the next command: a run may sort or grow them).
- :class:`Liggghts`: the same calls served by a child process that owns the library, arrays
  copied over a pipe. This is what the DEM code uses, because LIGGGHTS 3.8 has no error
  recovery: ``Error::all`` closes its log and calls ``exit(1)``, ``Error::one`` calls
  ``MPI_Abort``, so any bad command ends the process that holds the library. In a child, only
  the child ends; the call raises :class:`~lagrangian_model.errors.RunError` naming the
  command, LIGGGHTS's ``ERROR`` line and the screen log, and the caller lives on.

Atom order: LIGGGHTS keeps atoms in its own (spatially sorted) order, which changes during a
run. :meth:`Library.gather` and :meth:`Library.scatter` work in atom-ID order (row ``i`` is atom
ID ``i + 1``); they need IDs 1..N without gaps, which is checked (the library itself only prints
a warning and leaves the buffer untouched). Per-atom fix data (``fix property/atom``) cannot be
gathered by the library: :meth:`Library.gather_fix` / :meth:`Library.scatter_fix` map it
through the atom IDs.

Screen output goes line-buffered to ``<name>.screen`` in the work directory (so the ``ERROR``
line of an ``MPI_Abort`` is not lost in a stdio buffer), the LIGGGHTS log to ``<name>.log``.

Ranks: ``Liggghts(..., np=1)`` is one serial process (``lammps_open_no_mpi``: MPI_COMM_WORLD of
a singleton). With ``np`` = N > 1 the child is ``mpirun -np N`` (``dem_validation.mpi``) of N
Python processes, each opening the library on MPI_COMM_WORLD of N ranks; each rank connects to
the caller over a Unix-domain socket in a private directory, the caller sends every request to
every rank (so all ranks make the same LIGGGHTS calls in the same order, and a rank waiting for
the next request sleeps in ``recv`` instead of spinning in an MPI broadcast), and only rank 0
answers. Global values (``natoms``, ``dt``, the box, an equal-style variable) are the same on
every rank; ``gather``/``scatter``/``gather_fix``/``scatter_fix``/``ids`` work on all atoms
(LIGGGHTS's gather sums the ranks' shares with MPI_Allreduce, the fix data is reduced the same
way through :class:`Communicator`); ``extract_atom``, ``extract_fix``, an atom-style variable
and ``nlocal`` are rank 0's local atoms only. LIGGGHTS writes its screen and log on rank 0; the
other ranks' stdout and stderr (Python errors, MPI messages) go to the same screen file through
``mpirun``.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import pickle
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import traceback
from multiprocessing.connection import Client, Connection
from pathlib import Path

import numpy as np

from lagrangian_model.errors import RunError

LIBRARY_NAME = "libliggghts.so.3"
DEBIAN_PACKAGE = "libliggghts3"
LIBRARY_ENV = "SALTATION_LIGGGHTS_LIBRARY"   # another path or name of the shared library
MPI_LIBRARY = "libmpi.so.40"                 # Open MPI 4, which the Debian LIGGGHTS links
MPI_PACKAGE = "libopenmpi3"
PACKAGE_ROOT = Path(__file__).resolve().parent.parent
START_TIMEOUT = 120.0   # s: the child's start (Python, numpy, the library and its VTK/MPI libraries)

# Atom::extract of LIGGGHTS 3.8: name -> (numpy type, values per atom; 0 = one value, a vector)
ATOM_FIELDS = {
    "id": (np.int32, 0), "type": (np.int32, 0), "mask": (np.int32, 0), "image": (np.int32, 0),
    "x": (np.float64, 3), "v": (np.float64, 3), "f": (np.float64, 3), "omega": (np.float64, 3),
    "torque": (np.float64, 3), "radius": (np.float64, 0), "rmass": (np.float64, 0),
}
# lammps_extract_global: name -> C type
GLOBALS = {"dt": ctypes.c_double, "natoms": ctypes.c_int64, "nlocal": ctypes.c_int, "nghost": ctypes.c_int,
           **{f"proc{a}": ctypes.c_int for a in "xyz"},
           **{f"sub{a}{s}": ctypes.c_double for a in "xyz" for s in ("lo", "hi")},
           **{f"box{a}{s}": ctypes.c_double for a in "xyz" for s in ("lo", "hi")}}


def _load(name: str | None = None) -> ctypes.CDLL:
    """The shared library with its C signatures; RunError naming the Debian package when absent."""
    name = name or os.environ.get(LIBRARY_ENV) or LIBRARY_NAME
    try:
        lib = ctypes.CDLL(name, mode=ctypes.RTLD_GLOBAL)
    except OSError as exc:
        raise RunError(f"the LIGGGHTS C library {name} cannot be loaded ({exc}): install the Debian package "
                       f"'{DEBIAN_PACKAGE}' (apt-get install {DEBIAN_PACKAGE})") from None
    p, i, s = ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p
    for fn, args, res in (
            ("lammps_open_no_mpi", [i, ctypes.POINTER(s), ctypes.POINTER(p)], None),
            ("lammps_close", [p], None), ("lammps_file", [p, s], None), ("lammps_command", [p, s], s),
            ("lammps_free", [p], None), ("lammps_extract_global", [p, s], p),
            ("lammps_extract_atom", [p, s], p), ("lammps_extract_fix", [p, s, i, i, i, i], p),
            ("lammps_extract_variable", [p, s, s], p), ("lammps_get_natoms", [p], i),
            ("lammps_gather_atoms", [p, s, i, i, p], None), ("lammps_scatter_atoms", [p, s, i, i, p], None)):
        f = getattr(lib, fn)
        f.argtypes, f.restype = args, res
    return lib


def _line_buffered_stdout() -> None:
    """C stdio's stdout line-buffered: LIGGGHTS writes its screen there, and MPI_Abort flushes nothing."""
    libc = ctypes.CDLL(None)
    libc.setvbuf(ctypes.c_void_p.in_dll(libc, "stdout"), None, 1, 0)   # _IOLBF


class Communicator:
    """MPI_COMM_WORLD of this process through Open MPI's C library (ctypes: no mpi4py), after
    MPI_Init (which ``lammps_open_no_mpi`` calls): ``rank``, ``size`` and the reductions the
    parallel :class:`Library` needs. Open MPI's handles are the addresses of its global objects
    (``ompi_mpi_comm_world``, ``ompi_mpi_double``, ``ompi_mpi_op_sum`` ...)."""

    TYPES = {np.dtype(np.float64): "ompi_mpi_double", np.dtype(np.int64): "ompi_mpi_int64_t"}
    OPS = {"sum": "ompi_mpi_op_sum", "max": "ompi_mpi_op_max"}

    def __init__(self, name: str = MPI_LIBRARY):
        try:
            self._mpi = mpi = ctypes.CDLL(name, mode=ctypes.RTLD_GLOBAL)
        except OSError as exc:
            raise RunError(f"the MPI library {name} cannot be loaded ({exc}): install the Debian package "
                           f"'{MPI_PACKAGE}'") from None
        p, i = ctypes.c_void_p, ctypes.c_int
        for fn, args in (("MPI_Comm_rank", [p, ctypes.POINTER(i)]), ("MPI_Comm_size", [p, ctypes.POINTER(i)]),
                         ("MPI_Allreduce", [p, p, i, p, p, p]), ("MPI_Finalized", [ctypes.POINTER(i)]),
                         ("MPI_Finalize", [])):
            f = getattr(mpi, fn)
            f.argtypes, f.restype = args, i
        self._world = self._handle("ompi_mpi_comm_world")
        self.rank, self.size = self._query(mpi.MPI_Comm_rank), self._query(mpi.MPI_Comm_size)

    def allreduce(self, values, op: str) -> np.ndarray:
        """``values`` (float64 or int64 array) reduced elementwise over all ranks with ``op``
        (``sum`` or ``max``); the same result on every rank."""
        send = np.ascontiguousarray(values)
        out = np.empty_like(send)
        code = self._mpi.MPI_Allreduce(send.ctypes.data, out.ctypes.data, send.size,
                                       self._handle(self.TYPES[send.dtype]), self._handle(self.OPS[op]), self._world)
        if code:
            raise RunError(f"MPI_Allreduce failed with MPI error code {code}")
        return out

    def finalize(self) -> None:
        """MPI_Finalize, once (mpirun counts a rank that exits without it as failed)."""
        done = ctypes.c_int()
        self._mpi.MPI_Finalized(ctypes.byref(done))
        if not done.value:
            self._mpi.MPI_Finalize()

    def _handle(self, symbol: str) -> ctypes.c_void_p:
        return ctypes.c_void_p(ctypes.addressof(ctypes.c_char.in_dll(self._mpi, symbol)))

    def _query(self, fn) -> int:
        """An integer MPI_Comm_* gives for MPI_COMM_WORLD."""
        value = ctypes.c_int()
        code = fn(self._world, ctypes.byref(value))
        if code:
            raise RunError(f"{fn.__name__} failed with MPI error code {code}")
        return value.value


class Library:
    """One LIGGGHTS instance in this process (see the module docstring; an error ends the process).

    ``log``: the LIGGGHTS log file (None: none). Screen output goes to this process's stdout.
    ``parallel``: this process is one of the ranks of an ``mpirun`` (every rank must make the same
    calls); gather and scatter then cover the atoms of all ranks.
    """

    def __init__(self, log: str | Path | None = None, library: str | None = None, parallel: bool = False):
        self._lib = _load(library)
        args = [b"liggghts", b"-log", str(log).encode() if log else b"none"]
        argv = (ctypes.c_char_p * len(args))(*args)
        handle = ctypes.c_void_p()
        self._lib.lammps_open_no_mpi(len(args), argv, ctypes.byref(handle))
        self._handle = handle
        self.comm = Communicator() if parallel else None
        self.started = False   # a first full `run` has set the system up

    # -- commands ---------------------------------------------------------------------------
    def command(self, text: str) -> None:
        """Run one LIGGGHTS command."""
        self._lib.lammps_command(self._ptr, text.encode())

    def commands(self, lines) -> None:
        """Run commands one by one (a list of lines, or a script's text; blank lines and comments skipped)."""
        if isinstance(lines, str):
            lines = lines.splitlines()
        for line in lines:
            if line.split("#", 1)[0].strip():
                self.command(line)

    def file(self, path: str | Path) -> None:
        """Run an input script (LIGGGHTS ``-in``)."""
        self._lib.lammps_file(self._ptr, str(path).encode())

    def run(self, steps: int, setup: bool = False) -> None:
        """``steps`` time steps: a full ``run`` (set-up: forces, neighbour lists) the first time
        or with ``setup`` (after fixes or atoms changed), else ``run N pre no post no``."""
        full = setup or not self.started
        self.command(f"run {int(steps)}" if full else f"run {int(steps)} pre no post no")
        self.started = True

    def batch(self, calls) -> list:
        """Run ``calls``, a list of (method name, args) of this class, in order; their results.
        One round trip for a :class:`Liggghts` session (a coupling interval: scatter, run, gather)."""
        return [getattr(self, method)(*args) for method, args in calls]

    # -- data -------------------------------------------------------------------------------
    @property
    def natoms(self) -> int:
        """Number of atoms in the system."""
        return int(self.extract_global("natoms"))

    def extract_global(self, name: str) -> float | int:
        """A global value (``dt``, ``natoms``, ``boxxlo`` ... ``boxzhi``, the processor grid
        ``procx``/``procy``/``procz``) or this rank's ``nlocal``/``nghost`` and sub-domain
        ``subxlo`` ... ``subzhi``."""
        ctype = GLOBALS.get(name)
        if ctype is None:
            raise RunError(f"LIGGGHTS global {name!r} is not one of {', '.join(GLOBALS)}")
        ptr = self._lib.lammps_extract_global(self._ptr, name.encode())
        return ctypes.cast(ptr, ctypes.POINTER(ctype))[0]

    def extract_atom(self, name: str) -> np.ndarray:
        """The local atoms' ``name`` (ATOM_FIELDS) as a view, shape (nlocal,) or (nlocal, 3), in LIGGGHTS's order."""
        if name not in ATOM_FIELDS:
            raise RunError(f"LIGGGHTS atom field {name!r} is not one of {', '.join(ATOM_FIELDS)}")
        dtype, cols = ATOM_FIELDS[name]
        ptr = self._lib.lammps_extract_atom(self._ptr, name.encode())
        return self._view(ptr, dtype, cols, f"atom field {name!r}")

    def extract_fix(self, fix_id: str, columns: int) -> np.ndarray:
        """Per-atom data of fix ``fix_id`` as a view: (nlocal,) for ``columns`` 0 (a vector), else
        (nlocal, columns) (a ``fix property/atom ... vector`` with that many values)."""
        ptr = self._lib.lammps_extract_fix(self._ptr, fix_id.encode(), 1, 2 if columns else 1, 0, 0)
        return self._view(ptr, np.float64, columns, f"per-atom data of fix {fix_id!r}")

    def extract_variable(self, name: str, group: str | None = None) -> float | np.ndarray:
        """An equal-style variable's value, or an atom-style one's per-atom values (copy) for ``group``."""
        ptr = self._lib.lammps_extract_variable(self._ptr, name.encode(), group.encode() if group else None)
        if not ptr:
            raise RunError(f"LIGGGHTS has no equal- or atom-style variable {name!r}"
                           + (f" (or no group {group!r})" if group else ""))
        try:
            if group is None:
                return ctypes.cast(ptr, ctypes.POINTER(ctypes.c_double))[0]
            n = self.extract_global("nlocal")
            return np.ctypeslib.as_array(ctypes.cast(ptr, ctypes.POINTER(ctypes.c_double)), (n,)).copy()
        finally:
            self._lib.lammps_free(ptr)

    def ids(self) -> np.ndarray:
        """Atom IDs of the local atoms, in LIGGGHTS's order (copy)."""
        return self.extract_atom("id").copy()

    def gather(self, name: str) -> np.ndarray:
        """``name`` of every atom in ID order: shape (natoms,) or (natoms, 3); row i is atom ID i + 1."""
        dtype, cols = ATOM_FIELDS[name] if name in ATOM_FIELDS else (None, 0)
        if dtype is None:
            raise RunError(f"LIGGGHTS atom field {name!r} is not one of {', '.join(ATOM_FIELDS)}")
        if dtype is np.int32 and cols:
            raise RunError("lammps_gather_atoms copies column 0 only for integer arrays (LIGGGHTS 3.8)")
        n = self._consecutive_ids()
        out = np.zeros((n, cols) if cols else (n,), dtype=dtype)
        self._lib.lammps_gather_atoms(self._ptr, name.encode(), 0 if dtype is np.int32 else 1, max(cols, 1),
                                      out.ctypes.data)
        return out

    def scatter(self, name: str, values) -> None:
        """Set ``name`` of every atom from ``values`` in ID order (shape as :meth:`gather` gives)."""
        dtype, cols = ATOM_FIELDS.get(name, (None, 0))
        if dtype is None:
            raise RunError(f"LIGGGHTS atom field {name!r} is not one of {', '.join(ATOM_FIELDS)}")
        n = self._consecutive_ids()
        data = np.ascontiguousarray(values, dtype=dtype)
        if data.shape != ((n, cols) if cols else (n,)):
            raise RunError(f"scatter {name!r}: {data.shape} values for {n} atoms of {max(cols, 1)} each")
        self._lib.lammps_scatter_atoms(self._ptr, name.encode(), 0 if dtype is np.int32 else 1, max(cols, 1),
                                       data.ctypes.data)

    def gather_fix(self, fix_id: str, columns: int) -> np.ndarray:
        """Per-atom data of fix ``fix_id`` of every atom in ID order: each rank places its local
        atoms, the ranks' shares are summed (each atom is local on one rank)."""
        n = self._consecutive_ids()
        local = self.extract_fix(fix_id, columns)
        out = np.zeros((n, *local.shape[1:]))
        out[self.extract_atom("id") - 1] = local
        return out if self.comm is None else self.comm.allreduce(out, "sum")

    def scatter_fix(self, fix_id: str, columns: int, values) -> None:
        """Write per-atom data of fix ``fix_id`` from ``values`` in ID order."""
        n = self._consecutive_ids()
        data = np.asarray(values, dtype=np.float64)
        if data.shape != ((n, columns) if columns else (n,)):
            raise RunError(f"scatter to fix {fix_id!r}: {data.shape} values for {n} atoms of {max(columns, 1)} each")
        self.extract_fix(fix_id, columns)[:] = data[self.extract_atom("id") - 1]   # this rank's atoms

    # -- life ---------------------------------------------------------------------------------
    def close(self) -> None:
        """Destroy the instance (idempotent)."""
        if self._handle is not None:
            self._lib.lammps_close(self._handle)
            self._handle = None

    def __enter__(self) -> "Library":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def _ptr(self):
        if self._handle is None:
            raise RunError("the LIGGGHTS instance is closed")
        return self._handle

    def _consecutive_ids(self) -> int:
        """natoms, after checking that the atom IDs are 1..natoms and every atom is local on one
        rank (atom IDs are unique: natoms local atoms with IDs in 1..natoms are all of them)."""
        if self.comm is not None:
            return self._consecutive_ids_on_ranks()
        n, nlocal = self.natoms, self.extract_global("nlocal")
        ids = self.extract_atom("id")
        if nlocal != n or (n and (ids.min() != 1 or ids.max() != n)):
            raise RunError(f"LIGGGHTS atom IDs are not 1..{n} on this process ({nlocal} local atoms, IDs "
                           f"{ids.min() if nlocal else '-'}..{ids.max() if nlocal else '-'}): gather and scatter "
                           "need consecutive IDs")
        return n

    def _consecutive_ids_on_ranks(self) -> int:
        # one MPI_MAX over [largest ID, -smallest ID, each rank's atom count in its own slot]:
        # a collective per check, and gather and scatter check before every call
        n, ids, comm = self.natoms, self.extract_atom("id"), self.comm
        mine = np.zeros(2 + comm.size, dtype=np.int64)
        mine[:2] = ids.max(initial=0), -ids.min(initial=n + 1)
        mine[2 + comm.rank] = ids.size
        extremes = comm.allreduce(mine, "max")
        high, low, total = int(extremes[0]), int(-extremes[1]), int(extremes[2:].sum())
        if total != n or (n and (low != 1 or high != n)):
            raise RunError(f"LIGGGHTS atom IDs are not 1..{n} over {comm.size} ranks ({total} local atoms in "
                           f"all, IDs {low}..{high}): gather and scatter need consecutive IDs")
        return n

    def _view(self, ptr, dtype, cols: int, what: str) -> np.ndarray:
        if not ptr:
            raise RunError(f"LIGGGHTS has no {what}")
        n = self.extract_global("nlocal")
        ctype = np.ctypeslib.as_ctypes_type(dtype)
        if cols:   # T** with the rows in one block (LIGGGHTS's memory->create)
            rows = ctypes.cast(ptr, ctypes.POINTER(ctypes.POINTER(ctype)))
            return np.ctypeslib.as_array(rows[0], (n, cols)) if n else np.zeros((0, cols), dtype)
        return np.ctypeslib.as_array(ctypes.cast(ptr, ctypes.POINTER(ctype)), (n,)) if n else np.zeros(0, dtype)


# ------------------------------------------------------------------------------------------------
# the session in a child process

def _serve(fd: int, workdir: str, name: str, library: str) -> None:
    """Child process: own one :class:`Library` and answer (method, args) requests on the socket
    ``fd`` until 'close' or the end of the connection. stdout/stderr are the screen file."""
    conn = Connection(fd)
    os.chdir(workdir)
    os.environ.setdefault("OMPI_MCA_ess_singleton_isolated", "1")   # as dem_validation.runner's serial runs
    _line_buffered_stdout()
    try:
        lib = Library(f"{name}.log", library or None)
    except RunError as exc:
        conn.send(("error", str(exc)))
        return
    conn.send(("ok", None))
    _requests(lib, conn, True)


def _serve_rank(address: str, workdir: str, name: str, library: str) -> None:
    """One rank of an ``mpirun``: connect to the caller at ``address``, open the library on all
    ranks, say ("ok", (rank, pid)) and serve the requests every rank receives; only rank 0 answers them."""
    conn = Client(address, family="AF_UNIX")
    os.chdir(workdir)
    _line_buffered_stdout()
    try:
        lib = Library(f"{name}.log", library or None, parallel=True)
    except RunError as exc:
        conn.send(("error", str(exc)))
        return
    conn.send(("ok", (lib.comm.rank, os.getpid())))
    try:
        _requests(lib, conn, lib.comm.rank == 0)
    finally:
        lib.comm.finalize()


def _requests(lib: Library, conn: Connection, answer: bool) -> None:
    """Run the (method, args) requests arriving on ``conn`` on ``lib`` until 'close' or the end of
    the connection; send each result (or error) when ``answer``."""
    while True:
        try:
            method, args = conn.recv()
        except EOFError:   # the caller is gone
            lib.close()
            return
        if method == "close":
            lib.close()
            if answer:
                conn.send(("ok", None))
            return
        try:
            result = getattr(lib, method)(*args)
            results = result if method == "batch" else [result]
            results = [r.copy() if isinstance(r, np.ndarray) else r for r in results]
            reply = ("ok", results if method == "batch" else results[0])
        except RunError as exc:
            reply = ("error", str(exc))
        except Exception:   # a bug on this side: hand the traceback to the caller
            reply = ("error", traceback.format_exc())
        if answer:
            conn.send(reply)


_CHILD = ("import sys; from dem_validation.liggghts_library import _serve; "
          "_serve(int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4])")
_RANK = ("import sys; from dem_validation.liggghts_library import _serve_rank; "
         "_serve_rank(sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4])")


class Liggghts:
    """A LIGGGHTS instance in a child process (the module docstring): :class:`Library`'s calls,
    arrays copied. Use as a context manager, or call :meth:`close`.

    ``workdir``: where LIGGGHTS runs (relative file names in commands are relative to it) and
    writes ``<name>.screen`` and ``<name>.log``. ``timeout``: seconds one call may take.
    ``np``: MPI ranks (1: one serial process; N > 1: ``mpirun -np N``, see the module docstring).
    """

    CALLS = ("command", "commands", "file", "run", "batch", "extract_global", "extract_atom", "extract_fix",
             "extract_variable", "ids", "gather", "scatter", "gather_fix", "scatter_fix")

    def __init__(self, workdir: str | Path, name: str = "liggghts", timeout: float = 3600.0,
                 library: str | None = None, np: int = 1):
        self.workdir = Path(workdir).resolve()
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.screen = self.workdir / f"{name}.screen"
        self.log = self.workdir / f"{name}.log"
        self.timeout = timeout
        self.np = int(np)
        self.rank_pids: list[int] = []   # the ranks' process IDs (np > 1)
        self._process, self._conns = None, []
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(PACKAGE_ROOT), os.environ.get("PYTHONPATH", "")]))
        if self.np > 1:
            self._start_ranks(name, library, env)
            return
        ours, theirs = socket.socketpair()
        with ours, theirs, open(self.screen, "wb") as screen:
            self._process = subprocess.Popen(
                [sys.executable, "-c", _CHILD, str(theirs.fileno()), str(self.workdir), name, library or ""],
                pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL, stdout=screen, stderr=subprocess.STDOUT,
                env=env, cwd=self.workdir)
            self._conn = Connection(ours.detach())
        self._conns = [self._conn]
        self._answer("start", START_TIMEOUT)

    def _start_ranks(self, name: str, library: str | None, env: dict) -> None:
        """``mpirun -np N`` of :func:`_serve_rank`; wait for every rank to connect and open the library."""
        from .mpi import mpirun_command, mpirun_failure

        private = tempfile.mkdtemp(prefix="saltation-liggghts-")   # mode 0700: only this user connects
        address = os.path.join(private, "socket")
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        conns = []
        try:
            argv = mpirun_command([sys.executable, "-c", _RANK, address, str(self.workdir), name, library or ""],
                                  self.np)
            listener.bind(address)
            listener.listen(self.np)
            listener.settimeout(0.5)
            with open(self.screen, "wb") as screen:
                self._process = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=screen,
                                                 stderr=subprocess.STDOUT, env=env, cwd=self.workdir,
                                                 start_new_session=True)
            deadline = time.monotonic() + START_TIMEOUT
            while len(conns) < self.np:
                try:
                    sock, _ = listener.accept()
                except socket.timeout:
                    if self._process.poll() is not None or time.monotonic() > deadline:
                        break
                    continue
                sock.setblocking(True)
                conns.append(Connection(sock.detach()))
            replies = [conn.recv() if conn.poll(max(deadline - time.monotonic(), 1.0)) else ("error", None)
                       for conn in conns]
        except (EOFError, OSError):
            replies = [("error", None)]
        finally:
            listener.close()
            shutil.rmtree(private, ignore_errors=True)
        failed = next((value for status, value in replies if status == "error"), None)
        if len(conns) < self.np or failed is not None or not replies:
            for conn in conns:
                conn.close()
            if self._process is not None:
                self._stop(5.0)
            if failed:   # the library's own message (e.g. it is not installed), the same on every rank
                raise RunError(failed)
            text = self.screen.read_text(errors="replace") if self.screen.exists() else ""
            why = (mpirun_failure(text) or screen_error(self.screen)
                   or f"{len(conns)} of {self.np} ranks started within {START_TIMEOUT:.0f} s")
            raise RunError(f"liggghts library on {self.np} ranks did not start ({why}); log: {self.screen}")
        order = sorted(range(self.np), key=lambda k: replies[k][1][0])
        self._conns = [conns[k] for k in order]
        self.rank_pids = [replies[k][1][1] for k in order]
        self._conn = self._conns[0]

    def __getattr__(self, method: str):
        if method not in Liggghts.CALLS:
            raise AttributeError(method)
        return lambda *args: self.call(method, *args)

    @property
    def natoms(self) -> int:
        """Number of atoms in the system."""
        return int(self.call("extract_global", "natoms"))

    def call(self, method: str, *args):
        """Run ``Library.<method>(*args)`` in the child and return its result."""
        if self._process is None:
            raise RunError("the LIGGGHTS session is closed")
        request = pickle.dumps((method, args), pickle.HIGHEST_PROTOCOL)
        try:
            for conn in self._conns:   # every rank makes every call
                conn.send_bytes(request)
        except (BrokenPipeError, OSError):
            return self._died(method, args)
        return self._answer(self._describe(method, args), self.timeout, method, args)

    def close(self) -> None:
        """End the child (idempotent); it destroys its instance first."""
        if self._process is None:
            return
        with contextlib.suppress(BrokenPipeError, EOFError, OSError):
            for conn in self._conns:
                conn.send(("close", ()))
            if self._conn.poll(30.0):
                self._conn.recv()
        self._stop(30.0)

    def __enter__(self) -> "Liggghts":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        with contextlib.suppress(Exception):
            self.close()

    def _answer(self, what: str, timeout: float, method: str = "start", args=()):
        try:
            ready = self._conn.poll(timeout)
        except (EOFError, OSError):
            ready = True
        if not ready:
            self._stop(0.0)
            raise RunError(f"liggghts library: {what} took longer than {timeout:.0f} s; log: {self.screen}")
        try:
            status, value = self._conn.recv()
        except (EOFError, OSError):
            return self._died(method, args)
        if status == "error":
            if method == "start":
                self._stop(30.0)
            raise RunError(value if method == "start" else f"liggghts library: {what}: {value}")
        return value

    def _died(self, method: str, args):
        """The child ended inside a call: LIGGGHTS's ERROR line (or the exit status) as a RunError."""
        code = self._stop(30.0)
        error = screen_error(self.screen)
        command = failed_command(self.log)
        where = f"command {command!r}" if command else self._describe(method, args)
        why = error or f"the process ended with exit status {code}"
        raise RunError(f"liggghts failed in {where} ({why}); log: {self.screen}")

    def _stop(self, wait: float) -> int:
        """Wait up to ``wait`` s for the child to end, then kill it (``mpirun``: its whole process
        group, SIGTERM first so that it takes its ranks down); close the connections; its exit status."""
        process, self._process = self._process, None
        try:
            code = process.wait(wait) if wait > 0.0 else None
        except subprocess.TimeoutExpired:
            code = None
        if code is None and self.np == 1:
            process.kill()
            code = process.wait()
        elif code is None:
            for sig, grace in ((signal.SIGTERM, 10.0), (signal.SIGKILL, None)):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, sig)
                try:
                    code = process.wait(grace)
                    break
                except subprocess.TimeoutExpired:
                    continue
        if self.np > 1:   # a rank can outlive mpirun by a moment: take the whole group down, wait for it
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(process.pid, signal.SIGKILL)
            deadline = time.monotonic() + 10.0
            while not all(_exited(pid) for pid in self.rank_pids) and time.monotonic() < deadline:
                time.sleep(0.05)
        for conn in self._conns:
            conn.close()
        return code

    @staticmethod
    def _describe(method: str, args) -> str:
        if method == "command":
            return f"command {args[0]!r}"
        if method == "commands":
            return "commands " + (repr(args[0][:200]) if isinstance(args[0], str) else f"({len(args[0])} lines)")
        if method in ("file", "run"):
            return f"{method} {args[0]}"
        if method == "batch":
            return "batch [" + ", ".join(Liggghts._describe(m, a) for m, a in args[0]) + "]"
        return method


def _exited(pid: int) -> bool:
    """The process has ended (gone, or a zombie its new parent has not reaped yet)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except (FileNotFoundError, ProcessLookupError):
        return True


def failed_command(log: Path) -> str | None:
    """The command LIGGGHTS echoed to its log just before its ``ERROR`` line, or None."""
    try:
        lines = [line.strip() for line in Path(log).read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return None
    k = next((i for i, line in enumerate(lines) if line.startswith("ERROR")), None)
    return lines[k - 1] if k else None


def screen_error(screen: Path) -> str | None:
    """The first ``ERROR`` line LIGGGHTS wrote to a screen file, or None."""
    try:
        text = Path(screen).read_text(errors="replace")
    except OSError:
        return None
    return next((line.strip() for line in text.splitlines() if line.startswith("ERROR")), None)
