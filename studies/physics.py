"""The physics fingerprint of a results row: which engine code and which settings made it (the ``physics``
column of a study's ``runs.csv``, e.g. ``code=3fa2c1d9e0b4;settings=9c1e2a7b``).

``engine_code`` names the package that integrated a row (``reference_dem``, ``swirl_pymunk``, ...) and never
changes when that code does, and ``git_rev`` changes with every commit, physics or not. The fingerprint is
in between:

* ``code``: a hash of the source the engine's runs execute: its registry module (``studies/engines/<x>.py``),
  every first-party module that one imports, transitively (its engine package and the parts of
  ``reference_dem`` it uses: scene, placement, observables, ...; found by reading the import statements,
  also those inside functions), and ``reference_dem.observables`` (the row's numbers), plus the version of
  each third-party physics library those modules import (pymunk, Box2D, MuJoCo; the numerical stack numpy,
  numba, scipy is left out, its upgrades being round-off, not physics). Each module counts by its syntax
  tree without docstrings, so a comment, a docstring or a reformatting does not change it (nor, as empty
  fields are left out, the Python version); any change of code does, whether or not it changes the numbers
  (this cannot be decided from here).
* ``settings``: a hash of the engine config, the Scene fields changed, the start protocol and the run
  length of the row.

A study's resume compares the rows already in the table with the fingerprint of the rows it is about to add
(``studies.sweep``): where they differ it refuses in one line, unless ``--allow-mixed-physics`` is given. A
row without a fingerprint (written before the column existed) cannot be checked: it is counted in one note.
"""

from __future__ import annotations

import argparse
import ast
import functools
import hashlib
import importlib
import importlib.metadata
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["add_physics_option", "check_physics", "code_fingerprint", "fingerprint", "mixed_rows", "split"]

#: Third-party modules whose version is no part of the fingerprint (the numerical stack: round-off).
GENERIC = frozenset({"numpy", "numba", "llvmlite", "scipy", "pandas", "matplotlib", "typing_extensions"})
#: The registry package: importing it imports every engine, so it is not followed (its modules are, by name).
REGISTRY = "studies.engines"
#: Methods that only make words for labels (a row's ``contact_model``, legends), never run by a simulation: left
#: out of a module's code, so relabelling what ran (issue 31: the floor's contact named in every floor row) does
#: not move the fingerprint of rows made before it; nor does naming a setting as the default's where the default's
#: rule gives it on the row's Scene (``changed_settings_in``: MuJoCo's condim). Names no module defined before
#: they were listed here, so every earlier fingerprint is what it was.
LABEL_ONLY = frozenset({"changed_settings_in", "describe_floor_contact", "floor_words"})


def _first_party(name: str) -> bool:
    top = name.split(".")[0]
    return top == "reference_dem" or top.startswith("swirl_") or (name.startswith(REGISTRY + ".")
                                                                   and name != REGISTRY)


def _module(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def _file(name: str) -> Path | None:
    module = _module(name)
    origin = getattr(module, "__file__", None) or ""
    return Path(origin) if origin.endswith(".py") else None


def _source_of(base: str, attr: str) -> str:
    """The module ``from base import attr`` takes code from: the submodule ``base.attr``, else the first-party
    module that defines ``attr`` (a package re-exports names: ``from reference_dem import Scene`` is
    ``reference_dem.scene``, not the whole package), else ``base``."""
    module = _module(base)
    obj = getattr(module, attr, None)
    if isinstance(obj, ModuleType):
        return obj.__name__
    home = getattr(obj, "__module__", None)
    if isinstance(home, str) and _first_party(home):
        return home
    return f"{base}.{attr}" if obj is None and _module(f"{base}.{attr}") is not None else base


def _dump(node: Any) -> str:
    """A syntax tree as text, leaving out empty fields (None, []): ``ast.dump`` shows them in one Python version
    and not in another (3.12 added ``type_params``, 3.13 hides empty ones), which must not move the hash."""
    if isinstance(node, ast.AST):
        fields = ((f, getattr(node, f, None)) for f in node._fields)
        return f"{type(node).__name__}({','.join(f'{f}={_dump(v)}' for f, v in fields if v is not None and v != [])})"
    if isinstance(node, list):
        return "[" + ",".join(_dump(x) for x in node) + "]"
    return repr(node)


def _code(tree: ast.AST) -> str:
    """What a module's code says: its syntax tree without docstrings (comments and layout are not in it) and
    without the label-only methods of its classes (:data:`LABEL_ONLY`)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            node.body = [b for b in node.body if not (isinstance(b, ast.FunctionDef) and b.name in LABEL_ONLY)] \
                or [ast.Pass()]
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return _dump(tree)


def _imports(tree: ast.AST, module: str, is_package: bool) -> tuple[set[str], set[str]]:
    """The first-party modules (by name) and third-party top-level names that ``tree`` imports."""
    ours, theirs = set(), set()
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parent = ".".join(parts[: len(parts) - node.level + 1])
                base = f"{parent}.{base}" if base else parent
            # ``from X import a``: the submodule X.a where there is one, else X itself.
            names = [_source_of(base, a.name) for a in node.names] if _first_party(base) or base == REGISTRY \
                else [base]
        else:
            continue
        for name in names:
            if _first_party(name):
                ours.add(name)
            elif name and name.split(".")[0] not in sys.stdlib_module_names and not name.startswith("studies"):
                theirs.add(name.split(".")[0])
    return ours, theirs


def _version(top: str) -> str:
    try:
        return f"{top} {importlib.metadata.version(top)}"
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return f"{top} {getattr(_module(top), '__version__', '(no version)')}"


@functools.cache
def _parsed(name: str) -> tuple[str, frozenset[str], frozenset[str]] | None:
    """Module ``name``'s code (``_code``) and its imports (first-party module names, third-party top-level
    names), or None where it has no Python source."""
    path = _file(name)
    if path is None:
        return None
    tree = ast.parse(path.read_text(), filename=str(path))
    ours, theirs = _imports(tree, name, path.name == "__init__.py")
    return _code(tree), frozenset(ours), frozenset(theirs)


def source_fingerprint(roots: list[str]) -> str:
    """12 hex digits over the modules ``roots`` (names) and every first-party module they import, transitively
    (docstrings and comments excluded), and the versions of the third-party physics libraries they import."""
    todo, seen, libraries = list(roots), {}, set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        got = _parsed(name)
        seen[name] = got[0] if got else ""
        if got:
            todo += sorted(got[1] - set(seen))
            libraries |= got[2] - GENERIC
    digest = hashlib.sha256()
    for name in sorted(seen):
        digest.update(f"{name}\0{seen[name]}\0".encode())
    for lib in sorted(libraries):
        digest.update(f"lib {_version(lib)}\0".encode())
    return digest.hexdigest()[:12]


@functools.cache
def code_fingerprint(engine: str) -> str:
    """The ``code`` part of the fingerprint of registry entry ``engine`` (module docstring)."""
    from reference_dem import observables

    from . import engines

    entry = engines.get(engine)
    # The package finds its observable modules without an import statement to follow: name each one.
    units = sorted({unit.__module__ for unit in observables.units()})
    return source_fingerprint([type(entry).__module__, "reference_dem.observables", *units])


def fingerprint(engine: str, config: Mapping[str, Any], scene: Mapping[str, Any], start: str, periods: float,
                settle: float) -> str:
    """The ``physics`` cell of a row of ``engine`` run with ``config`` (its ``to_dict()``), the changed Scene
    fields ``scene``, start protocol ``start`` and ``settle`` + ``periods`` drive periods."""
    made = json.dumps({"config": dict(config), "scene": dict(scene), "start": start, "periods": float(periods),
                       "settle": float(settle)}, sort_keys=True, default=str)
    return f"code={code_fingerprint(engine)};settings={hashlib.sha256(made.encode()).hexdigest()[:8]}"


def split(value: str) -> dict[str, str]:
    """``{"code": ..., "settings": ...}`` of a ``physics`` cell (empty for a row without one)."""
    return dict(part.split("=", 1) for part in value.split(";") if "=" in part)


#: (a cell's key tags as written in the table, engine) -> the fingerprint of the rows about to be written there.
Expected = Mapping[tuple[tuple[str, ...], str], str]


def mixed_rows(rows: Sequence[Mapping[str, str]], lines: Sequence[int], expected: Expected,
               key_tags: Sequence[str]) -> tuple[list[str], int]:
    """The rows (with their file ``lines``) whose fingerprint differs from the one about to be written:
    ``expected`` maps (the cell's key tags as written, engine) to the new rows' fingerprint. A row of an engine
    run now must have its engine code (in any cell: the cells are compared with each other) and, in a cell
    run now, its settings; one description each. And the count of such rows without a fingerprint."""
    code_now = {name: split(fp).get("code") for (_, name), fp in expected.items()}
    bad, unknown = [], 0
    for line, row in zip(lines, rows, strict=True):
        name = row.get("engine", "")
        if name not in code_now:
            continue
        made = split(row.get("physics", ""))
        if not made:
            unknown += 1
            continue
        want = split(expected.get((tuple(row.get(k, "") for k in key_tags), name), ""))
        where = f"line {line} ({name}, N {row.get('n')}, seed {row.get('seed')}, git_rev {row.get('git_rev')})"
        if made.get("code") != code_now[name]:
            bad.append(f"{where}: engine code {made.get('code')}, now {code_now[name]}")
        elif want and made.get("settings") != want.get("settings"):
            bad.append(f"{where}: settings {made.get('settings')}, now {want.get('settings')}")
    return bad, unknown


def check_physics(table: Any, expected: Expected, key_tags: Sequence[str], allow: bool) -> dict[str, str]:
    """Refuse (``studies.table.TableError``, one line) adding rows of the fingerprints ``expected`` (as in
    :func:`mixed_rows`) to the rows of ``table`` (a ``ResultTable``) made by other physics, unless ``allow``;
    returns the new rows' code fingerprint per engine (for provenance.json)."""
    from .table import TableError

    mixed, unknown = mixed_rows(table.rows, table.lines, expected, key_tags)
    if mixed and not allow:
        raise TableError(f"{table.path}: resuming would mix physics: {len(mixed)} row(s) were made by other "
                         f"engine code or settings than the rows to be added (first: {mixed[0]}); rerun into "
                         "another --out folder, or pass --allow-mixed-physics to add rows made by today's code")
    if mixed:
        print(f"warning: {table.path}: --allow-mixed-physics: adding rows to {len(mixed)} row(s) made by other "
              f"physics (first: {mixed[0]})", file=sys.stderr)
    if unknown:
        print(f"note: {table.path}: {unknown} row(s) of the engines run now predate physics fingerprints, so the "
              "engine code that made them cannot be checked (their git_rev column names its commit)",
              file=sys.stderr)
    return {name: split(fp).get("code", "") for (_, name), fp in expected.items()}


def add_physics_option(p: argparse.ArgumentParser) -> None:
    """``--allow-mixed-physics``: resume a folder whose rows were made by other engine code or settings."""
    p.add_argument("--allow-mixed-physics", action="store_true",
                   help="resume even where the rows already in the table were made by other engine code or "
                   "settings than today's (their physics column; refused otherwise, since one curve would mix "
                   "two physics); the provenance entry records it")
