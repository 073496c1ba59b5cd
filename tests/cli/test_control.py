"""``wallchaos control``: files, summary, and bad input refused before any work (exit 2, no file)."""


import pandas as pd
import pytest

from wallchaos.cli import main


def test_control_writes_csv_and_summary(tmp_path, capsys):
    out = tmp_path / "c.csv"
    rc = main(["control", "--wall", "square", "--phi", "60/64pi", "--method", "ogy", "--param", "r",
               "--max-change", "0.01", "--starts", "4", "--seed", "3", "--crossings", "300", "--hold", "50",
               "--no-progress", "--out", str(out)])
    assert rc == 0
    tab = pd.read_csv(out)
    assert len(tab) == 4 and {"captured", "crossings_to_capture", "effort_after", "lyapunov_transverse"} <= set(tab)
    text = capsys.readouterr().out
    assert "captured" in text and "period-1 orbit" in text and "median effort after capture" in text


@pytest.mark.parametrize("args, words", [
    (["--param", "v"], ["param", "'v'"]),
    (["--max-change", "0"], ["max_change", "0"]),
    (["--max-change", "1.5"], ["max_change", "1.5"]),
    (["--method", "pyragas", "--variant", "continuous", "--param", "alpha"], ["param", "alpha"]),
    (["--law", "bang_bang"], ["law"]),
])
def test_control_bad_input(tmp_path, capsys, args, words):
    out = tmp_path / "c.nc"
    rc = main(["control", "--phi", "60/64pi", "--starts", "2", "--no-progress", "--out", str(out), *args])
    assert rc == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err
    assert not out.exists()
