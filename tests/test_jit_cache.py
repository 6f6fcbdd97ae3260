"""numba's cache follows a change in a module that a cached function inlines from."""

import os
import subprocess
import sys
from pathlib import Path

from controllers.common.jit_cache import STAMP, cache_folder, drop_stale

ROOT = Path(__file__).resolve().parents[1]

# A package like controllers/mcmc: `outer` (its own file) inlines `inner` from another one.
INIT = """from pathlib import Path
from controllers.common.jit_cache import drop_stale
drop_stale(Path(__file__).parent)
"""
OUTER = """import numba as nb
from pkg.inner import inner

@nb.njit(cache=True)
def outer(x):
    return inner(x) + 1.0
"""
INNER = """import numba as nb

@nb.njit(cache=True, inline="always")
def inner(x):
    return {} * x
"""


def _outer_of_two(tmp: Path) -> float:
    env = {**os.environ, "PYTHONPATH": f"{tmp}{os.pathsep}{ROOT}"}
    env.pop("NUMBA_CACHE_DIR", None)  # the package's own __pycache__, as in a clone
    out = subprocess.run(
        [sys.executable, "-c", "from pkg.outer import outer; print(outer(2.0))"],
        env=env, capture_output=True, text=True, check=True, cwd=tmp,
    )  # fmt: skip
    return float(out.stdout)


def test_a_change_to_an_inlined_module_reaches_the_cached_caller(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(INIT)
    (pkg / "outer.py").write_text(OUTER)
    (pkg / "inner.py").write_text(INNER.format("3.0"))
    assert _outer_of_two(tmp_path) == 7.0
    cached = sorted(p.name for p in (pkg / "__pycache__").glob("outer.*.nb?"))
    assert cached, "outer was not cached: the test would not test the guard"
    (pkg / "inner.py").write_text(INNER.format("5.0"))  # outer.py unchanged
    assert _outer_of_two(tmp_path) == 11.0  # numba alone serves the cached 7.0
    assert _outer_of_two(tmp_path) == 11.0  # and the new code is cached in its turn


def test_the_cache_is_dropped_only_when_a_source_changed(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    folder = cache_folder(tmp_path / "a.py")
    old = [folder / "a.f-3.py311.nbi", folder / "a.f-3.py311.1.nbc"]
    other = folder / "elsewhere.g-1.py311.nbi"  # not a module of this package
    for f in [*old, other]:
        f.write_bytes(b"")
    assert drop_stale(tmp_path) == 2
    assert not any(f.exists() for f in old) and other.exists()
    assert (folder / STAMP).exists()
    old[0].write_bytes(b"")
    assert drop_stale(tmp_path) == 0 and old[0].exists()  # sources as they were
    (tmp_path / "b.py").write_text("y = 2\n")  # a new module changes the package too
    assert drop_stale(tmp_path) == 1 and not old[0].exists()
