import pytest

from wallchaos.cli import main


@pytest.fixture(scope="session")
def quick_out(tmp_path_factory):
    """One ``wallchaos reproduce --quick`` (without the "beyond" section) shared by the paper's tests."""
    d = tmp_path_factory.mktemp("repro") / "wallchaos-output"
    assert main(["reproduce", "--quick", "--out", str(d), "--quiet", "--no-beyond"]) == 0
    return d
