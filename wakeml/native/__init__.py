"""Small C kernels, built on first use with the machine's C compiler and cached on disk.

Some per-pixel work is quicker as one loop in C than as tensor operations, compiled or
not: the median filter's comparator network (``wakeml.physics.median``) keeps its live
planes in the core's cache only when it runs row block by row block, which neither eager
torch nor inductor does (docs/simulator.md, "Speed"). Such a kernel is a C file in this
package, with no dependency but the C library.

``library(name)`` compiles ``name.c`` once per machine into a shared library and loads it
with ``ctypes``. The build is keyed by the source, the compiler and its version, the flags
and the processor (the code is built for the processor it runs on, ``-march=native``), so
a cache shared by several machines never loads code built for another one. It is written
to a temporary name and renamed into place, so processes that build at once (DataLoader
workers) never load a half-written file. A kernel holds no lock and starts no thread, so a
forked process may call it.

Where no compiler works, or ``WAKEML_NATIVE=0``, ``library`` returns None with one warning
and the callers run their torch kernels, which give the same values.

Environment:
    WAKEML_NATIVE: ``0`` turns the C kernels off.
    WAKEML_NATIVE_CACHE: the folder of built libraries; by default
        ``$XDG_CACHE_HOME/wakeml/native`` (``~/.cache/wakeml/native``), or the temporary
        directory where that cannot be written.
    CC: the C compiler; by default the first of ``cc``, ``gcc`` and ``clang`` found.
"""

import ctypes
import functools
import getpass
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

FLAGS = ("-O3", "-std=c11", "-shared", "-fPIC")
"""Flags of every build; ``-march=native`` is added where the compiler takes it."""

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

    Returns None, with one ``RuntimeWarning``, where the kernels are turned off or the
    build fails; the caller then runs its torch kernels.
    """
    if not enabled():
        return None
    try:
        return ctypes.CDLL(str(build(name)))
    except (BuildError, OSError) as error:
        warnings.warn(
            f"wakeml.native: {name}.c is not available ({error}); its torch kernels run instead",
            RuntimeWarning,
            stacklevel=2,
        )
        return None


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
    flags = [*FLAGS, "-march=native"] if _takes_native_arch(cc) else list(FLAGS)
    key = hashlib.sha256(
        b"\0".join(
            s.encode() for s in (source.read_text(), cc, _version(cc), " ".join(flags), processor_identity())
        )
    ).hexdigest()[:20]
    folder = _writable(directory or cache_dir())
    target = folder / f"{name}-{key}.so"
    if target.exists():
        return target
    handle, partial = tempfile.mkstemp(prefix=f".{name}-", suffix=".so", dir=folder)
    os.close(handle)
    try:
        done = subprocess.run(
            [cc, *flags, "-o", partial, str(source)], capture_output=True, text=True, check=False
        )
        if done.returncode != 0:
            raise BuildError(f"{Path(cc).name} failed: {done.stderr.strip()[:400]}")
        os.replace(partial, target)
    finally:
        if os.path.exists(partial):
            os.unlink(partial)
    return target


@functools.cache
def _version(cc: str) -> str:
    try:
        return subprocess.run([cc, "--version"], capture_output=True, text=True, check=False).stdout
    except OSError as error:
        raise BuildError(f"{cc} cannot run: {error}") from error


@functools.cache
def _takes_native_arch(cc: str) -> bool:
    try:
        done = subprocess.run(
            [cc, "-march=native", "-E", "-x", "c", os.devnull], capture_output=True, check=False
        )
    except OSError:
        return False
    return done.returncode == 0


def _writable(folder: Path) -> Path:
    for candidate in (folder, _temporary_cache()):
        try:
            candidate.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(candidate, os.W_OK):
            return candidate
    raise BuildError(f"neither {folder} nor the temporary directory can be written")


__all__ = [
    "FLAGS",
    "BuildError",
    "build",
    "cache_dir",
    "compiler",
    "enabled",
    "library",
    "processor_identity",
]
