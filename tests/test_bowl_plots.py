"""The mode-shape figure of `feeder-model bowl CONFIG --plot F.png` (bowl/plots.py): each
panel says whose shape it is (the clamped bowl's fixed-interface mode or the coupled
feeder's), its frequency and its harmonic n."""

import re

import matplotlib
import pytest

matplotlib.use("Agg")

TITLE = re.compile(r"^(clamped bowl \(fixed-interface\)|coupled feeder)\n"
                   r"(\d+\.\d) Hz, n = (\d+)(?: \((.*)\))?$")


def _titles(monkeypatch, tmp_path, argv):
    """The panel titles of the figure the CLI writes, read from the figure it saves (the
    rendering is skipped: test_bowl_fe checks a written PNG; building the 3-D panels and
    their tight layout still take ~15 s a figure on a loaded machine, hence slow)."""
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure
    from feeder_model.cli import main
    figures = []
    monkeypatch.setattr(Figure, "savefig", lambda fig, path, **kw: figures.append(fig))
    path = tmp_path / "modes.png"
    assert main(["bowl", "bfv_flexible", "--max-frequency", "200", "--plot", str(path),
                 *argv]) == 0
    assert len(figures) == 1
    titles = [ax.get_title() for ax in figures[0].axes]
    plt.close(figures[0])
    parsed = [TITLE.match(t) for t in titles]
    assert all(parsed), titles
    return [(m.group(1), float(m.group(2)), int(m.group(3)), m.group(4) or "") for m in parsed]


@pytest.mark.slow
def test_the_panels_say_clamped_or_coupled_with_frequency_and_harmonic(monkeypatch, tmp_path,
                                                                         capsys):
    """Bug caught: panels whose titles do not say whether the shape is the clamped bowl's or
    the coupled feeder's (a designer compares the clamped 150 Hz umbrella mode with the
    coupled 163 Hz one and cannot tell them apart), or that lose the harmonic n.

    bfv_flexible to 200 Hz. Default: every panel "coupled feeder"; its n = 0 bowl mode is
    Table 1's mode 6 (163 Hz, within the paper's 1.9 Hz), the n = 1 and n = 2 pairs (x2) are
    Table 1's 110 and 125 Hz. --clamped: every panel "clamped bowl (fixed-interface)", the same
    n >= 1 pairs at the same frequencies (the support does not couple them), and the n = 0
    umbrella mode lower than the coupled one (clamping the hub removes the hub's motion,
    which raises it)."""
    coupled = _titles(monkeypatch, tmp_path, [])
    clamped = _titles(monkeypatch, tmp_path, ["--clamped"])
    capsys.readouterr()
    assert {who for who, *_ in coupled} == {"coupled feeder"}
    assert {who for who, *_ in clamped} == {"clamped bowl (fixed-interface)"}
    by_n = {n: (f, detail) for _, f, n, detail in coupled}
    assert sorted(by_n) == [0, 1, 2]
    assert by_n[0][0] == pytest.approx(163.0, abs=1.9) and by_n[0][1] == "bending"
    assert by_n[1] == (pytest.approx(110.0, abs=1.9), "x2")
    assert by_n[2] == (pytest.approx(125.0, abs=1.9), "x2")
    clamped_n = {n: f for _, f, n, _ in clamped}
    assert clamped_n[1] == by_n[1][0] and clamped_n[2] == by_n[2][0]
    assert clamped_n[0] < by_n[0][0] - 2.0
