"""The "Beyond the paper" section: quick run, every linked file written, numbers in tables."""

import re

from wallchaos.paper.beyond import beyond_the_paper


def test_quick_section(tmp_path):
    md = beyond_the_paper(tmp_path / "out", quick=True)
    assert md.startswith("## Beyond the paper")
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(links) >= 8
    for link in links:
        assert not link.startswith("/") and (tmp_path / "out" / link).is_file(), link
        assert (tmp_path / "out" / link).with_suffix(".svg").is_file()
    for wall in ("square", "triangle", "sawtooth"):
        assert (tmp_path / "out" / f"regime_map_{wall}.nc").is_file()
        assert (tmp_path / "out" / f"bifurcation_points_{wall}.nc").is_file()
        assert f"| {wall} |" in md
    assert "Feigenbaum" in md and "### Basins of attraction" in md and "### Compared with the paper" in md
