import ctypes
import os
import subprocess
import warnings
from pathlib import Path

import pytest

from wakeml import native

needs_compiler = pytest.mark.skipif(native.compiler() is None, reason="no C compiler on this machine")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WAKEML_NATIVE_CACHE", str(tmp_path / "native"))
    native.library.cache_clear()
    yield tmp_path / "native"
    native.library.cache_clear()


@needs_compiler
def test_a_build_is_kept_and_loaded_again_without_compiling(cache, monkeypatch):
    path = native.build("median")
    assert path.parent == cache and path.suffix == ".so"
    assert ctypes.CDLL(str(path)).wakeml_median_plan_f32
    compiled = []
    real_run = subprocess.run

    def counting_run(command, *args, **kwargs):
        compiled.append(command)
        return real_run(command, *args, **kwargs)

    monkeypatch.setattr(subprocess, "run", counting_run)
    assert native.build("median") == path
    assert [c for c in compiled if "-o" in c] == []
    assert [p.name for p in cache.iterdir()] == [path.name]  # no partial file left behind


@needs_compiler
def test_another_processor_gets_its_own_build(cache, monkeypatch):
    here = native.build("median")
    monkeypatch.setattr(native, "processor_identity", lambda: "another machine")
    there = native.build("median")
    assert there != here and there.exists() and here.exists()


def test_the_processor_identity_names_its_instruction_sets():
    identity = native.processor_identity()
    if os.path.exists("/proc/cpuinfo"):
        assert "flags=" in identity or "Features=" in identity
    assert identity


def test_a_failing_compiler_is_a_build_error_and_a_warning(cache, monkeypatch, tmp_path):
    broken = tmp_path / "broken-cc"
    broken.write_text("#!/bin/sh\necho 'cc: error: no space left' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setenv("CC", str(broken))
    with pytest.raises(native.BuildError, match="no space left"):
        native.build("median")
    assert not any(cache.iterdir())  # the partial file is removed
    with pytest.warns(RuntimeWarning, match=r"median\.c is not available .*torch kernels run instead"):
        assert native.library("median") is None


def test_no_compiler_at_all_is_named(cache, monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(native.shutil, "which", lambda name: None)
    with pytest.raises(native.BuildError, match="no C compiler found"):
        native.build("median")


def test_turned_off_it_builds_nothing_and_says_nothing(cache, monkeypatch):
    monkeypatch.setenv("WAKEML_NATIVE", "0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert native.library("median") is None
    assert not cache.exists()


@needs_compiler
def test_an_unwritable_cache_falls_back_to_the_temporary_directory(monkeypatch, tmp_path):
    locked = tmp_path / "locked"
    real_access = os.access
    monkeypatch.setattr(
        native.os, "access", lambda path, mode: Path(path) != locked and real_access(path, mode)
    )
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(native.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    path = native.build("median", locked)
    assert path.parent.parent == tmp_path / "tmp" and path.exists()


def test_a_user_without_a_home_directory_builds_in_the_temporary_directory(monkeypatch, tmp_path):
    monkeypatch.delenv("WAKEML_NATIVE_CACHE", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)

    def no_home():
        raise RuntimeError("Could not determine home directory.")

    monkeypatch.setattr(native.Path, "home", staticmethod(no_home))
    monkeypatch.setattr(native.tempfile, "gettempdir", lambda: str(tmp_path))
    assert native.cache_dir().parent == tmp_path


@needs_compiler
def test_a_temporary_folder_anyone_can_write_is_not_used(monkeypatch, tmp_path):
    # Another user could have made it first and planted a library under the expected name.
    shared = tmp_path / "wakeml-native-someone"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setattr(native, "_temporary_cache", lambda: shared)
    monkeypatch.setenv("CC", native.compiler())  # found before os.access answers no to everything
    monkeypatch.setattr(native.os, "access", lambda path, mode: False)  # the cache cannot be written
    with pytest.raises(native.BuildError, match="not a folder of this user's alone"):
        native.build("median", tmp_path / "unwritable")
    shared.chmod(0o700)
    assert native.build("median", tmp_path / "unwritable").parent == shared


@needs_compiler
def test_a_damaged_library_in_the_cache_is_built_again(cache):
    path = native.build("median")
    path.write_bytes(b"not a shared library")
    library = native.library("median")
    assert library is not None and library.wakeml_median_plan_f64
    assert path.read_bytes()[:4] == b"\x7fELF"


def test_a_compiler_that_hangs_is_a_build_error(cache, monkeypatch, tmp_path):
    slow = tmp_path / "slow-cc"
    slow.write_text('#!/bin/sh\ncase "$*" in *-o*) sleep 5;; esac\necho "slow cc 1.0"\n')
    slow.chmod(0o755)
    monkeypatch.setenv("CC", str(slow))
    monkeypatch.setattr(native, "COMPILE_TIMEOUT_S", 0.3)
    with pytest.raises(native.BuildError, match=r"took over 0\.3 s"):
        native.build("median")
    assert not any(cache.iterdir())
