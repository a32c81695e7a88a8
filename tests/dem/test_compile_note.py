"""The numba kernels' first compile is said before it happens (issue 29: 25 s of silence on a first study)."""

from __future__ import annotations

import sys

import pytest

pytest.importorskip("numba")

from reference_dem.dem import DemConfig  # noqa: E402
from reference_dem.dem.compiled import compile_note  # noqa: E402
from reference_dem.dem.compiled.build import _module_text  # noqa: E402
from reference_dem.dem.laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS  # noqa: E402


class Work(Exception):
    """Raised where the simulation would start."""


def _fake_cache(folder, config: DemConfig) -> None:
    """numba's index files of the law pair's kernels a run calls, where a compile leaves them."""
    from reference_dem.dem.compiled import build, kernel_cache

    _, stem, _ = _module_text(NORMAL_LAWS[NORMAL_LAW](config), TANGENTIAL_LAWS[config.tangential](config))
    index = kernel_cache.index_folder(folder / f"{stem}.py")
    index.mkdir(parents=True, exist_ok=True)
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    for name in build.KERNELS:
        (index / f"{stem}.{name}-195.{tag}.nbi").write_bytes(b"")


@pytest.mark.parametrize("tangential", ["viscous", "spring"])
def test_note_until_the_kernels_are_cached(tangential, tmp_path, monkeypatch):
    from reference_dem.dem.compiled import build

    monkeypatch.setattr(build, "_BUILT", {})  # as in a new process: nothing compiled in this one yet
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path))
    config = DemConfig(tangential=tangential, backend="numba")
    note = compile_note(config)
    assert note and "not compiled" in note and "about 25 s" in note and str(tmp_path) in note
    assert compile_note(DemConfig(tangential=tangential, backend="numpy")) is None  # nothing compiles there
    _fake_cache(tmp_path, config)
    assert compile_note(config) is None


def test_swirl_run_says_it_before_any_work(tmp_path, monkeypatch, capsys):
    import reference_dem.dem
    from reference_dem.dem.compiled import build
    from studies import cli, engines

    monkeypatch.setattr(build, "_BUILT", {})
    def work(*args, **kwargs):
        raise Work

    monkeypatch.setattr(reference_dem.dem, "simulate", work)
    monkeypatch.setattr(engines, "_SAID", set())
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path))
    with pytest.raises(Work):
        cli.main(["run", "--n", "3", "--periods", "2", "--settle", "0", "--set", "backend=numba"])
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("note: the soft-disk kernels (viscous tangential law) are not compiled"), err
    _fake_cache(tmp_path, DemConfig())
    monkeypatch.setattr(engines, "_SAID", set())
    with pytest.raises(Work):
        cli.main(["run", "--n", "3", "--periods", "2", "--settle", "0", "--set", "backend=numba"])
    assert "not compiled" not in capsys.readouterr().err


def _fake_floor_cache(config: DemConfig, friction: bool = True) -> None:
    """numba's index files of the floor kernels of ``config``'s law set, where a compile leaves them."""
    from reference_dem.dem.compiled import floor_build

    key = floor_build.law_set(NORMAL_LAWS[NORMAL_LAW](config), TANGENTIAL_LAWS[config.tangential](config), config,
                              friction)
    _, stem, _ = floor_build._module_text(*key)
    folder = floor_build.index_folder(floor_build.cache_dir() / f"{stem}.py")
    folder.mkdir(parents=True, exist_ok=True)
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    for name in floor_build.KERNELS:
        (folder / f"{stem}.{name}-100.{tag}.nbi").write_bytes(b"")


@pytest.mark.parametrize("numba_dir", [False, True], ids=["beside", "NUMBA_CACHE_DIR"])
@pytest.mark.parametrize("law", [{"tangential": "viscous"}, {"tangential": "spring", "floor_rolling": "sds"}],
                         ids=["viscous", "spring-sds"])
def test_floor_note_until_the_floor_kernels_are_cached(law, numba_dir, tmp_path, monkeypatch):
    """The floor's kernels are cached on disk per law set (compiled.floor_build): the note says they compile (and
    about how long) until numba's index files of that law set exist -- beside the generated module, or under
    $NUMBA_CACHE_DIR when set -- and another law set's files do not silence it."""
    from reference_dem.dem.compiled import FLOOR_COMPILE_S, floor_build

    monkeypatch.setattr(floor_build, "_BUILT", {})  # as in a new process
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path / "kernels"))
    if numba_dir:
        monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    else:
        monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    config = DemConfig(floor=True, mu_floor=0.3, mu_roll=0.01 if "floor_rolling" in law else 0.0, backend="numba",
                       **law)
    note = compile_note(config)
    assert note and "floor kernels" in note and "not compiled" in note and f"about {FLOOR_COMPILE_S} s" in note
    assert str(tmp_path / "kernels") in note and ("sds" in note) == ("floor_rolling" in law)
    _fake_floor_cache(config, friction=False)  # the frictionless law set: another one
    assert compile_note(config) == note
    _fake_floor_cache(config)
    assert compile_note(config) is None
