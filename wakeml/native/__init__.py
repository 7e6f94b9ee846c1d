"""Small C kernels, built on first use with the machine's C compiler and cached on disk.

Some per-pixel work is quicker as one loop in C than as tensor operations, compiled or
not: the median filter's comparator network (``wakeml.physics.median``) keeps its live
planes in the core's cache only when it runs row block by row block, which neither eager
torch nor inductor does (docs/simulator.md, "Speckle and denoising"), velocity bunching
(``wakeml.physics.bunching``) works out and deposits one row of cells at a time where tensor
operations make twenty passes over the grid and four scatters ("Imaging"), and the speckle's
draws (``wakeml.physics.speckle_native``) read each uniform's quantile off its bits in one loop,
where the tensor version takes a logarithm, an exponential and some fifteen passes, and
their uniforms (``wakeml.physics.uniforms_native``) are torch's Mersenne Twister run in vector
loops where torch makes one word at a time, the
facet NRCS (``wakeml.physics.facet_table_native``) is read off its table and mixed in one pass
where the tensor version makes some six, and the resize to the output grid
(``wakeml.physics.resize_native``) makes its two sparse products and the transposes between
them in the core's cache where torch makes some ten calls an image. Such a
kernel is a C file in this package, with no dependency but the C library.

``library(name)`` compiles ``name.c`` once per machine into a shared library and loads it
with ``ctypes``. The build is keyed by the source, the compiler and its version, the flags
and the processor (the code is built for the processor it runs on, ``-march=native``, where
``/proc/cpuinfo`` names its instruction sets; else for the architecture's baseline), so a
cache shared by several machines never loads code built for another one. It is written
to a temporary name and renamed into place, so processes that build at once (DataLoader
workers) never load a half-written file. A kernel holds no lock and starts no thread, so a
forked process may call it.

Where no compiler works (or it takes over ``COMPILE_TIMEOUT_S``), ``library`` returns None
with one warning per kernel, and under ``WAKEML_NATIVE=0`` silently; the callers then run
their torch kernels, which give the same values (the median's) or the same to float rounding
(velocity bunching's, whose deposits add in another order, the speckle's, whose tables
agree with the tensor version's within about 1e-9, the facet table's, whose exponential
is its own, and the resize's, which adds the same terms in the same order, but in its own
build), or the same numbers bit for bit (the uniforms').

Environment:
    WAKEML_NATIVE: ``0`` turns the C kernels off.
    WAKEML_NATIVE_CACHE: the folder of built libraries; by default
        ``$XDG_CACHE_HOME/wakeml/native`` (``~/.cache/wakeml/native``); where that cannot
        be written, ``wakeml-native-<user>`` in the temporary directory, used only if this
        user alone owns and writes it.
    CC: the C compiler; by default the first of ``cc``, ``gcc`` and ``clang`` found.
"""

import ctypes
import functools
import getpass
import hashlib
import os
import platform
import shutil
import stat
import subprocess
import tempfile
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

K = TypeVar("K")

FLAGS = ("-O3", "-fno-fast-math", "-ffp-contract=off", "-std=c11", "-shared", "-fPIC")
"""Flags of every build (IEEE rules kept: the median relies on NaN comparing unequal to itself,
and velocity bunching on computing its shares as torch does, with no fused multiply-add);
``-march=native`` is added where the compiler takes it and the processor's instruction sets
are known, so that the cache's key can tell processors apart."""

COMPILE_TIMEOUT_S = 120.0
"""How long a build may take before it counts as failed (a few tenths of a second here)."""

_SOURCES = Path(__file__).resolve().parent


def enabled() -> bool:
    """False when ``WAKEML_NATIVE=0`` turns the C kernels off."""
    return os.environ.get("WAKEML_NATIVE", "1").strip().lower() not in ("0", "false", "no", "off")


def cache_dir() -> Path:
    """Where built libraries are kept (``WAKEML_NATIVE_CACHE``, else the user's cache)."""
    chosen = os.environ.get("WAKEML_NATIVE_CACHE")
    if chosen:
        return Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            base = str(Path.home() / ".cache")
        except RuntimeError:  # no home directory known for this user
            return _temporary_cache()
    return Path(base) / "wakeml" / "native"


def _temporary_cache() -> Path:
    try:
        user = getpass.getuser()
    except (KeyError, OSError):  # a user id with no name (some containers)
        user = str(os.getuid()) if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"wakeml-native-{user}"


def compiler() -> str | None:
    """The C compiler to build with: ``CC``, else the first of cc, gcc and clang on the PATH."""
    chosen = os.environ.get("CC")
    if chosen:
        return shutil.which(chosen) or chosen
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name)
        if found:
            return found
    return None


def processor_identity() -> str:
    """What ``-march=native`` depends on: the processor's model and instruction-set flags."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return f"{platform.machine()} {platform.processor()}"
    wanted = ("vendor_id", "cpu family", "model", "model name", "flags", "Features", "CPU part")
    lines: dict[str, str] = {}
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key in wanted and key not in lines:
            lines[key] = value.strip()
    return f"{platform.machine()} " + " | ".join(f"{k}={lines[k]}" for k in wanted if k in lines)


class BuildError(RuntimeError):
    """A C kernel could not be compiled or loaded."""


@functools.cache
def library(name: str) -> ctypes.CDLL | None:
    """The loaded C library of ``wakeml/native/<name>.c``, built if no cached build fits.

    Returns None where the kernels are turned off (``WAKEML_NATIVE=0``, silently) or, with one
    ``RuntimeWarning``, where the build fails; the caller then runs its torch kernels.
    """
    if not enabled():
        return None
    try:
        path = build(name)
        try:
            return ctypes.CDLL(str(path))
        except OSError:  # a damaged file in the cache: built again, once
            path.unlink(missing_ok=True)
            return ctypes.CDLL(str(build(name)))
    except (BuildError, OSError) as error:
        warnings.warn(
            f"wakeml.native: {name}.c is not available ({error}); its torch kernels run instead",
            RuntimeWarning,
            stacklevel=2,
        )
        return None


def checked_functions(
    name: str,
    signatures: Mapping[K, tuple[str, Sequence[Any]]],
    self_test: Callable[[dict[K, Callable[..., int]]], str | None],
    what: str,
) -> dict[K, Callable[..., int]] | None:
    """The C functions of ``name``'s library, each returning an ``int``, once ``self_test`` finds
    nothing wrong with them.

    Args:
        name: the library (``library(name)``).
        signatures: per key (a dtype, say), the function's symbol and its ctypes argument types.
        self_test: what the functions get wrong, in words that follow ``what``, or None.
        what: the kernel, as the warning names it ("the median's C kernel").

    Returns:
        The functions by key; None where the library is not available, or (with one
        ``RuntimeWarning``) where the self-test found something wrong.
    """
    loaded = library(name)
    if loaded is None:
        return None
    functions: dict[K, Callable[..., int]] = {}
    for key, (symbol, argtypes) in signatures.items():
        function = getattr(loaded, symbol)
        function.restype = ctypes.c_int
        function.argtypes = list(argtypes)
        functions[key] = function
    problem = self_test(functions)
    if problem:
        warnings.warn(
            f"wakeml.native: {what} {problem}; its tensor operations run instead",
            RuntimeWarning,
            stacklevel=3,
        )
        return None
    return functions


def build(name: str, directory: Path | None = None) -> Path:
    """Compile ``<name>.c`` into ``directory`` (default ``cache_dir()``) unless built already.

    Returns:
        The shared library's path.

    Raises:
        BuildError: no compiler, or it failed; the message holds its output.
    """
    source = _SOURCES / f"{name}.c"
    cc = compiler()
    if cc is None:
        raise BuildError("no C compiler found (set CC)")
    identity = processor_identity()
    native_arch = _takes_native_arch(cc) and ("flags=" in identity or "Features=" in identity)
    flags = [*FLAGS, "-march=native"] if native_arch else list(FLAGS)
    key = hashlib.sha256(
        b"\0".join(s.encode() for s in (source.read_text(), cc, _version(cc), " ".join(flags), identity))
    ).hexdigest()[:20]
    folder = _writable(directory or cache_dir())
    target = folder / f"{name}-{key}.so"
    if target.exists():
        return target
    handle, partial = tempfile.mkstemp(prefix=f".{name}-", suffix=".so", dir=folder)
    os.close(handle)
    try:
        done = _run([cc, *flags, "-o", partial, str(source)], COMPILE_TIMEOUT_S)
        if done.returncode != 0:
            raise BuildError(f"{Path(cc).name} failed: {done.stderr.strip()[:400]}")
        os.replace(partial, target)
    finally:
        if os.path.exists(partial):
            os.unlink(partial)
    return target


def _run(command: list[str], timeout_s: float) -> subprocess.CompletedProcess[str]:
    try:
        return subprocess.run(command, capture_output=True, text=True, check=False, timeout=timeout_s)
    except OSError as error:
        raise BuildError(f"{command[0]} cannot run: {error}") from error
    except subprocess.TimeoutExpired as error:
        raise BuildError(f"{Path(command[0]).name} took over {timeout_s:g} s") from error


@functools.cache
def _version(cc: str) -> str:
    return _run([cc, "--version"], 30.0).stdout


@functools.cache
def _takes_native_arch(cc: str) -> bool:
    try:
        return _run([cc, "-march=native", "-E", "-x", "c", os.devnull], 30.0).returncode == 0
    except BuildError:
        return False


def _writable(folder: Path) -> Path:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if os.access(folder, os.W_OK):
            return folder
    except OSError:
        pass
    return _private(_temporary_cache())


def _private(folder: Path) -> Path:
    """``folder`` made if missing and kept only if this user alone owns and writes it: a shared
    temporary directory lets anyone make a folder of that name first and plant a library in it."""
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        held = folder.lstat()
    except OSError as error:
        raise BuildError(f"neither the cache nor {folder} can be written ({error})") from error
    owner = os.getuid() if hasattr(os, "getuid") else held.st_uid
    if not stat.S_ISDIR(held.st_mode) or held.st_uid != owner or held.st_mode & 0o022:
        raise BuildError(f"{folder} is not a folder of this user's alone; set WAKEML_NATIVE_CACHE")
    return folder


__all__ = [
    "FLAGS",
    "BuildError",
    "build",
    "cache_dir",
    "checked_functions",
    "compiler",
    "enabled",
    "library",
    "processor_identity",
]
