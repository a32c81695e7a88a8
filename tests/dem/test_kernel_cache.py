"""The compiled soft engine's kernel caches can be trusted (issue 29, "every file a study writes can be trusted"):
a generated kernel module's file name -- what numba's disk cache is found by -- covers everything its machine
code depends on (njit options, NUMBA_* settings, toolchain, CPU, the globals a law reads); "is it cached" asks
where numba looks; a torn or garbled cache file is rebuilt, never used or crashed on; a failed write names its file
and leaves nothing.
Most read file names only; the few that compile use a one-line function (about a second)."""

from __future__ import annotations

import importlib.metadata
import os
import platform
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

pytest.importorskip("numba")

from reference_dem.dem import DemConfig  # noqa: E402
from reference_dem.dem.compiled import build, floor_build  # noqa: E402
from reference_dem.dem.laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TAG = f"py{sys.version_info.major}{sys.version_info.minor}"


def _laws(tangential: str = "spring") -> tuple:
    config = DemConfig(tangential=tangential)
    return NORMAL_LAWS[NORMAL_LAW](config), TANGENTIAL_LAWS[config.tangential](config)


def _stems() -> tuple[str, str]:
    """The file stems of the planar kernels of the spring law and of one floor law set."""
    normal, tangential = _laws()
    floor_key = floor_build.law_set(normal, tangential, DemConfig(tangential="spring", floor=True), True)
    return build._module_text(normal, tangential)[1], floor_build._module_text(*floor_key)[1]


@pytest.fixture
def clean_env(monkeypatch, tmp_path):
    """No NUMBA_* variable and no numba configuration file (a working folder without one)."""
    for name in list(os.environ):
        if name.startswith("NUMBA_"):
            monkeypatch.delenv(name)
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("setting", ["NUMBA_BOUNDSCHECK=1", "NUMBA_OPT=0", "NUMBA_CPU_NAME=generic",
                                     "NUMBA_DEBUGINFO=1", "file:boundscheck: 1"])
def test_the_kernel_file_name_covers_the_numba_settings(setting, clean_env, monkeypatch):
    """A kernel compiled under NUMBA_BOUNDSCHECK (or NUMBA_OPT, ...; or numba's .numba_config.yaml) is another
    file than the default's: numba's cache does not key on them, so one was loaded for the other (the same file
    name under every setting before). Where the cache lies (NUMBA_CACHE_DIR) or thread counts do not matter."""
    base = _stems()
    if setting.startswith("file:"):
        (clean_env / ".numba_config.yaml").write_text(setting[len("file:"):] + "\n")
    else:
        monkeypatch.setenv(*setting.split("=", 1))
    changed = _stems()
    assert changed[0] != base[0] and changed[1] != base[1]
    (clean_env / ".numba_config.yaml").unlink(missing_ok=True)
    for name in ("NUMBA_BOUNDSCHECK", "NUMBA_OPT", "NUMBA_CPU_NAME", "NUMBA_DEBUGINFO"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(clean_env / "numba"))
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")
    assert _stems() == base


@pytest.mark.parametrize("what", ["llvmlite", "numpy", "cpu"])
def test_the_kernel_file_name_covers_the_compiler_numpy_and_the_cpu(what, clean_env, monkeypatch):
    """Another llvmlite, NumPy or CPU model compiles to other machine code: another file (only numba's version
    was in the name before; numba's own cache checks the CPU but "is it cached" could not see it)."""
    base = _stems()
    if what == "cpu":
        monkeypatch.setattr(platform, "machine", lambda: "another-machine")
    else:
        real = importlib.metadata.version
        monkeypatch.setattr(importlib.metadata, "version", lambda dist: "0.0.1" if dist == what else real(dist))
    changed = _stems()
    assert changed[0] != base[0] and changed[1] != base[1]


@pytest.mark.parametrize("module", [build, floor_build], ids=["planar", "floor"])
def test_the_kernel_file_name_covers_the_njit_options(module, clean_env, monkeypatch):
    """Every numba.njit option the builder passes is part of the file name (numba's cache keys a function by its
    bytecode and the CPU, not by fastmath, boundscheck, error_model, ...): the builder's options are one table,
    JIT, each entry of which moves the name, and the options it passes numba are that table's (spied). The options
    were literals in the builder, outside the name, before (no JIT table)."""
    base = _stems()
    for role in module.JIT:
        monkeypatch.setitem(module.JIT, role, {**module.JIT[role], "fastmath": True})
        assert _stems() != base, role
        monkeypatch.setitem(module.JIT, role, {k: v for k, v in module.JIT[role].items() if k != "fastmath"})
    assert _stems() == base
    import numba

    real, seen = numba.njit, []

    def spy(*args, **options):
        # None is numba's own default: kernels.scalar_law re-jits a law with its dispatcher's targetoptions,
        # where numba fills in boundscheck=None.
        seen.append({k: v for k, v in options.items() if k != "cache" and v is not None})
        return real(*args, **options)

    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(clean_env / "kernels"))
    monkeypatch.setattr(numba, "njit", spy)
    monkeypatch.setattr(module, "_BUILT", {})
    normal, tangential = _laws()
    if module is build:
        build.kernels_for(normal, tangential)  # writes and loads the module; nothing compiles before a call
    else:
        floor_build.floor_kernels(*floor_build.law_set(normal, tangential, DemConfig(tangential="spring", floor=True),
                                                       True))
    assert seen and all(options in module.JIT.values() for options in seen), seen


SCALE = 2.0


def _scaled(xi, vn, y, c_n):  # noqa: ANN001, ANN202 - a toy normal law reading a module global
    return SCALE * y * xi - c_n * vn


def _closure(factor: float):  # noqa: ANN202
    def scaled(xi, vn, y, c_n):  # noqa: ANN001, ANN202
        return factor * y * xi - c_n * vn
    return scaled


def _toy(fn) -> SimpleNamespace:  # noqa: ANN001
    return SimpleNamespace(name="toy", pointwise=fn, params=("y", "c_n"), stateful=False)


def test_the_kernel_file_name_covers_the_globals_a_law_reads(monkeypatch):
    """numba freezes the globals a law reads (and its closure cells) as constants: a law whose constant changed
    is another kernel (its source text alone was in the name before: the old constant's kernel was loaded). A
    global with no stable text makes the kernel uncached (compiled per process), never wrongly shared."""
    tangential = _laws("viscous")[1]
    text, stem, cacheable = build._module_text(_toy(_scaled), tangential)
    assert cacheable
    monkeypatch.setattr(sys.modules[__name__], "SCALE", 3.0)
    assert build._module_text(_toy(_scaled), tangential)[1] != stem
    assert build._module_text(_toy(_closure(2.0)), tangential)[1] != build._module_text(_toy(_closure(3.0)),
                                                                                        tangential)[1]
    monkeypatch.setattr(sys.modules[__name__], "SCALE", object())
    assert build._module_text(_toy(_scaled), tangential)[2] is False


def _fake_index(folder: Path, stem: str, names) -> None:  # noqa: ANN001
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        (folder / f"{stem}.{name}-100.{TAG}.nbi").write_bytes(b"")


def test_is_cached_looks_where_numba_caches(tmp_path, monkeypatch):
    """The planar "is it cached" (the first-use note, the cost logic) follows NUMBA_CACHE_DIR as numba does (it
    looked beside the module only: "cached" when numba would compile, and the reverse) and wants every kernel a
    run calls (a trial accel, then run_verlet)."""
    monkeypatch.setattr(build, "_BUILT", {})
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path / "kernels"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    normal, tangential = _laws("viscous")
    stem = build._module_text(normal, tangential)[1]
    path = build.cache_dir() / f"{stem}.py"
    _fake_index(path.parent / "__pycache__", stem, build.KERNELS)  # beside: numba does not look there now
    assert build.is_cached(normal, tangential) is False
    _fake_index(floor_build.index_folder(path), stem, ["run_verlet"])
    assert build.is_cached(normal, tangential) is False  # accel would compile
    _fake_index(floor_build.index_folder(path), stem, ["accel"])
    assert build.is_cached(normal, tangential) is True
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    assert build.is_cached(normal, tangential) is True  # beside, where numba looks without it


def test_a_garbled_kernel_module_is_rewritten(tmp_path, monkeypatch):
    """A generated module file that is not the text it should hold (torn, garbled, not even UTF-8) is replaced
    whole and the kernels load (a non-UTF-8 file raised UnicodeDecodeError at every run before)."""
    monkeypatch.setattr(build, "_BUILT", {})
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path))
    normal, tangential = _laws("viscous")
    text, stem, _ = build._module_text(normal, tangential)
    path = tmp_path / f"{stem}.py"
    path.write_bytes(text.encode()[:1000] + b"\xff\xfe torn")
    mod = build.kernels_for(normal, tangential)
    assert path.read_text() == text and callable(mod.run_verlet)
    assert not list(tmp_path.glob("*.tmp"))


TINY = "@_JIT\ndef double(x):\n    return 2.0 * x\n"


def _tiny(number: int):  # noqa: ANN202
    """A fresh module (new dispatcher, numba's disk cache shared) of one cached function, from build.load_generated."""
    import numba

    return build.load_generated(TINY, f"swirl_tiny_{number}", "tiny_kernel", {"_JIT": numba.njit(cache=True)})


@pytest.mark.parametrize("torn", ["index", "data"])
def test_a_torn_numba_cache_file_is_rebuilt(torn, tmp_path, monkeypatch):
    """A torn numba index (.nbi) or data (.nbc) file of a generated module -- a copy cut short, a disk fault --
    is removed and the function compiled afresh; numba raised UnpicklingError at this and every later run before."""
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    first = _tiny(1).double
    assert first(3.0) == 6.0 and sum(first.stats.cache_misses.values()) == 1
    (file,) = (tmp_path / "__pycache__").glob(f"tiny_kernel.double-*.{TAG}.{'nbi' if torn == 'index' else '*.nbc'}")
    file.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    second = _tiny(2).double
    assert second(3.0) == 6.0 and sum(second.stats.cache_misses.values()) == 1  # compiled again
    third = _tiny(3).double
    assert third(3.0) == 6.0 and sum(third.stats.cache_hits.values()) == 1  # and cached whole again


TWO = r"""
import json, numba
from reference_dem.dem.compiled import build
text = "@_JIT\ndef g(x):\n    return 3.0 * x\n\n\n@_JIT\ndef six(x):\n    return 2.0 * g(x)\n"
six = build.load_generated(text, "swirl_tiny_two", "tiny_two", {"_JIT": numba.njit(cache=True)}).six
print(json.dumps([six(1.0), sum(six.stats.cache_hits.values()), sum(six.stats.cache_misses.values())]))
"""


def test_a_whole_numba_cache_is_loaded_by_a_new_process(tmp_path):
    """The torn-file check keeps whole files: a second process loads the function (which calls another of its
    module) from the cache, compiling nothing (a check that unpickled numba's records before the module existed
    took every cache of such a kernel for torn)."""
    import json

    env = dict(os.environ, SWIRL_KERNEL_CACHE=str(tmp_path),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("NUMBA_CACHE_DIR", None)
    runs = []
    for _ in range(2):
        out = subprocess.run([sys.executable, "-c", TWO], cwd=ROOT, env=env, capture_output=True, text=True,
                             timeout=120)
        assert out.returncode == 0, out.stderr[-2000:]
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    assert runs == [[6.0, 0, 1], [6.0, 1, 0]]


SHARED = r"""
import numpy as np
from reference_dem.dem import DemConfig
from reference_dem.dem.compiled import build, kernels
from reference_dem.dem.laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS
config = DemConfig()
build.kernels_for(NORMAL_LAWS[NORMAL_LAW](config), TANGENTIAL_LAWS[config.tangential](config))  # as a run does
print(kernels.dish_at(0.0, np.ones((1, 4)), np.ones(1), 0)[0], sum(kernels.dish_at.stats.cache_misses.values()))
"""


def test_a_torn_cache_file_of_the_shared_kernels_is_rebuilt(tmp_path):
    """The shared kernels (kernels.py, pairs.py) are cached by numba beside them or under $NUMBA_CACHE_DIR; a torn
    index of one is removed when a run loads its kernels, and the function compiles again (UnpicklingError at
    every run before)."""
    env = dict(os.environ, SWIRL_KERNEL_CACHE=str(tmp_path / "kernels"), NUMBA_CACHE_DIR=str(tmp_path / "numba"),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env = {k: v for k, v in env.items() if k in ("NUMBA_CACHE_DIR",) or not k.startswith("NUMBA_")}
    runs = []
    for attempt in range(2):
        out = subprocess.run([sys.executable, "-c", SHARED], cwd=ROOT, env=env, capture_output=True, text=True,
                             timeout=120)
        assert out.returncode == 0, out.stderr[-2000:]
        runs.append(out.stdout.split())
        if attempt == 0:
            (index,) = (tmp_path / "numba").glob(f"*/kernels.dish_at-*.{TAG}.nbi")
            index.write_bytes(index.read_bytes()[:40])
    assert runs == [["1.0", "1"], ["1.0", "1"]]


WRITE_FAILS = r"""
import resource, signal, sys
from pathlib import Path
from reference_dem.dem.compiled import build
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG (as a full disk fails)
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
try:
    build.load_generated("x = 1\n" + "#" * 20000 + "\n", "swirl_big", "big_kernel", {})
except OSError as exc:
    print("ERROR", exc)
print("FILES", sorted(p.name for p in Path(sys.argv[1]).iterdir()))
"""


def test_a_kernel_module_that_cannot_be_written_names_its_file_and_leaves_nothing(tmp_path):
    """A write that fails (a full disk; here a file-size limit) says which file and leaves no temporary file
    behind (a bare "[Errno 27] File too large" and a 4 KiB .tmp before)."""
    env = dict(os.environ, SWIRL_KERNEL_CACHE=str(tmp_path),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", WRITE_FAILS, str(tmp_path)], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    assert f"ERROR [Errno 27] cannot write the compiled kernel module {tmp_path / 'big_kernel.py'}" in out.stdout
    assert "FILES []" in out.stdout, out.stdout


def test_the_shared_kernels_skip_the_disk_cache_under_a_code_changing_numba_setting(tmp_path):
    """The shared kernels (pairs.py, kernels.py) are ordinary modules numba caches by file, blind to NUMBA_*
    settings: under NUMBA_BOUNDSCHECK they compile in the process, neither loaded from nor written to the cache
    (loaded unchecked before); without it they are cached as before."""
    probe = "from reference_dem.dem.compiled import pairs; print(type(pairs.build_pairs._cache).__name__)"
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")
    kinds = {}
    for name, extra in (("default", {}), ("boundscheck", {"NUMBA_BOUNDSCHECK": "1"})):
        out = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env={**env, **extra}, capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0, out.stderr[-2000:]
        kinds[name] = out.stdout.strip()
    assert kinds == {"default": "FunctionCache", "boundscheck": "NullCache"}
