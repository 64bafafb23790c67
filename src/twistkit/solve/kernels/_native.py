"""Ahead-of-time copies of the serial integrator, loaded with ctypes (no numba at run time).

A process that calls a numba function for the first time spends tenths of a second in numba
itself (importing it, building its typing and target registries, loading the cache) before
any kernel runs, whatever the size of the run.  :func:`build` compiles one C-callable entry
point around the serial :func:`~twistkit.solve.kernels._dop853.advance` and
:func:`~twistkit.solve.kernels._dop853.advance_lean` (the same numba-compiled code: a
``cfunc`` whose arguments are raw pointers, turned into arrays by ``numba.carray``), emits
its object code with llvmlite (position-independent, for the host CPU) and links it with
the C compiler into a shared library; :func:`load` opens that library with ctypes, which
costs about a millisecond and imports no numba.

The library's name carries a hash of the kernel sources, of numba's and llvmlite's
versions and of the CPU, so an edited kernel or another machine never loads a stale copy.
It lives next to numba's own cache (``NUMBA_CACHE_DIR`` alone if set, else ``__pycache__`` of
this package, else a user cache folder).  Building needs a C compiler (``cc``); without one, or
on any error, :func:`build` returns ``None`` and the integrator keeps using numba.

The compiled code calls a few numba run-time helpers: ``numba_nextafter`` (the step-size
floor) is given its C definition; the others serve only paths that the integrator never
takes (raising; allocating the ring's scratch, which the integrator's work rows always
carry) and abort the process if reached.  A library whose object code needs any other
numba symbol is refused (:func:`_undefined_ok`), and numba stays in charge.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["build", "load", "library_path", "library_name", "available", "ensure_built",
           "cache_dirs", "sources_mtime"]

_HERE = Path(__file__).resolve().parent
_SOURCES = ("_layout.py", "_codegen.py", "_sincos.py", "_numba.py", "_dop853.py",
            "_native.py")

#: C definitions of the numba run-time helpers the object code refers to.
_STUBS = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
double numba_nextafter(double a, double b) { return nextafter(a, b); }
void NRT_Free(void *p) { free(p); }
void NRT_MemInfo_call_dtor(void *mi) { (void)mi; }
static void twistkit_unreachable(const char *what) {
    fprintf(stderr, "twistkit native kernels: unexpected call of %s\n", what);
    abort();
}
#define UNREACHABLE(name) void name(void) { twistkit_unreachable(#name); }
UNREACHABLE(numba_do_raise)
UNREACHABLE(numba_gil_ensure)
UNREACHABLE(numba_gil_release)
UNREACHABLE(numba_runtime_build_excinfo_struct)
UNREACHABLE(numba_unpickle)
UNREACHABLE(NRT_Allocate)
UNREACHABLE(NRT_MemInfo_alloc)
UNREACHABLE(NRT_MemInfo_alloc_aligned)
"""
#: Symbols the stubs define; the library is refused if its object code needs another one
#: that is neither in the C library nor in Python's C API.
_KNOWN = {"numba_nextafter", "NRT_Free", "NRT_MemInfo_call_dtor", "numba_do_raise",
          "numba_gil_ensure", "numba_gil_release", "numba_runtime_build_excinfo_struct",
          "numba_unpickle", "NRT_Allocate", "NRT_MemInfo_alloc", "NRT_MemInfo_alloc_aligned"}

_ENTRY = "twistkit_advance"
_LOADED: dict[str, Any] = {}
_BUILD_LOCK = threading.Lock()


def _cpu_id() -> str:
    """What the emitted code depends on: machine, and the CPU's model and flags (Linux)."""
    parts = [platform.system(), platform.machine()]
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith(("model name", "flags")):
                    parts.append(line.strip())
                if len(parts) >= 4:
                    break
    except OSError:
        pass
    return "|".join(parts)


def _key() -> str:
    h = hashlib.sha256()
    for name in _SOURCES:
        h.update((_HERE / name).read_bytes())
    for dist in ("numba", "llvmlite", "numpy", "scipy"):  # scipy: DOP853's tableau
        try:
            h.update(metadata.version(dist).encode())
        except metadata.PackageNotFoundError:  # pragma: no cover
            h.update(b"-")
    h.update(sys.version.encode())
    h.update(_cpu_id().encode())
    return h.hexdigest()[:20]


def cache_dirs() -> list[Path]:
    """``NUMBA_CACHE_DIR`` alone when set (as numba does), else ``__pycache__`` here, else a
    user cache folder."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return [Path(env)]
    return [_HERE / "__pycache__",
            Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "twistkit"]


def library_name() -> str:
    """The file name of the library for the current sources (and versions, and CPU)."""
    return f"twistkit_kernels_{_key()}.so"


def sources_mtime() -> float:
    """The newest modification time of the kernel sources the library is built from."""
    return max((_HERE / name).stat().st_mtime for name in _SOURCES)


def library_path() -> Path | None:
    """Where the library for the current sources lives, if it has been built."""
    name = library_name()
    for d in cache_dirs():
        if (d / name).is_file():
            return d / name
    return None


def available() -> bool:
    """Whether :func:`load` finds a library (the native path is used only on Linux)."""
    return sys.platform.startswith("linux") and load() is not None


def _c_signature() -> Any:
    from numba import types

    i64, f64, P = types.int64, types.float64, types.CPointer
    return i64(i64, P(i64), P(f64), P(f64), i64, P(f64), i64, P(f64), P(f64), P(f64), i64, P(f64),
               i64, P(f64), P(f64), P(i64), f64, f64, f64, f64, i64, i64, P(f64), P(f64),
               P(f64), P(f64), i64, i64)


def _entry_source() -> Callable[..., Any]:
    from numba import carray

    from twistkit.solve.kernels._dop853 import advance, advance_lean

    def twistkit_advance(lean, ipar_p, fpar_p, theta_p, ntheta, w_p, nw, y_p, ynew_p, k_p,
                         nrows, te_p, m, yout_p, fst_p, ist_p, t_bound, rtol, atol, max_step,
                         max_steps, budget, cw_p, sw_p, bc_p, bs_p, nbc, n):
        ipar = carray(ipar_p, 3)
        fpar = carray(fpar_p, 6)
        theta = carray(theta_p, ntheta)  # n offsets, or [2 pi q] (generated offsets)
        w = carray(w_p, nw)
        y = carray(y_p, n)
        ynew = carray(ynew_p, n)
        K = carray(k_p, (nrows, n))
        te = carray(te_p, m)
        yout = carray(yout_p, (m, n))
        fst = carray(fst_p, 2)
        ist = carray(ist_p, 6)
        cw = carray(cw_p, n)
        sw = carray(sw_p, n)
        bc = carray(bc_p, nbc)
        bs = carray(bs_p, nbc)
        if lean:
            return advance_lean(ipar, fpar, theta, w, y, ynew, K, te, yout, fst, ist, t_bound,
                                rtol, atol, max_step, max_steps, budget, cw, sw, bc, bs)
        return advance(ipar, fpar, theta, w, y, ynew, K, te, yout, fst, ist, t_bound, rtol,
                       atol, max_step, max_steps, budget, cw, sw, bc, bs)

    return twistkit_advance


def build(quiet: bool = True) -> Path | None:
    """Compile and link the library for the current sources; its path, or ``None``.

    Takes a few seconds (numba compiles the wrapper around the cached ``advance`` code, LLVM
    emits it, ``cc`` links it); a library that already exists is returned at once.
    """
    found = library_path()
    if found is not None:
        if "fn" in _LOADED and _LOADED["fn"] is None:
            # built by another process after this one found none: the next load() opens it
            _LOADED.pop("fn")
        return found
    if not sys.platform.startswith("linux"):
        return None
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    try:
        import llvmlite.binding as llvm
        from numba import cfunc

        entry = cfunc(_c_signature(), nopython=True, error_model="numpy")(_entry_source())
        # a private copy of the linked module, the entry point renamed to a plain C name
        module = llvm.parse_assembly(str(entry._library._final_module))
        module.get_function(entry.native_name).name = _ENTRY
        module.verify()
        target = llvm.Target.from_triple(module.triple)
        tm = target.create_target_machine(cpu=llvm.get_host_cpu_name(),
                                          features=llvm.get_host_cpu_features().flatten(),
                                          opt=3, reloc="pic", codemodel="default")
        obj = tm.emit_object(module)
        name = f"twistkit_kernels_{_key()}.so"
        with tempfile.TemporaryDirectory(prefix="twistkit-native-") as tmp:
            tmpd = Path(tmp)
            (tmpd / "k.o").write_bytes(obj)
            (tmpd / "stubs.c").write_text(_STUBS)
            so = tmpd / name
            subprocess.run([cc, "-shared", "-O2", "-fPIC", "-o", str(so), str(tmpd / "k.o"),
                            str(tmpd / "stubs.c"), "-lm"], check=True, capture_output=True)
            if not _undefined_ok(so):
                return None
            for d in cache_dirs():
                try:
                    d.mkdir(parents=True, exist_ok=True)
                    dest = d / name
                    part = d / (name + f".{os.getpid()}.part")
                    shutil.copyfile(so, part)
                    os.replace(part, dest)  # atomic: a reader never sees half a library
                    return dest
                except OSError:
                    continue
    except Exception as exc:  # any failure: numba stays in charge
        if not quiet:
            print(f"twistkit: native kernels not built: {exc}", file=sys.stderr)
        return None
    return None


def _undefined_ok(so: Path) -> bool:
    """Whether every undefined symbol of ``so`` is libc/libm, Python's C API or a stub."""
    nm = shutil.which("nm")
    if nm is None:
        return True  # ctypes will refuse the library if a symbol is missing
    out = subprocess.run([nm, "-u", str(so)], capture_output=True, text=True).stdout
    for line in out.splitlines():
        sym = line.split()[-1].split("@")[0]
        if sym.startswith(("numba", "NRT", "_numba")) and sym not in _KNOWN:
            return False
    return True


def load() -> Callable[..., int] | None:
    """The library's ``advance`` entry point, opened once per process.

    ``None`` if it has not been built for the current sources, or if the environment
    variable ``TWISTKIT_NATIVE=0`` switches the native path off.
    """
    if os.environ.get("TWISTKIT_NATIVE", "1") == "0":  # switched off: numba only
        return None
    if "fn" in _LOADED:
        return _LOADED["fn"]
    fn = None
    path = library_path() if sys.platform.startswith("linux") else None
    if path is not None:
        try:
            lib = ctypes.CDLL(str(path))
            fn = getattr(lib, _ENTRY)
            i64, ptr, f64 = ctypes.c_int64, ctypes.c_void_p, ctypes.c_double
            fn.restype = i64
            fn.argtypes = [i64, ptr, ptr, ptr, i64, ptr, i64, ptr, ptr, ptr, i64, ptr, i64, ptr,
                           ptr, ptr, f64, f64, f64, f64, i64, i64, ptr, ptr, ptr, ptr, i64, i64]
        except (OSError, AttributeError):
            fn = None
    _LOADED["fn"] = fn
    return fn


def ensure_built() -> None:
    """Build the library once if it is missing (called after a serial run used numba).

    At most one attempt per process; across processes a lock file lets one build while the
    others go on with numba, and a marker file remembers a failed build (no compiler, an
    unknown run-time symbol) so that it is not retried for the same sources.
    ``TWISTKIT_NATIVE=0`` switches this off.
    """
    if os.environ.get("TWISTKIT_NATIVE", "1") == "0" or not sys.platform.startswith("linux"):
        return
    if _LOADED.get("fn") is not None or _LOADED.get("tried"):
        return
    with _BUILD_LOCK:
        if _LOADED.get("tried"):
            return
        _LOADED["tried"] = True
        import fcntl

        for d in cache_dirs():
            try:
                d.mkdir(parents=True, exist_ok=True)
                lock = open(d / "twistkit_kernels.lock", "w")  # noqa: SIM115
            except OSError:
                continue
            break
        else:
            return
        with lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return  # another process is building it
            marker = d / f"twistkit_kernels_{_key()}.failed"
            if marker.exists():
                return
            if build() is None:
                try:
                    marker.touch()
                except OSError:
                    pass
            _LOADED.pop("fn", None)  # the next load() opens the new library
