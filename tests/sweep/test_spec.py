"""The TOML sweep spec: every bad spec refused before work starts, naming the key."""

import re
import textwrap

import numpy as np
import pytest

from wallchaos.cli import main
from wallchaos.model.params import ParameterError
from wallchaos.sweep import SweepSpec, load_spec
from wallchaos.model.walls import sawtooth

BASE = """\
t_max = 100
[[walls]]
type = "sawtooth"
[axes]
phi = [0.5, 1.0]
y0 = [-1.0, -2.0]
"""


def write(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def edit(replace=None, add_top="", add_end=""):
    text = BASE
    for old, new in (replace or {}).items():
        assert old in text
        text = text.replace(old, new)
    return add_top + text + add_end


BAD = [
    (edit({"t_max = 100": "tmax = 100"}), "tmax: unknown key (did you mean 't_max'?)"),
    (edit({'type = "sawtooth"': 'type = "sawtooth"\namplitud = 2'}), "walls[0].amplitud: unknown key"),
    (edit(add_end="gain = [1.0]\n"), "axes.gain: unknown grid parameter 'gain'"),
    (edit({"phi = [0.5, 1.0]": "phi = { start = 0.5, stop = 1, num = 3, nmu = 2 }"}), "axes.phi.nmu: unknown key"),
    (edit(add_top='transient = "0.3"\n'), "transient: must be a number, got the string '0.3'"),
    (edit(add_top="transient = true\n"), "transient: must be a number, got bool"),
    (edit({"t_max = 100": "steps = 1.5"}), "steps: must be an integer, got float 1.5"),
    (edit(add_top='records = "section"\n'), "records: must be a list of names"),
    (edit({"y0 = [-1.0, -2.0]": 'y0 = ["low"]'}), "axes.y0[0]: must be a number, got the string 'low'"),
    (edit({'type = "sawtooth"': 'type = "sawtooth"\namplitude = "big"'}), "walls[0].amplitude: must be a number"),
    (edit({'type = "sawtooth"': 'type = "sawtooth"\namplitude = -1.0'}), "walls[0].amplitude: amplitude must be > 0"),
    (edit({"phi = [0.5, 1.0]": "phi = []"}), "axes.phi: the axis is empty"),
    (edit({"phi = [0.5, 1.0]": "phi = { start = 0.5, stop = 1, num = 0 }"}), "axes.phi.num: the axis is empty"),
    (edit({"y0 = [-1.0, -2.0]": "y0 = { start = -1, stop = -5, step = 0.5 }"}), "axes.y0: the axis is empty"),
    (edit({"y0 = [-1.0, -2.0]": "y0 = { start = -1, stop = -5 }"}), "axes.y0: a range needs exactly one of"),
    (edit({"phi = [0.5, 1.0]\ny0 = [-1.0, -2.0]\n": ""}), "axes: the grid is empty"),
    (edit({"y0 = [-1.0, -2.0]": "y0 = -1.0"}), "axes.y0: an axis must be a list of values"),
    (edit({"phi = [0.5, 1.0]": "phi = [0.5, 4.0]"}), "axes.phi: phi must be in (0, pi], got 4.0"),
    (edit({"phi = [0.5, 1.0]": 'phi = ["19/64pi", "5/4pi"]'}), "axes.phi: phi must be in (0, pi]"),
    (edit({"phi = [0.5, 1.0]": 'phi = ["19/64 of pi"]'}), "axes.phi[0]: must be a number of radians or a multiple"),
    (edit(add_end="[fixed]\nr = 5.0\n"), "fixed.r: r must be in [0, R] = [0, 4], got 5.0"),
    (edit(add_end="R = [2.0, 4.0]\n"), "the default r: r must be in [0, R] = [0, 2], got 3.0 (R from axes.R)"),
    (edit(add_end="[fixed]\ndt = -0.1\n"), "fixed.dt: dt must be > 0, got -0.1"),
    (edit(add_end="[fixed]\nx0 = \"pi\"\n"), "fixed.x0: must be a number, got the string 'pi'"),
    (edit(add_end="[fixed]\nphi = 1.0\n"), "fixed.phi: parameter 'phi' is both an axis and fixed"),
    (edit({"phi = [0.5, 1.0]": "x0 = [0.0]"}), "axes.phi: phi must be given"),
    (edit(add_top="transient = 1.0\n"), "transient must be in [0, 1)"),
    (edit({'type = "sawtooth"': 'type = "zigzag"'}), "walls[0].type: unknown wall 'zigzag'"),
    (edit({'type = "sawtooth"': 'file = "missing.csv"'}), "walls[0].file: wall file"),
    (edit({'type = "sawtooth"': 'type = "square"\nn = 8'}), "walls[0].n: only the sine wall"),
    (edit({'type = "sawtooth"': 'type = "flat"\namplitude = 1.0'}), "walls[0].amplitude: the flat wall has no"),
    (edit({'type = "sawtooth"': 'type = "sine"\nn = 0'}), "walls[0].n: must be an integer >= 1"),
    (edit(add_top='law = "no_such_law"\n'), "law: unknown control law 'no_such_law'"),
    (edit(add_top='method = "euler"\n'), "method must be one of rk4, events, got 'euler'"),
    (edit(add_top='method = 4\n'), "method: must be rk4 or events, got 4"),
    (edit(add_top='records = ["no_such_record"]\n'), "records[0]: unknown record 'no_such_record'"),
    (edit(add_top='records = ["section", "section"]\n'), "records: a record is listed twice"),
    (edit(add_top='records = []\n'), "records: give at least one record"),
    (edit(add_top="steps = 10\n"), "steps: give either steps or t_max, not both"),
    (edit({"t_max = 100\n": ""}), "steps: give the run length"),
    (edit(add_top="max_points = -1\n"), "max_points: must be an integer >= 0, got -1"),
    (edit(add_top="chunk_runs = 0\n"), "chunk_runs: must be an integer >= 1, got 0"),
    (edit(add_top="section_period = 0.0\n"), "section_period must be > 0"),
    (edit(add_top='imports = ["no_such_module_here"]\n'), "imports[0]: cannot import module 'no_such_module_here'"),
    (edit({"t_max = 100": "t_max = -3"}), "t_max must be > 0, got -3"),
    ('t_max = 100\naxes = 3\n[[walls]]\ntype = "sawtooth"\n', "axes: must be a table"),
    ("t_max = [\n", "not valid TOML"),
]


@pytest.mark.parametrize("text, message", BAD, ids=[m[:40] for _t, m in BAD])
def test_bad_spec_is_refused_naming_the_key(tmp_path, text, message):
    p = write(tmp_path, text)
    with pytest.raises(ParameterError, match="^" + re.escape("spec.toml: ") + ".*" + re.escape(message)):
        load_spec(p)


def test_duplicate_wall_labels_are_refused_and_labels_fix_it(tmp_path):
    two = BASE.replace('type = "sawtooth"\n', 'type = "sawtooth"\n[[walls]]\ntype = "sawtooth"\namplitude = 2.0\n')
    with pytest.raises(ParameterError, match=re.escape("walls: two walls are both labelled 'sawtooth'")):
        load_spec(write(tmp_path, two))
    spec = load_spec(write(tmp_path, two.replace("amplitude = 2.0", 'amplitude = 2.0\nlabel = "tall"')))
    assert spec.labels == ("sawtooth", "tall") and spec.walls[1].params["amplitude"] == 2.0


def test_open_wall_needs_a_section_period(tmp_path):
    (tmp_path / "line.csv").write_text("x,y\n0,0\n5,1\n10,0\n")
    text = BASE.replace('type = "sawtooth"', 'file = "line.csv"\nkind = "polyline"')
    with pytest.raises(ParameterError, match=re.escape("section_period: wall 'line' is not periodic")):
        load_spec(write(tmp_path, text))
    spec = load_spec(write(tmp_path, "section_period = 10.0\n" + text))
    assert spec.walls[0].kind == "polyline" and spec.section_period == 10.0


def test_ranges_and_multiples_of_pi_are_exact(tmp_path):
    spec = load_spec(write(tmp_path, """\
        steps = 10
        walls = ["triangle"]
        [axes]
        phi = { start = 1, stop = 512, step = 1, times = "pi", over = 512 }
        y0 = { start = -1.0, stop = -5.0, step = -0.5 }
        theta0 = { start = "-1/4pi", stop = "pi/4", num = 3 }
        r = [0, 1.5]
        [fixed]
        alpha = 2
        """))
    assert spec.axes["phi"].tobytes() == (np.pi * np.arange(1, 513) / 512).tobytes()
    assert spec.axes["y0"].tolist() == [-1.0 - 0.5 * i for i in range(9)]
    assert spec.axes["theta0"].tolist() == np.linspace(-np.pi / 4, np.pi / 4, 3).tolist()
    assert list(spec.axes) == ["phi", "y0", "theta0", "r"] and spec.fixed == {"alpha": 2.0}
    assert spec.n_runs == 512 * 9 * 3 * 2 and spec.walls[0].name == "triangle"
    s2 = load_spec(write(tmp_path, BASE.replace("phi = [0.5, 1.0]", 'phi = ["19/64pi", "pi/4", 0.25]')))
    assert s2.axes["phi"].tolist() == [19 / 64 * np.pi, np.pi / 4, 0.25]


def test_hash_covers_results_and_nothing_else(tmp_path):
    h = load_spec(write(tmp_path, BASE)).hash
    same = [
        "chunk_runs = 7\n" + BASE,
        'description = "anything"\n' + BASE,
        BASE + "[fixed]\nR = 4.0\nr = 3\n",                    # MODEL.md's defaults, spelled out
        BASE.replace("phi = [0.5, 1.0]", "phi = { start = 0.5, stop = 1.0, num = 2 }"),
        BASE.replace('type = "sawtooth"', 'type = "sawtooth"\namplitude = 1.0\nwavelength = 10'),
        'method = "rk4"\n' + BASE,                              # the default, spelled out: rk4 hashes unchanged
    ]
    for text in same:
        assert load_spec(write(tmp_path, text)).hash == h, text
    different = [
        BASE.replace("t_max = 100", "t_max = 101"),
        BASE.replace("t_max = 100", "steps = 1000"),           # the same length, said otherwise
        BASE.replace("phi = [0.5, 1.0]", "phi = [0.5, 1.0000000000000002]"),
        BASE.replace("phi = [0.5, 1.0]\ny0 = [-1.0, -2.0]", "y0 = [-1.0, -2.0]\nphi = [0.5, 1.0]"),
        BASE.replace('type = "sawtooth"', 'type = "sawtooth"\namplitude = 1.5'),
        "transient = 0.5\n" + BASE,
        'records = ["section"]\n' + BASE,
        'law = "saturated"\n' + BASE,
        'method = "events"\n' + BASE,
        "max_points = 5\n" + BASE,
        BASE + "[fixed]\nalpha = 1.5\n",
    ]
    for text in different:
        assert load_spec(write(tmp_path, text)).hash != h, text


def test_python_spec_equals_toml_spec():
    toml_like = SweepSpec(walls=(sawtooth(),), axes={"phi": [0.5, 1.0], "y0": np.array([-1.0, -2.0])},
                          t_max=100, fixed={"v": 1})
    from_dict = load_spec({"t_max": 100, "walls": [{"type": "sawtooth"}],
                           "axes": {"phi": [0.5, 1.0], "y0": [-1.0, -2.0]}})
    assert toml_like.hash == from_dict.hash
    assert SweepSpec.from_canonical(toml_like.canonical()).hash == toml_like.hash


def test_spec_is_frozen():
    spec = SweepSpec(walls=(sawtooth(),), axes={"phi": [0.5]}, steps=10)
    with pytest.raises(Exception):
        spec.steps = 20
    with pytest.raises(ValueError):
        spec.axes["phi"][0] = 1.0


@pytest.mark.parametrize("text, message", [
    (BASE.replace("phi = [0.5, 1.0]", "phi = [0.5, 4.0]"), "axes.phi: phi must be in (0, pi]"),
    ("tmax = 3\n" + BASE, "tmax: unknown key"),
])
def test_cli_refuses_before_anything_starts(tmp_path, capsys, monkeypatch, text, message):
    import wallchaos.sweep.engine as engine

    def boom(*a, **k):
        raise AssertionError("work started")

    monkeypatch.setattr(engine, "DaskExecutor", boom)
    monkeypatch.setattr(engine, "run_chunk", boom)
    store = tmp_path / "out.store"
    code = main(["sweep", str(write(tmp_path, text)), "--out", str(store), "--workers", "2", "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err
    assert "wallchaos sweep: error: spec.toml: " in err and message in err
    assert not store.exists()


def test_cli_help_and_usage_errors(capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--help"])
    assert e.value.code == 0 and "--scheduler" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["sweep", "x.toml", "--out", "s", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"])
    assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        main(["sweep", "x.toml", "--out", "s", "--chunk-runs", "0"])
    assert e.value.code == 2


def test_missing_spec_file(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        load_spec(tmp_path / "nope.toml")


def test_method_survives_the_canonical_form():
    spec = load_spec({"t_max": 100, "method": "events", "walls": [{"type": "sawtooth"}], "axes": {"phi": [0.5]}})
    assert spec.method == "events" and spec.canonical()["method"] == "events"
    assert SweepSpec.from_canonical(spec.canonical()).method == "events"
    assert "method" not in load_spec(BASE_DICT).canonical()


BASE_DICT = {"t_max": 100, "walls": [{"type": "sawtooth"}], "axes": {"phi": [0.5, 1.0], "y0": [-1.0, -2.0]}}
