"""Figures and reports from real short runs, drawn headless; every image must decode and show something."""

import base64
import io
import json
from html.parser import HTMLParser

import matplotlib.image as mpimg
import pytest

SIZES = {"roll_rate.png": (350, 900), "outputs.png": (650, 900), "errors.png": (650, 900),
         "controls.png": (650, 900), "estimates.png": (1100, 900)}


def check_image(data_or_path, shape=None):
    img = mpimg.imread(data_or_path, format="png")
    if shape:
        assert img.shape[:2] == shape
    gray = img[..., :3].mean(axis=2)
    assert gray.var() > 1e-3, "blank image"
    assert (gray < 0.5).mean() > 0.005, "nearly nothing drawn"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from jsbadapt.cli import main
    root = tmp_path_factory.mktemp("runs")
    dirs = {}
    for name, extra in (("adaptive", []), ("frozen", ["--no-adapt"]), ("jsbsim", None)):
        argv = (["fly", "--plant", "surrogate", "--maneuver", "paper-fig1", "--duration", "2"] + extra
                if extra is not None else ["fly", "--maneuver", "f16-fig1", "--duration", "2"])
        assert main(argv + ["--out", str(root / name)]) == 0
        dirs[name] = root / name
    return dirs


@pytest.mark.parametrize("which", ["adaptive", "jsbsim"])
def test_fly_draws_the_papers_figure_set(runs, which):
    for name, shape in SIZES.items():
        check_image(runs[which] / name, shape)


def test_figures_plot_the_runs_data(runs, monkeypatch, tmp_path):
    """Each curve is the run's own column (pixels alone pass a figure of empty labelled axes)."""
    import numpy as np

    from jsbadapt import plots

    drawn = {}
    finish = plots._finish

    def capture(fig, path, title):
        drawn[path.name] = [[(line.get_label(), np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float))
                             for line in ax.get_lines()] for ax in fig.axes]
        return finish(fig, path, title)

    monkeypatch.setattr(plots, "_finish", capture)
    plots.figure_set(runs["jsbsim"], tmp_path)
    run = plots.Run(runs["jsbsim"])
    expected = {"roll_rate.png": [["p_deg_s"]],
                "outputs.png": [[f"{n}_deg", f"{n}_c_deg"] for n in run.outputs],
                "errors.png": [[f"e_{n}_deg"] for n in run.outputs],
                "controls.png": [["da_deg"], ["dr_deg"], ["de_deg"]]}
    for name, panels in expected.items():
        assert len(drawn[name]) == len(panels), name
        for lines, columns in zip(drawn[name], panels):
            curves = [(x, y) for label, x, y in lines if len(x) == len(run.t)]
            assert len(curves) == len(columns), (name, columns)
            for (x, y), column in zip(curves, columns):
                np.testing.assert_array_equal(x, run.t)
                np.testing.assert_array_equal(y, run[column])
                assert np.ptp(y) > 0, (name, column)       # a flight that moves: a flat line would be a bug here
    truth = run.truth()
    for lines in drawn["estimates.png"]:
        estimates = [(label, y) for label, x, y in lines if len(x) == len(run.t)]
        levels = [y for label, x, y in lines if len(x) == 2]           # axhline: the identified values
        assert estimates and len(levels) == len(estimates)
        for (label, y), level in zip(estimates, levels):
            np.testing.assert_array_equal(y, run[f"{label}_hat"])
            assert level[0] == level[1] == truth.value(label)


def test_no_plots_draws_nothing(cli, tmp_path):
    rc, _, err = cli("fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--duration", "0.5", "--no-plots",
                     "--out", tmp_path)
    assert rc == 0, err
    assert not list(tmp_path.glob("*.png"))


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.cells, self.tags = [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "img":
            self.images.append(dict(attrs)["src"])

    def handle_data(self, data):
        if self.tags and self.tags[-1] == "td":
            self.cells.append(data)


def test_report_is_a_self_contained_page(cli, runs, tmp_path):
    rc, out, err = cli("report", runs["adaptive"], runs["frozen"], runs["jsbsim"], "--out", tmp_path)
    assert rc == 0, err
    page = (tmp_path / "report.html").read_text()
    parser = _Images()
    parser.feed(page)
    parser.close()
    # 4 overlays + 5 figures for each of 3 runs
    assert len(parser.images) == 4 + 3 * 5
    for src in parser.images:
        assert src.startswith("data:image/png;base64,")
        check_image(io.BytesIO(base64.b64decode(src.split(",", 1)[1])))
    summary = json.loads((runs["frozen"] / "summary.json").read_text())
    assert f"{summary['e_max_deg'][0]:.4f}" in parser.cells
    assert any(c.startswith("paper: Singh & Steinberg, Fig. 1") for c in parser.cells)
    assert "frozen" in out and "adaptive" in out


def test_report_refuses_mixed_output_sets(cli, runs, tmp_path):
    rc, _, err = cli("fly", "--plant", "surrogate", "--maneuver", "paper-fig3", "--duration", "0.5", "--no-plots",
                     "--out", tmp_path / "fig3")
    assert rc == 0
    rc, _, err = cli("report", runs["adaptive"], tmp_path / "fig3", "--out", tmp_path / "rep")
    assert rc == 2 and err.count("\n") == 1 and "share their output set" in err
