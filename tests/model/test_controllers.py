"""The controller protocol: declaration, slots, parameters, loading and the errors users see."""

import json
import os
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from numba import njit

from wallchaos.model.controllers import P_CTL, S_MEM, Controller, call_law, controller, load_controller
from wallchaos.model.params import ParameterError
from wallchaos.model.rows import N_PARAM, N_STATE, P_ALPHA, P_SET

LINEAR_SRC = '''
from wallchaos.model.controllers import controller, P_CTL
from wallchaos.model.rows import P_ALPHA, P_SET
GAIN = P_CTL

@controller(params={"gain": 1.0}, memory=["z"], discrete=["n"], discrete_init=[3.0])
def scaled(t, s, r, p, ds):
    """ω = gain α (s − r)."""
    ds[4] = -s[3]
    return p[GAIN] * p[P_ALPHA] * (r[0] - p[P_SET])
'''


@njit
def _call(f, t, s, r, p, ds):
    return call_law(f, t, s, r, p, ds)


@pytest.fixture
def user_file(tmp_path):
    path = tmp_path / "mine.py"
    path.write_text(LINEAR_SRC)
    return path


def test_loaded_controller_declares_its_slots_and_runs(user_file):
    c = load_controller(f"{user_file}:scaled")
    assert isinstance(c, Controller) and c.name == "scaled" and c.formula == "ω = gain α (s − r)."
    assert c.state_width == N_STATE + 2 and c.param_width == N_PARAM + 1
    assert c.state_slot("z") == S_MEM and c.state_slot("n") == S_MEM + 1 and c.param_slot("gain") == P_CTL
    assert list(c.memory_row()) == [0.0, 3.0]
    p = np.zeros(c.param_width)
    p[P_ALPHA], p[P_SET], p[P_CTL] = 0.5, 1.0, 2.0
    s = np.array([0.0, 0.0, 0.0, 7.0, 3.0])
    ds = np.zeros(5)
    assert _call(c.law, 0.0, s, np.array([1.5]), p, ds) == 2.0 * 0.5 * 0.5
    assert ds[4] == -7.0


def test_controller_pickles_as_its_source(user_file):
    c = load_controller(f"{user_file}:scaled")
    assert pickle.loads(pickle.dumps(c)) == c


def test_param_values_refuse_undeclared_and_non_finite(user_file):
    c = load_controller(f"{user_file}:scaled")
    assert float(c.param_values({"gain": 1.5})["gain"]) == 1.5
    with pytest.raises(ParameterError, match="no parameter 'kp'.*declares gain"):
        c.param_values({"kp": 1.0})
    with pytest.raises(ParameterError, match="gain"):
        c.param_values({"gain": float("nan")})


@pytest.mark.parametrize("spec, message", [
    ("{d}/missing.py:f", "does not exist"),
    ("{d}/mine.py:nothing", "has no 'nothing'"),
    ("{d}/mine.py:GAIN", "not a controller"),
    ("no_colon", "expected 'path/to/file.py:name'"),
    ("wallchaos_no_such_module:f", "cannot be imported"),
])
def test_bad_specs_name_the_problem(user_file, spec, message):
    with pytest.raises(ParameterError, match=message):
        load_controller(spec.format(d=user_file.parent))


def test_wrong_signature_and_broken_file_are_refused_with_the_file_named(tmp_path):
    sig = tmp_path / "sig.py"
    sig.write_text(textwrap.dedent('''
        from wallchaos.model.controllers import controller
        @controller
        def three(t, s, r):
            return s[0]
    '''))
    with pytest.raises(ParameterError, match=r"sig\.py.*three.*does not compile"):
        load_controller(f"{sig}:three")
    broken = tmp_path / "broken.py"
    broken.write_text("def f(:\n")
    with pytest.raises(ParameterError, match=r"broken\.py fails to import: SyntaxError"):
        load_controller(f"{broken}:f")


def test_declarations_are_checked():
    def law(t, s, r, p, ds):
        return 0.0
    with pytest.raises(ParameterError, match="given twice"):
        controller(law, memory=["a"], discrete=["a"])
    with pytest.raises(ParameterError, match="not an identifier"):
        controller(law, params={"not ok": 1.0})
    with pytest.raises(ParameterError, match="sensors"):
        controller(law, sensors=0)
    with pytest.raises(ParameterError, match="initial values"):
        controller(law, memory=["a"], memory_init=[1.0, 2.0])


def _write_law(path, value, stamp):
    """A controller file whose law is ``value + r[0]``, with modification time ``stamp``."""
    path.write_text(textwrap.dedent(f"""
        from wallchaos.model.controllers import controller

        @controller
        def k(t, s, r, p, ds):
            return {value} + r[0]
    """))
    os.utime(path, (stamp, stamp))


def _run_last_json(code):
    """``code`` run in a fresh Python process: its last line of output, as JSON."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_compiled_wrapper_is_cached_and_an_edited_file_is_recompiled(tmp_path):
    # The wrapper's disk cache is keyed on a stamp of the user's function (model/controllers._stamp):
    # a second process loads it, and an edit of the file is compiled afresh, never served stale.
    path = tmp_path / "edited.py"
    code = textwrap.dedent(f"""
        import json, numpy as np
        from numba import njit
        from wallchaos.model.controllers import call_law, load_controller
        from wallchaos.model.rows import N_PARAM, N_STATE
        c = load_controller({str(path)!r} + ":k")
        call = njit(lambda f, s, r, p, ds: call_law(f, 0.0, s, r, p, ds))
        w = call(c.law, np.zeros(N_STATE), np.array([0.25]), np.zeros(N_PARAM), np.zeros(N_STATE))
        print(json.dumps([c.law.cache_hits, w]))
    """)

    _write_law(path, 1.5, 1_700_000_000)
    assert _run_last_json(code)[1] == 1.75
    assert _run_last_json(code) == [1, 1.75]  # loaded from the disk cache
    _write_law(path, 2.5, 1_700_000_100)
    assert _run_last_json(code) == [0, 2.75]  # the edit is compiled, not the stale wrapper


def test_specialised_is_a_flag_that_pickles_and_is_checked(user_file):
    c = load_controller(f"{user_file}:scaled")
    s = c.specialised()
    assert s.specialise and not c.specialise and s.params == c.params and s != c
    assert s.specialised(False) == c
    assert pickle.loads(pickle.dumps(s)).specialise
    assert load_controller(f"{user_file}:scaled", specialise=True) == s
    with pytest.raises(ParameterError, match="specialise = 1; allowed: True or False"):
        load_controller(f"{user_file}:scaled", specialise=1)
    with pytest.raises(ParameterError, match="specialise = 'yes'"):
        controller(lambda t, s, r, p, ds: 0.0, specialise="yes")
    # Through the token the law is called directly, with the same result as through the pointer.
    p = np.zeros(c.param_width)
    p[P_ALPHA], p[P_SET], p[P_CTL] = 0.5, 1.0, 2.0
    ds1, ds2 = np.zeros(5), np.zeros(5)
    st = np.array([0.0, 0.0, 0.0, 7.0, 3.0])
    assert _call(s.kernel_law, 0.0, st, np.array([1.5]), p, ds1) == _call(c.law, 0.0, st, np.array([1.5]), p, ds2)
    assert ds1[4] == ds2[4] == -7.0


def test_token_types_are_one_per_stamp_and_pickle():
    from wallchaos.model.controllers import LawTokenType

    a, b = LawTokenType("0" * 64), LawTokenType("1" * 64)
    assert a == LawTokenType("0" * 64) and a != b and hash(a) == hash(LawTokenType("0" * 64))
    assert pickle.loads(pickle.dumps(a)) == a  # numba's cache index stores the signature pickled


def test_a_specialised_kernel_is_cached_per_law_and_an_edit_is_recompiled(tmp_path):
    # A kernel taking a specialised law is filed in numba's disk cache under the law's stamp:
    # a second process loads it, and an edit of the law's file is a new type, compiled afresh.
    path = tmp_path / "edited.py"
    kernel = tmp_path / "kern.py"
    kernel.write_text(textwrap.dedent("""
        from numba import njit
        from wallchaos.model.controllers import call_law

        @njit(cache=True)
        def k(law, s, r, p, ds):
            return call_law(law, 0.0, s, r, p, ds)
    """))
    code = textwrap.dedent(f"""
        import json, sys, numpy as np
        sys.path.insert(0, {str(tmp_path)!r})
        from kern import k
        from wallchaos.model.controllers import load_controller
        from wallchaos.model.rows import N_PARAM, N_STATE
        c = load_controller({str(path)!r} + ":k", specialise=True)
        w = k(c.kernel_law, np.zeros(N_STATE), np.array([0.25]), np.zeros(N_PARAM), np.zeros(N_STATE))
        print(json.dumps([sum(k.stats.cache_hits.values()), w]))
    """)

    _write_law(path, 1.5, 1_700_000_000)
    assert _run_last_json(code) == [0, 1.75]
    assert _run_last_json(code) == [1, 1.75]  # loaded from the disk cache
    _write_law(path, 2.5, 1_700_000_100)
    assert _run_last_json(code) == [0, 2.75]  # the edited law is compiled, not the stale kernel
