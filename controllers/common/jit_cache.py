"""numba's on-disk cache, kept from serving machine code compiled from older sources.

numba keys a cached function by the contents of its own source file only (numba issue
#1833; the "Cache invalidation" notes of its docs). A cached function that inlines
compiled code from another module keeps the old machine code after that module changes:
an edit to `kernel.py` reaches `vmcmc.py`'s loop only once `vmcmc.py` itself changes, and a
user who pulls a fix to one module runs the old code until then, without a warning.
`drop_stale` ties a package's cache to all of its sources at once.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

STAMP = "sources.sha256"  # beside the cache files: the digest of the sources they came from


def _probe() -> None:
    """A stand-in function for numba's cache locators, which ask for one."""


def cache_folder(source: Path) -> Path | None:
    """The folder numba caches functions of `source` in, found by numba's own locators in
    their order (NUMBA_CACHE_DIR, the source's `__pycache__`, the user's cache folder), or
    None where numba would not cache them."""
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # `_CacheImpl` in older numba
    for locator in impl._locator_classes:
        found = locator.from_function(_probe, str(source))
        if found is not None:
            return Path(found.get_cache_path())
    return None


def sources_digest(package: Path) -> str:
    """SHA-256 over the package's modules, each name and contents, in name order."""
    h = hashlib.sha256()
    for p in sorted(package.glob("*.py")):
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def drop_stale(package: Path) -> int:
    """Delete the package's numba cache files if any of its modules changed since they
    were written; returns how many were deleted. Run at the package's import, before any
    of its compiled functions is first called (numba reads its cache at the first call).

    An unreadable or unwritable cache folder is left alone: numba then compiles afresh or
    does not cache, as it would have done anyway."""
    sources = sorted(package.glob("*.py"))
    folder = cache_folder(sources[0]) if sources else None
    if folder is None:
        return 0
    digest = sources_digest(package)
    stamp = folder / STAMP
    try:
        if stamp.read_text() == digest:
            return 0
    except OSError:
        pass
    modules = {p.stem for p in sources}
    dropped = 0
    for f in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
        if f.name.split(".", 1)[0] in modules:
            try:
                f.unlink()
                dropped += 1
            except OSError:  # another process dropped it first
                pass
    try:
        stamp.write_text(digest)
    except OSError:
        pass
    return dropped
