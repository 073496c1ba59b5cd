"""wallchaos controllers: every law and behaviour listed with its parameters, memory and sensors."""

import json

from wallchaos.cli import main
from wallchaos.model.behaviours import BEHAVIOURS
from wallchaos.model.laws import LAWS


def test_table_lists_every_law_and_behaviour(capsys):
    assert main(["controllers"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split()[:4] == ["name", "kind", "sensors", "memory"]
    names = [line.split()[0] for line in lines[1:] if not line.startswith(" ")]
    assert names == list(LAWS) + list(BEHAVIOURS)
    assert "discrete count=0, t_last=0, buf_0…buf_31" in out and "kp=1 ki=0.1 kd=0.5" in out
    assert "lag an integer in [1, 31]" in out and "band_off in [0, inf) and <= band_on" in out


def test_json_has_the_full_declarations(capsys):
    assert main(["controllers", "--json"]) == 0
    entries = {e["name"]: e for e in json.loads(capsys.readouterr().out)}
    assert set(entries) == set(LAWS) | set(BEHAVIOURS)
    assert entries["linear"]["kind"] == "law" and entries["linear"]["params"] == {"alpha": 1.0}
    b = entries["braitenberg"]
    assert b["sensors"] == 2 and b["params"] == {"k_diff": 1.0, "k_sum": 1.0}
    assert entries["pid"]["memory"] == ["q", "z"] and entries["adaptive"]["memory_init"] == [1.0, 0.0]
    assert len(entries["neural"]["params"]) == 25
    assert len(entries["delayed"]["discrete"]) == 34
    assert entries["pd"]["source"] == "wallchaos.model.behaviours:pd"
