"""Keep numba's on-disk cache of the compiled kernels consistent with their sources.

numba keys each cached function by its own file's timestamp, not by its callees': a kernel of
:mod:`jsbadapt.kernels` that compiled :mod:`jsbadapt.law`'s functions into itself would load the
old machine code after only ``law.py`` changed. At import the package hashes the sources of the
modules that can end up in a kernel (:func:`kernel_modules`); where the digest differs from the
one recorded beside the cache, it deletes the package's cache files first, so that every kernel
compiles afresh (about forty seconds here, once after each change). An edit to a module no kernel
reads (a plant, a campaign, the command line) keeps the cache.
"""

from __future__ import annotations

import ast
import hashlib
import os
import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
STAMP = "jsbadapt-kernels.sha256"
KERNEL_DECORATOR = re.compile(rb"^@(numba\.)?n?jit\b", re.MULTILINE)


def _cache_dirs() -> list[Path]:
    dirs = [PACKAGE / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        dirs.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    return dirs


def _is_kernel(node: ast.AST) -> bool:
    """A function compiled by numba: decorated ``@njit``, ``@njit(...)`` or ``@numba.njit(...)``."""
    if not isinstance(node, ast.FunctionDef):
        return False
    for d in node.decorator_list:
        f = d.func if isinstance(d, ast.Call) else d
        if (f.id if isinstance(f, ast.Name) else getattr(f, "attr", None)) in ("njit", "jit"):
            return True
    return False


def _package_imports(tree: ast.Module) -> dict[str, str]:
    """The names a module imports from the package at its top level: name -> module (``from . import
    model`` gives model -> model, ``from .law import OUT_E`` gives OUT_E -> law)."""
    names = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            for a in node.names:
                names[a.asname or a.name] = node.module or a.name
    return names


def _frozen_names(tree: ast.Module) -> set[str]:
    """The names a module's kernels and the values of its globals are made of: numba compiles the
    kernels' callees and freezes the globals they read. Plain functions and methods are left out
    (numba cannot call them)."""
    nodes = []
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            nodes += node.bases + [n for n in node.body if not isinstance(n, ast.FunctionDef)]
        elif _is_kernel(node) or not isinstance(node, (ast.FunctionDef, ast.ImportFrom, ast.Import)):
            nodes.append(node)
    return {n.id for node in nodes for n in ast.walk(node) if isinstance(n, ast.Name)}


def kernel_modules() -> set[str]:
    """The package's modules that numba can compile into a kernel: those that define one, and,
    transitively, the modules whose names those kernels or the globals they read use."""
    sources = {p.stem: p.read_bytes() for p in PACKAGE.glob("*.py")}
    todo = [name for name, src in sources.items() if KERNEL_DECORATOR.search(src)]
    found: set[str] = set()
    while todo:
        name = todo.pop()
        if name in found or name not in sources:
            continue
        found.add(name)
        tree = ast.parse(sources[name])
        used = _frozen_names(tree)
        todo += [m for n, m in _package_imports(tree).items() if n in used]
    return found


def sources_digest() -> str:
    h = hashlib.sha256()
    for name in sorted(kernel_modules()):
        h.update(name.encode())
        h.update((PACKAGE / f"{name}.py").read_bytes())
    return h.hexdigest()


def ensure_consistent() -> None:
    """Delete stale numba cache files (``*.nbi``, ``*.nbc``) when the sources changed."""
    digest = sources_digest()
    for d in _cache_dirs():
        stamp = d / STAMP
        try:
            if stamp.read_text() == digest:
                continue
        except OSError:
            pass
        try:
            d.mkdir(parents=True, exist_ok=True)
            for f in d.rglob("*.nb[ic]"):
                f.unlink(missing_ok=True)
            tmp = d / f"{STAMP}.{os.getpid()}"
            tmp.write_text(digest)
            os.replace(tmp, stamp)
        except OSError:          # a read-only install: numba then caches elsewhere or not at all
            pass


def compiled() -> bool | None:
    """Whether numba's cache holds any compiled kernel: none after a fresh install or an edit that
    purged it (:func:`ensure_consistent`), when the first flight compiles them all first; None
    where the package's folder is read-only and numba caches somewhere of its own."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return any(Path(os.environ["NUMBA_CACHE_DIR"]).rglob("*.nbi"))
    if not os.access(PACKAGE, os.W_OK):
        return None
    return any((PACKAGE / "__pycache__").rglob("*.nbi"))
