"""ISO 2631-1 comfort metrics, spectra and linearised models (:mod:`ppfctl.analysis.comfort`)."""
import csv
import doctest
import math
import re

import numpy as np
import pytest
from matplotlib.figure import Figure
from scipy import signal

import ppfctl
from ppfctl.analysis import comfort
from ppfctl.plotting.figure import run_label
from ppfctl.plotting.spectra import plot_bode, plot_psd, plot_transmissibility, plot_weighting
from ppfctl.analysis.comfort import (WK_TABLE3, comfort_class, crest_factor, vdv,
                                     weighted_acceleration, weighted_rms, wk_filter, wk_sos)
from ppfctl.analysis import frequency
from ppfctl.analysis.frequency import (QUARTER_CAR_OUTPUTS, acceleration_psd, linear_quarter_car,
                                       linear_reference, transmissibility)
from ppfctl.analysis.metrics import METRIC_NAMES, run_metrics

WK = wk_filter()
FS = 1000.0  # the default output_dt of simulate


def _wk(f):
    return float(abs(WK(2j * np.pi * f)))


def _unit(factor):
    """One unit of the last digit ISO 2631-1 Table 3 prints for `factor`.

    The table gives factor x 1000 to three significant figures, as integers
    from 1000 up (1039, 1054, 1036).
    """
    milli = factor * 1000
    return 1.0 if milli >= 1000 else 10.0 ** (math.floor(math.log10(milli)) - 2)


def _sine(f, amplitude=1.0, duration=60.0, fs=FS):
    t = np.arange(int(round(duration * fs)) + 1) / fs
    return amplitude * np.sin(2 * np.pi * f * t), t


# --------------------------------------------------------------------------
# The weighting filter
# --------------------------------------------------------------------------
@pytest.mark.parametrize("f, factor", WK_TABLE3, ids=[f"{f:g}Hz" for f, _ in WK_TABLE3])
def test_wk_matches_iso2631_table3(f, factor):
    """|Wk(j 2 pi f)| matches ISO 2631-1:1997 Table 3 at every one-third-octave
    band 0.1-400 Hz (evaluated at the nominal band frequencies, as the table
    is): within 0.3 % and within one unit of the last printed digit. It
    rounds to the printed value at 35 of the 37 bands; at 1.25 Hz (484.55 vs
    484) and 16 Hz (768.70 vs 768) it is half a unit beyond."""
    assert abs(_wk(f) / factor - 1) < 3e-3
    assert abs(1000 * _wk(f) - 1000 * factor) < _unit(factor)


def test_wk_rounds_to_table3_but_two_bands():
    """The bands where the filter does not round to the printed factor."""
    off = [f for f, w in WK_TABLE3 if abs(1000 * _wk(f) - 1000 * w) > 0.5 * _unit(w)]
    assert off == [1.25, 16.0]


def test_wk_table3_worst_band():
    """The largest relative deviation from the table is 0.28 %, at 80 Hz (as documented)."""
    dev = [(abs(_wk(f) / w - 1), f) for f, w in WK_TABLE3]
    worst, f_worst = max(dev)
    assert f_worst == 80.0
    assert 0.0027 < worst < 0.0029


def test_wk_filter_structure():
    """Order 8, zero gain at DC (two high-pass zeros) and rolling off above 100 Hz."""
    assert len(WK.den[0][0]) - 1 == 8
    assert WK.input_labels == ["a"] and WK.output_labels == ["a_w"]
    assert _wk(1e-4) < 1e-6
    assert _wk(4000) < _wk(400) / 100


# error of the digital filter at fs = 1 kHz vs the analog, per Table 3 band:
# the bounds that wk_sos's Notes and docs/comfort.md state
DIGITAL_BOUNDS = [(10.0, 1e-4), (20.0, 1.5e-3), (50.0, 6e-3), (80.0, 1.5e-2),
                  (100.0, 3.5e-2), (160.0, 0.18)]


@pytest.mark.parametrize("f_max, bound", DIGITAL_BOUNDS)
def test_digital_wk_error_at_1khz(f_max, bound):
    """The prewarped bilinear sections at 1 kHz: the documented error bounds."""
    bands = np.array([f for f, _ in WK_TABLE3 if f <= f_max])
    _, h = signal.sosfreqz(wk_sos(FS), worN=bands, fs=FS)
    err = np.abs(h) / np.abs(WK(2j * np.pi * bands)) - 1
    assert np.max(np.abs(err)) < bound


def test_digital_wk_dc_zero_and_cache():
    """The bilinear map keeps the zero at DC; the sections are cached per rate
    and a caller's copy cannot corrupt the cache."""
    sos = wk_sos(FS)
    _, h = signal.sosfreqz(sos, worN=[0.0], fs=FS)
    assert abs(h[0]) < 1e-12
    sos[:] = 0.0
    assert np.any(wk_sos(FS) != 0.0)
    assert wk_sos(1000.0000000001).tolist() == wk_sos(FS).tolist()


def test_digital_wk_low_rate():
    """At 100 Hz the 100 Hz band limit is at Nyquist and is not prewarped; the
    weighting is still within 0.5 % of the table up to 12.5 Hz."""
    bands = np.array([f for f, _ in WK_TABLE3 if 0.5 <= f <= 12.5])
    _, h = signal.sosfreqz(wk_sos(100.0), worN=bands, fs=100.0)
    err = np.abs(h) / np.array([w for f, w in WK_TABLE3 if 0.5 <= f <= 12.5]) - 1
    assert np.max(np.abs(err)) < 5e-3


@pytest.mark.parametrize("fs", [0.0, -1.0, math.nan, math.inf, "1000"])
def test_wk_sos_rejects_bad_rate(fs):
    with pytest.raises(ValueError, match=re.escape(
            f"fs = {fs!r} is invalid: must be a finite number > 0")):
        wk_sos(fs)


# --------------------------------------------------------------------------
# Time-domain application
# --------------------------------------------------------------------------
@pytest.mark.parametrize("f", [1.0, 4.0, 8.0, 16.0])
def test_weighted_rms_of_sine(f):
    """A sine's weighted RMS is the Table 3 factor times its RMS (60 s: the
    start-up transient of the 0.4 Hz high pass weighs < 0.5 %)."""
    a, t = _sine(f, amplitude=2.0)
    factor = dict(WK_TABLE3)[f]
    assert weighted_rms(a, t) == pytest.approx(factor * 2.0 / math.sqrt(2), rel=5e-3)


def test_weighted_acceleration_steady_amplitude():
    """After the transient the weighted 4 Hz sine has amplitude |Wk(4 Hz)|."""
    a, t = _sine(4.0, duration=20.0)
    aw = weighted_acceleration(a, t)
    assert np.max(np.abs(aw[t > 10])) == pytest.approx(_wk(4.0), rel=1e-4)


def test_vdv_of_sine_closed_form():
    """VDV of A sin(wt) over whole periods is A (3T/8)^(1/4): exactly on the
    samples unweighted, and |Wk(f)| times that when weighted."""
    a, t = _sine(4.0, amplitude=1.5, duration=60.0)
    closed = 1.5 * (3 * 60.0 / 8) ** 0.25
    assert vdv(a, t, weighting=False) == pytest.approx(closed, rel=1e-6)
    assert vdv(a, t) == pytest.approx(_wk(4.0) * closed, rel=5e-3)


def test_crest_factor_of_sine_and_zero():
    a, t = _sine(5.0, duration=10.0)
    assert crest_factor(a, t, weighting=False) == pytest.approx(math.sqrt(2), rel=1e-6)
    assert crest_factor(a, t) == pytest.approx(math.sqrt(2), rel=0.05)
    assert math.isnan(crest_factor(np.zeros_like(t), t))


@pytest.mark.parametrize("a_w, reaction", [
    (0.0, "not uncomfortable"),
    (0.3149, "not uncomfortable"),
    (0.315, "a little uncomfortable"),
    (0.55, "a little uncomfortable / fairly uncomfortable"),
    (0.63, "fairly uncomfortable"),
    (0.9, "fairly uncomfortable / uncomfortable"),
    (1.3, "uncomfortable / very uncomfortable"),
    (2.0, "very uncomfortable / extremely uncomfortable"),
    (2.5, "extremely uncomfortable"),
    (40.0, "extremely uncomfortable"),
])
def test_comfort_class(a_w, reaction):
    """ISO 2631-1 C.2.3, ranges [from, below); overlaps name both reactions."""
    assert comfort_class(a_w) == reaction


@pytest.mark.parametrize("a_w", [-0.1, math.nan, math.inf, None, "0.2", True])
def test_comfort_class_rejects(a_w):
    with pytest.raises(ValueError, match=re.escape(
            f"a_w = {a_w!r} is invalid: must be a finite number >= 0")):
        comfort_class(a_w)


T5 = np.arange(5) * 0.01
BAD_SIGNALS = [
    (np.zeros(4), T5, "a shape (4,) is invalid: must be 1-D and equal t's (5,)"),
    (np.zeros((5, 1)), T5, "a shape (5, 1) is invalid: must be 1-D and equal t's (5,)"),
    (np.zeros(1), T5[:1], "t has 1 sample(s): too short, needs >= 2"),
    (np.array([0, 1, np.nan, 0, 0]), T5, "a[2] = nan is invalid: must be finite"),
    (np.zeros(5), np.array([0, 0.01, np.inf, 0.03, 0.04]),
     "t[2] = inf is invalid: must be finite"),
    (np.zeros(5), np.array([0, 0.01, 0.01, 0.03, 0.04]),
     "t[2] = 0.01 is invalid: t must be strictly increasing (t[1] = 0.01)"),
    (np.zeros(5), np.array([0, 0.01, 0.025, 0.03, 0.04]),
     "t is invalid: the sampling must be uniform"),
]


@pytest.mark.parametrize("func", [weighted_acceleration, weighted_rms, vdv, crest_factor,
                                  acceleration_psd])
@pytest.mark.parametrize("a, t, message", BAD_SIGNALS)
def test_signal_validation(func, a, t, message):
    """Every public function names the offending value and the rule."""
    with pytest.raises(ValueError, match=re.escape(message)):
        func(a, t)


# --------------------------------------------------------------------------
# Spectra
# --------------------------------------------------------------------------
def test_psd_parseval_and_weighting():
    """The PSD integrates to the mean square; weighting scales a tone's bin by |Wk|^2."""
    rng = np.random.default_rng(1)
    t = np.arange(200_000) / FS
    a = rng.standard_normal(t.size) + 3 * np.sin(2 * np.pi * 8 * t)
    f, p = acceleration_psd(a, t)
    assert np.trapezoid(p, f) == pytest.approx(np.mean((a - a.mean()) ** 2), rel=0.02)
    fw, pw = acceleration_psd(a, t, weighting=True)
    i = int(np.argmin(abs(f - 8.0)))
    assert pw[i] / p[i] == pytest.approx(_wk(8.0) ** 2, rel=0.02)
    assert f[1] == pytest.approx(1 / 8.0)  # 8 s segments


def test_psd_segment_validation():
    a, t = _sine(4.0, duration=1.0)
    with pytest.raises(ValueError, match=re.escape(
            "segment_s = 0.0 is invalid: must be a finite number > 0")):
        acceleration_psd(a, t, segment_s=0.0)
    with pytest.raises(ValueError, match=re.escape(
            "segment_s = 0.0001 is invalid: a segment must hold >= 2 samples")):
        acceleration_psd(a, t, segment_s=1e-4)
    f, _ = acceleration_psd(a, t, segment_s=100.0)  # the whole record, one segment
    assert f[1] == pytest.approx(1 / (t.size * 1e-3), rel=1e-3)


@pytest.fixture(scope="module")
def passive30():
    return ppfctl.simulate("random", "passive", speed_kmh=100, seed=0, duration=30.0)


def test_transmissibility_matches_linearised_car(passive30):
    """The H1 estimate from a 30 s passive run follows the car linearised at rest
    from 0.5 to 40 Hz: no bias (mean deviation < 1 %), median deviation
    < 1.5 %, every bin within 8 % (six averages scatter), coherence > 0.95."""
    est = transmissibility(passive30)
    car = linear_quarter_car(passive30.scenario)
    g = car(2j * np.pi * est.f)
    i_zs, i_zr = car.output_labels.index("x1"), car.output_labels.index("zr")
    lin = np.abs(g[i_zs, 0] / g[i_zr, 0])
    band = (est.f >= 0.5) & (est.f <= 40)
    err = est.magnitude[band] / lin[band] - 1
    assert abs(np.mean(err)) < 0.01
    assert np.median(np.abs(err)) < 0.015
    assert np.max(np.abs(err)) < 0.08
    assert np.min(est.coherence[band]) > 0.95


def test_transmissibility_from_arrays_and_errors():
    t = np.arange(20_000) / FS
    x = np.random.default_rng(2).standard_normal(t.size)
    est = transmissibility((x, -2.0 * x, t), segment_s=2.0)
    np.testing.assert_allclose(est.H, -2.0, rtol=1e-9)
    assert est.f[0] > 0
    with pytest.raises(ValueError, match=re.escape(
            "data has 2 items: must be a SimulationResult or (x, y, t)")):
        transmissibility((x, t))
    with pytest.raises(ValueError, match=re.escape(
            "x1 shape (19999,) is invalid: must be 1-D and equal t's (20000,)")):
        transmissibility((x, x[:-1], t), output_label="x1")


# --------------------------------------------------------------------------
# Linearised models
# --------------------------------------------------------------------------
def test_linear_quarter_car():
    """Body mode 1.18 Hz, wheel hop 13.46 Hz; the body follows the road at low
    frequency (|Zs/Zr| -> 1) and the deflection then vanishes."""
    car = linear_quarter_car()
    assert car.input_labels == ["zr_dot"]
    assert car.output_labels == list(QUARTER_CAR_OUTPUTS)
    freqs = sorted(abs(m.imag) / (2 * np.pi) for m in np.linalg.eigvals(car.A) if m.imag > 0)
    np.testing.assert_allclose(freqs, [1.18, 13.46], atol=0.01)
    g = car(2j * np.pi * 0.01)[:, 0]
    names = car.output_labels
    assert abs(g[names.index("x1")] / g[names.index("zr")]) == pytest.approx(1, abs=1e-3)
    assert abs(g[names.index("z1")] / g[names.index("zr")]) < 1e-3


def test_linear_reference():
    """Absolute acceleration passes at DC and is isolated as (f_n/f)^2 above the
    0.19 Hz mode; y1 per base acceleration at DC is -M/k (the linear spring)."""
    scn = ppfctl.paper_scenario("random")
    ref = linear_reference(scn)
    assert ref.output_labels == ["y1", "a_abs"]
    k_lin = -ref.A[1, 0] * scn.reference.M
    f_n = math.sqrt(k_lin / scn.reference.M) / (2 * math.pi)
    assert f_n == pytest.approx(0.19, abs=0.005)
    g0 = ref(2j * np.pi * 1e-4)[:, 0]
    assert abs(g0[1]) == pytest.approx(1.0, rel=1e-3)
    assert g0[0].real == pytest.approx(-scn.reference.M / k_lin, rel=1e-3)
    g2 = ref(2j * np.pi * 2.0)[:, 0]
    assert abs(g2[1]) == pytest.approx((f_n / 2.0) ** 2, rel=0.05)


def test_linear_models_reject_bad_scenario():
    with pytest.raises(TypeError, match=re.escape(
            "scenario = 42 is invalid: must be a Scenario or a name")):
        linear_quarter_car(42)


# --------------------------------------------------------------------------
# Run metrics, summaries and sweeps
# --------------------------------------------------------------------------
def test_metric_names_keep_order():
    assert METRIC_NAMES[:5] == ("rms_acc", "max_deflection", "max_tyre_load_ratio",
                                "rms_force", "max_force")
    assert METRIC_NAMES[5:] == ("rms_acc_wk", "vdv", "rms_tyre_load_ratio")


def test_run_metrics_in_result_and_summary(passive30):
    r = passive30
    assert r.metrics["rms_acc_wk"] == pytest.approx(weighted_rms(r.outputs["zs_ddot"], r.time),
                                                    rel=1e-12)
    assert r.metrics["vdv"] == pytest.approx(vdv(r.outputs["zs_ddot"], r.time), rel=1e-12)
    # Wk halves the 1-2 Hz body band: a_w is below the plain RMS here
    assert 0.5 * r.metrics["rms_acc"] < r.metrics["rms_acc_wk"] < r.metrics["rms_acc"]
    s = r.summary()
    assert list(s)[:len(METRIC_NAMES)] == list(METRIC_NAMES)


def test_run_metrics_short_last_interval():
    """A duration that is not a multiple of output_dt ends the grid in a
    shorter interval; the weighted metrics use the uniform part."""
    r = ppfctl.simulate("random", "passive", duration=1.0005)
    t = r.time
    assert t[-1] - t[-2] == pytest.approx(5e-4)
    assert r.metrics["rms_acc_wk"] == pytest.approx(weighted_rms(r.outputs["zs_ddot"][:-1], t[:-1]),
                                                    rel=1e-12)
    m = run_metrics(t[:1], *(np.zeros(1),) * 4)
    assert m["rms_acc_wk"] is None and m["vdv"] is None


def test_sweep_rows_carry_comfort_metrics(tmp_path):
    """The sweep's CSV has the new columns and their values."""
    g = ppfctl.SweepGrid(controllers=("passive",), speeds_kmh=(100,), seeds=(0,),
                         duration=2.0)
    rows = ppfctl.sweep(g, tmp_path, workers=1, progress=False)
    with open(tmp_path / "results.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert "rms_acc_wk" in header and "vdv" in header
    r = ppfctl.simulate("random", "passive", speed_kmh=100, seed=0, duration=2.0)
    assert rows[0]["rms_acc_wk"] == pytest.approx(r.metrics["rms_acc_wk"], rel=1e-12)
    assert rows[0]["vdv"] == pytest.approx(r.metrics["vdv"], rel=1e-12)


# --------------------------------------------------------------------------
# Figures and docstrings
# --------------------------------------------------------------------------
def test_comfort_figures(tmp_path, passive30):
    """Every comfort figure is written; a run that stopped early is accepted."""
    short = ppfctl.simulate("random", "proposed", duration=2.0,
                            overrides={"controller.k3": 0.1})  # breaches after ~0.6 s
    assert not short.completed
    runs, labels = [passive30, short], ["passive", "proposed, k3 = 0.1"]
    for name, write in [
        ("psd", lambda p: plot_psd(runs, labels, p)),
        ("trans", lambda p: plot_transmissibility(runs, labels, p)),
        ("bode", lambda p: plot_bode(p)),
        ("wk", lambda p: plot_weighting(p, fs=500.0)),
    ]:
        path = tmp_path / f"{name}.png"
        fig = write(path)
        assert isinstance(fig, Figure) and fig.axes
        assert path.stat().st_size > 10_000
    assert run_label(short, "x").startswith("x (xi")   # names the breach


def test_figures_reject_mismatched_labels(passive30):
    with pytest.raises(ValueError, match=re.escape(
            "labels has 2 entries: must match the 1 results")):
        plot_psd([passive30], ["a", "b"], "unused.png")


@pytest.mark.parametrize("module", [comfort, frequency], ids=lambda m: m.__name__)
def test_docstring_examples(module):
    """The numpydoc examples of the comfort and frequency modules run as written."""
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 4 and result.failed == 0
