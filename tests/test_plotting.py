"""ppfctl.plotting follows python-control's plot idioms: ``ax=``, no global state."""
import subprocess
import sys

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

import ppfctl
from ppfctl.plotting.runs import plot_run, plot_runs


@pytest.fixture(scope="module")
def short_run():
    return ppfctl.simulate("random", "passive", duration=0.5)


def test_import_leaves_the_backend_alone():
    """Importing ppfctl.plotting must not switch a user's matplotlib backend."""
    code = ("import matplotlib; matplotlib.use('svg'); import ppfctl.plotting.runs, "
            "ppfctl.plotting.spectra, ppfctl.studies.degrade; print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "svg"


def test_a_new_figure_is_not_held_by_pyplot(short_run, tmp_path):
    before = plt.get_fignums()
    rc = dict(matplotlib.rcParams)
    fig = plot_run(short_run, tmp_path / "run.png")
    assert isinstance(fig, Figure) and len(fig.axes) == 4
    assert (tmp_path / "run.png").stat().st_size > 10_000
    assert plt.get_fignums() == before
    assert dict(matplotlib.rcParams) == rc


def test_draws_into_the_axes_it_is_given(short_run):
    fig, axes = plt.subplots(4, 1)
    try:
        out = plot_runs([short_run], ["passive"], ax=axes)
        assert out is fig
        line = axes[0].get_lines()[0]
        np.testing.assert_array_equal(line.get_ydata(), short_run.outputs["zs_ddot"])
        assert axes[2].get_ylabel() == "tyre-load ratio"
    finally:
        plt.close(fig)


@pytest.mark.parametrize("n", [1, 3, 5])
def test_wrong_number_of_axes_is_an_error(short_run, n):
    fig = Figure()
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    with pytest.raises(ValueError, match=rf"ax holds {n} axes: this figure draws 4 x 1 = 4"):
        plot_runs([short_run], ["passive"], ax=axes)
