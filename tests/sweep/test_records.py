"""Records by name: built-in ones load lazily, importing fills no registry, user records are explicit."""

import subprocess
import sys

import numpy as np
import pytest

from wallchaos.model.params import ParameterError
from wallchaos.sweep import records as R
from wallchaos.sweep import run_grid
from wallchaos.sweep.spec import spec_from_dict


def test_importing_the_package_registers_nothing_and_loads_no_measure():
    code = ("import sys, wallchaos, wallchaos.sweep as sw, wallchaos.measures; "
            "print(sorted(sw.records._USER), sorted(sw.records._RESOLVED)); "
            "import importlib; print('wallchaos.measures.regimes' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "[] []"          # nothing registered or resolved by any import
    code = ("import sys, wallchaos.sweep as sw; print('wallchaos.measures.regimes' in sys.modules); "
            "sw.get_record('regime'); print('wallchaos.measures.regimes' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "True"]   # the sweep layer loads a record of the measures only when asked


def test_builtin_names_resolve_to_module_level_functions():
    assert list(R.RECORDS)[:5] == ["section", "final", "late_drift", "regime", "lyapunov"]
    for name, (ref, description) in R.BUILTIN_RECORDS.items():
        rec = R.RECORDS[name]
        module, fn = ref.split(":")
        assert rec.name == name and rec.description == description
        assert (rec.compute.__module__, rec.compute.__name__) == (module, fn)
        assert R.get_record(rec) is rec and name in R.RECORDS


def test_a_module_function_reference_is_a_record_in_run_grid_and_specs():
    ref = "sweep_helpers:spread_record"
    assert ref in R.RECORDS and "nowhere:nothing" not in R.RECORDS
    ds = run_grid("square", axes={"phi": [0.5, 1.0]}, steps=300, records=("section", ref))
    assert ds["y_spread"].shape == (2,) and np.isfinite(ds["y_spread"].values).all()
    by_name = run_grid("square", axes={"phi": [0.5, 1.0]}, steps=300, records=("spread",))  # sweep_helpers' name
    np.testing.assert_array_equal(ds["y_spread"].values, by_name["y_spread"].values)
    spec = spec_from_dict({"walls": ["square"], "axes": {"phi": [1.0]}, "steps": 100, "records": ["final", ref]})
    assert spec.records == ("final", ref)


@pytest.mark.parametrize("name, message", [
    ("no_such_record", "unknown record 'no_such_record'"),
    ("wallchaos.sweep.grid:no_such_function", "cannot load 'wallchaos.sweep.grid:no_such_function'"),
    ("no_such_module_here:f", "cannot load 'no_such_module_here:f'"),
    ("wallchaos.sweep.grid:DEFAULTS", "is not a function"),
    (":f", "must read 'module:function'"),
])
def test_bad_records_are_refused_with_the_name(name, message):
    with pytest.raises(ParameterError, match=message):
        R.get_record(name)
    with pytest.raises(ParameterError, match=message):
        run_grid("square", axes={"phi": [1.0]}, steps=10, records=("section", name))


def test_register_record_is_explicit_and_cannot_take_a_builtin_name(monkeypatch):
    monkeypatch.setattr(R, "_USER", {})
    with pytest.raises(ParameterError, match="record 'section' is built in"):
        R.register_record("section", lambda ctx: {})
    with pytest.raises(ParameterError, match="without ':'"):
        R.register_record("a:b", lambda ctx: {})
    with pytest.raises(ParameterError, match="compute must be a function"):
        R.register_record("mine", 3)
    rec = R.register_record("mine", R.get_record("final").compute, "the final state again")
    assert R.RECORDS["mine"] is rec and R.record_names()[-1] == "mine" and len(R.RECORDS) == len(R.BUILTIN_RECORDS) + 1
