"""The package's kernel cache and numba flags: guards that fail loudly when numba's internals change.

wallchaos._numba_cache replaces the cache object of each package kernel (a numba
internal) and the step loops switch numba's reference counting off (``_nrt=False``, an
undocumented flag). Both are checked here by their effect, so a numba release that
changes either breaks these tests rather than silently recompiling every process or
paying reference counts in the hot loops.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import numpy as np
from numba.core import caching

import wallchaos
from wallchaos import _numba_cache
from wallchaos.control import events as control_events
from wallchaos.control import kernel as control_kernel
from wallchaos.integrate import events, rk4
from wallchaos.measures import lyapunov
from wallchaos.model import sensor

SRC = Path(wallchaos.__file__).resolve().parent.parent
STEP_LOOPS = [rk4._trajectory, rk4._advance_one, rk4._advance_serial, lyapunov._benettin,
              lyapunov._next_forward_crossing, sensor.sensor_kernel, sensor._sense_many,
              events._trajectory_events, events._advance_one, events._advance_serial, events.event_step,
              lyapunov._benettin_events, lyapunov._ev_advance, control_kernel._controlled_run,
              control_events._event_run]


def _python(code: str, **env) -> str:
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(SRC), **env})
    return out.stdout.strip().splitlines()[-1]


def test_importing_wallchaos_changes_nothing_in_numba():
    got = json.loads(_python("""
        import json, numba
        from numba.core import caching
        before = (numba.config.CACHE_DIR, [c.__name__ for c in caching.CacheImpl._locator_classes])
        import wallchaos, wallchaos.measures, wallchaos.sweep
        after = (numba.config.CACHE_DIR, [c.__name__ for c in caching.CacheImpl._locator_classes])
        print(json.dumps([before, after]))
    """, NUMBA_CACHE_DIR=""))
    assert got[0] == got[1]


def test_package_kernels_live_in_the_package_cache_and_user_functions_do_not(tmp_path):
    root = str(_numba_cache.cache_root())
    assert root.endswith(_numba_cache.source_hash())
    for kernel in STEP_LOOPS + [rk4._advance_parallel, lyapunov._benettin_batch]:
        assert isinstance(kernel._cache, _numba_cache._PackageCache), kernel
        assert kernel.stats.cache_path.startswith(root), kernel
    # A user's own cached function keeps numba's usual locator.
    mod = tmp_path / "user_mod.py"
    mod.write_text("from numba import njit\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
    sys.path.insert(0, str(tmp_path))
    try:
        import user_mod
    finally:
        sys.path.remove(str(tmp_path))
    assert type(user_mod.f._cache) is caching.FunctionCache
    assert not user_mod.f.stats.cache_path.startswith(root)


def test_a_second_process_loads_every_kernel_from_the_cache():
    code = """
        import json, wallchaos as wc
        from wallchaos.integrate import rk4
        wc.simulate("square", phi=1.0, steps=5)
        wc.batch_section("square", phi=[1.0], steps=5, parallel=False)
        ks = [rk4._trajectory, rk4._advance_serial]
        print(json.dumps([[sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values())] for k in ks]))
    """
    _python(code)  # compiles what is missing, if anything
    assert json.loads(_python(code)) == [[1, 0], [1, 0]]


def test_a_changed_kernel_file_gets_a_fresh_cache(tmp_path):
    # A cached caller carries its callees: an edit to sensor.py must not run against
    # integrators cached with the old sensor, so the cache's folder changes with it.
    pkg = tmp_path / "wallchaos"
    shutil.copytree(SRC / "wallchaos", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    code = "from wallchaos import _numba_cache; print(_numba_cache.source_hash())"
    same = _python(code, PYTHONPATH=str(tmp_path))
    with open(pkg / "model" / "sensor.py", "a") as fh:
        fh.write("\n# an edit\n")
    edited = _python(code, PYTHONPATH=str(tmp_path))
    assert same == _numba_cache.source_hash() and edited != same
    with open(pkg / "plots" / "orbits.py", "a") as fh:  # no kernel there: the cache stays
        fh.write("\n# an edit\n")
    assert _python(code, PYTHONPATH=str(tmp_path)) == edited


def test_nrt_false_still_means_no_reference_counting():
    # The flag's meaning, checked in the machine code: a function that passes a tuple of
    # arrays to another kernel in a loop (what every step loop does with the wall's
    # geometry) counts references with numba's default and none with _nrt=False.
    @numba.njit
    def inner(geo, i):
        return geo[0][i] + geo[1][i]

    def loop(geo, n):
        acc = 0.0
        for i in range(n):
            acc += inner(geo, i % geo[0].shape[0])
        return acc

    geo = (np.ones(4), np.ones(4))
    counted = numba.njit(loop)
    bare = numba.njit(_nrt=False)(loop)
    assert counted(geo, 10) == bare(geo, 10) == 20.0
    ir_counted = "\n".join(counted.inspect_llvm().values())
    ir_bare = "\n".join(bare.inspect_llvm().values())
    assert "NRT_incref" in ir_counted or "NRT_decref" in ir_counted
    assert "NRT_incref" not in ir_bare and "NRT_decref" not in ir_bare


def test_step_loops_are_compiled_without_reference_counting():
    for kernel in STEP_LOOPS:
        assert kernel.targetoptions.get("_nrt") is False, kernel
