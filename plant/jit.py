"""The one numba configuration every kernel of the project is compiled with.

``law``: ``njit(cache=True, error_model="numpy", _nrt=False)``.  Divisions are
guarded by the code itself (inactive units, zero lengths), so numba's
Python-style zero-division checks are dead weight in the inner loop;
``parallel=True`` builds use numpy's model anyway, so serial and parallel
builds see the same arithmetic.  ``_nrt=False`` compiles without numba's
reference counting: laws read and write the arrays they are given and never
allocate, and with it every call of ``plant_step`` paid an atomic
increment/decrement pair per array argument (16 per step; an atomic on a
cache line both threads share when ``pj``/``pmu``/``pm`` are shared).  A law
that tried to allocate an array would fail to compile.

The on-disk cache: numba keys a cached kernel on its own source file only, so
a kernel whose callee (in another file) changed would load stale machine code.
:func:`configure_numba` therefore points numba's cache at a folder named by a
hash of the kernel sources (``source_hash()``), unless the user set
``NUMBA_CACHE_DIR``, and sets the LLVM vectoriser options.  Importing this
module changes nothing: ``configure_numba`` is called explicitly, once, by
``plant/__init__.py`` before its first kernel is decorated (numba reads its
cache folder when a ``njit(cache=True)`` function is decorated), and every
kernel of the project lives in ``plant``, ``genomes`` or ``neuroevo`` modules
that import ``plant`` first; the decorators below call it too.
"""

import hashlib
import os
import shutil
import types
from pathlib import Path

import numba
import llvmlite.binding as llvm
from numba import njit, types as nbtypes
from numba.extending import intrinsic

_ROOT = Path(__file__).resolve().parent.parent
#: The packages whose files may hold kernels.  They are read as text for the
#: cache key, never imported: this module imports none of the project.
_PACKAGES = ("plant", "genomes", "neuroevo")


def source_hash() -> str:
    """sha256 (hex) of the sources compiled into kernels, in a fixed order.

    Every file of ``plant`` and ``genomes`` (their module constants
    are frozen into the machine code), and the ``neuroevo`` modules that
    define kernels (those whose text contains ``njit`` or ``plant.jit``: the
    lockstep kernel's modules use ``law``/``law_inline`` only), subpackages
    included; editing the CLI or the plots does not invalidate the cache.
    """
    h = hashlib.sha256()
    for pkg in _PACKAGES:
        for path in sorted((_ROOT / pkg).rglob("*.py")):
            text = path.read_bytes()
            # a kernel module may build its kernels with plant.jit's decorators only
            # (law, law_inline: no "njit" in its text), and its functions inlined into
            # another file's kernel are not in numba's own per-file staleness check
            if pkg == "neuroevo" and b"njit" not in text and b"plant.jit" not in text:
                continue
            h.update(f"{path.relative_to(_ROOT).as_posix()}\0".encode())
            h.update(text)
            h.update(b"\0")
    return h.hexdigest()


def _configure_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "neuroevo" / "numba"
    here = base / source_hash()[:16]
    try:
        here.mkdir(parents=True, exist_ok=True)
        # keep the few most recent code versions, drop older ones
        others = sorted((p for p in base.iterdir() if p.is_dir() and p != here),
                        key=lambda p: p.stat().st_mtime, reverse=True)
        for old in others[3:]:
            shutil.rmtree(old, ignore_errors=True)
        os.utime(here)
    except OSError:
        return  # an unwritable home: numba falls back to __pycache__
    numba.config.CACHE_DIR = str(here)


def _configure_llvm() -> None:
    """LLVM vectoriser settings for loops over a few dozen motor units.

    - The plant step's unit loops read and write a dozen rows of ``ms`` and
      ``pmu``; LLVM cannot prove the rows disjoint at compile time and by
      default refuses a loop needing more than 8 pointer comparisons: raise
      both limits on those runtime checks.
    - Interleave two vector iterations (``-force-vector-interleave=2``): with
      it LLVM also vectorises a loop's remainder (an epilogue) and runs the
      two 8-wide halves of the seed's 16 units side by side; the
      desensitization pass gets SIMD code from 4 units on instead of 40.
      Measured 18-23 % faster at 16 and 80 units, closed-loop kernel
      unchanged.

    These change which loops get vector code, never the arithmetic: numba
    enables no fast-math, so vector and scalar code give the same bits (the
    tests check it).  They are process-wide LLVM options, set before
    anything compiles.
    """
    llvm.set_option("", "-runtime-memory-check-threshold=256")
    llvm.set_option("", "-vectorize-memory-check-threshold=512")
    llvm.set_option("", "-force-vector-interleave=2")


_CONFIGURED = False


def configure_numba() -> None:
    """Point numba's cache at this code version's folder and set the LLVM options; once.

    Process-wide and file-touching (it creates the cache folder and removes all but
    the three newest older ones), so it runs where kernels are first built, never at
    ``import neuroevo``: ``plant/__init__.py`` calls it before any decoration.  A
    second call does nothing (LLVM refuses an option given twice).
    """
    global _CONFIGURED
    if _CONFIGURED:
        return
    _CONFIGURED = True
    _configure_cache()
    _configure_llvm()


_law = njit(cache=True, error_model="numpy", _nrt=False)
_law_inline = njit(cache=True, error_model="numpy", _nrt=False, inline="always")
_law_nogil = njit(cache=True, error_model="numpy", _nrt=False, nogil=True)


def law(fn):
    """``njit(cache=True, error_model="numpy", _nrt=False)`` of ``fn`` (numba configured first)."""
    configure_numba()
    return _law(fn)


def law_nogil(fn):
    """``law`` with ``nogil=True``: a kernel that Python threads run side by side.

    For a kernel entry that a ``concurrent.futures`` pool calls on disjoint parts of
    its arrays (``neuroevo.sim.lockstep``), instead of a ``parallel=True`` build: numba's
    parfor lowering of a ``prange`` wrapper re-types and re-optimises everything it
    calls, a second compile of the whole kernel on a fresh cache.
    """
    configure_numba()
    return _law_nogil(fn)


#: ``law`` inlined into its callers by numba itself (``inline="always"``), for
#: the few laws called inside a loop that must vectorise: LLVM declines to
#: inline a function as large as ``plant.muscle.motor_unit_update``, and a
#: call in a loop body stops the loop vectoriser.
def law_inline(fn):
    """``law`` with ``inline="always"``."""
    configure_numba()
    return _law_inline(fn)


def _renamed(fn, suffix):
    """A copy of ``fn`` under another name (numba's cache files are named by it)."""
    name = fn.__name__ + suffix
    code = fn.__code__.replace(co_name=name, co_qualname=fn.__qualname__ + suffix)
    g = types.FunctionType(code, fn.__globals__, name, fn.__defaults__, fn.__closure__)
    g.__qualname__ = fn.__qualname__ + suffix
    g.__module__ = fn.__module__
    g.__doc__ = fn.__doc__
    return g


def inlined(dispatcher):
    """A ``law_inline`` build of a ``law``'s Python function, under its own name.

    For a law that one hot loop must inline (so that the loop vectorises)
    while its other callers, and the tests, call it as a function: inlining
    every call site would make numba type and LLVM optimise one copy per
    site, which costs compile time for nothing.
    """
    return law_inline(_renamed(dispatcher.py_func, "_inline"))


def parallel_and_serial(impl):
    """Compile one ``prange`` kernel twice: ``(parallel=True, parallel=False)``.

    Both builds are cached.  numba's cache index does not key on the
    ``parallel`` flag, so each build compiles a renamed copy of ``impl`` and
    gets cache files of its own.  The two agree bit for bit when iterations
    are independent (the tests check it).
    """
    configure_numba()
    par = njit(parallel=True, cache=True, error_model="numpy")(_renamed(impl, "_parallel"))
    ser = njit(parallel=False, cache=True, error_model="numpy")(_renamed(impl, "_serial"))
    return par, ser


@intrinsic
def select(typingctx, cond, a, b):
    """``a if cond else b`` as one LLVM ``select`` (no branch), for kernels: ``cond`` a
    boolean, ``a`` and ``b`` of one numba type (the value is exactly ``a`` or ``b``).

    A ternary in a vectorised loop is lowered by numba as branches; where LLVM then
    keeps a store on each path, the vectoriser makes masked stores of them
    (``vmaskmovpd``), slow on AMD cores.  A select leaves one plain store.
    """
    if not isinstance(cond, nbtypes.Boolean) or a != b:
        return None

    def codegen(context, builder, signature, args):
        c, x, y = args
        return builder.select(c, x, y)

    return a(cond, a, b), codegen
