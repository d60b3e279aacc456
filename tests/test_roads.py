"""Road excitations (eq. 56, 58, Sec. 4.3, measured files) and the Table 5
disturbance."""
import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ppfctl.params.roads import KMH, BumpRoad, Disturbance, FileRoad, RandomRoad, SineRoad
from ppfctl.blocks.roads import (ISO8608_CLASSES, disturbance_block, iso8608_road,
                                 iso8608_roughness, read_road_csv, road_blocks, road_noise,
                                 road_params, road_profile)


# --------------------------------------------------------------------------
# Noise of eq. (56)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 12345])
def test_road_noise_reproducible(seed):
    """The same seed gives the same samples, call after call."""
    r = RandomRoad(seed=seed)
    np.testing.assert_array_equal(road_noise(r, 2.0), road_noise(r, 2.0))


def test_road_noise_seeds_differ():
    """Different seeds give different sequences."""
    a = road_noise(RandomRoad(seed=0), 1.0)
    b = road_noise(RandomRoad(seed=1), 1.0)
    assert a.shape == b.shape
    assert not np.allclose(a, b)


@pytest.mark.parametrize("hold", [0.01, 0.003])
def test_road_noise_length_and_prefix(hold):
    """One sample per hold interval covering [0, duration] (plus the sample
    in which t = duration falls); a longer duration extends the same
    sequence, so a short run is the beginning of a long one."""
    r = RandomRoad(hold_time=hold, seed=5)
    short, long_ = road_noise(r, 0.5), road_noise(r, 5.0)
    assert short.size == math.ceil(0.5 / hold - 1e-9) + 1
    assert long_.size > short.size
    np.testing.assert_array_equal(long_[:short.size], short)


def test_road_noise_unit_variance():
    """'held' samples are standard normal (the paper's randn convention)."""
    omega = road_noise(RandomRoad(seed=3), 500.0)        # 50 001 samples
    assert abs(omega.mean()) < 0.02
    np.testing.assert_allclose(omega.std(), 1.0, rtol=0.02)


@pytest.mark.parametrize("hold", [0.01, 0.001, 0.02])
def test_road_noise_white_scaling(hold):
    """'white' samples are the 'held' ones divided by sqrt(hold_time): the
    discretisation of unit-PSD white noise (docs/readings.md, reading 2)."""
    held = road_noise(RandomRoad(hold_time=hold, seed=2), 1.0)
    white = road_noise(RandomRoad(hold_time=hold, seed=2, noise="white"), 1.0)
    np.testing.assert_allclose(white, held / math.sqrt(hold), rtol=1e-15)


def test_same_noise_at_every_speed():
    """The noise depends on the seed only: every speed of Table 3 sees the
    same sequence (the paper's RMS ratios are exactly sqrt(2), sqrt(3) ...),
    while the filter coefficients scale with V."""
    params = [road_params(RandomRoad(speed_kmh=v, seed=4), 3.0)
              for v in (20.0, 40.0, 60.0, 100.0)]
    for p in params[1:]:
        np.testing.assert_array_equal(p["noise.omega"], params[0]["noise.omega"])
    for v, p in zip((20.0, 40.0, 60.0, 100.0), params):
        a, b = p["road.cutoff"], p["road.gain"]
        V = v / 3.6
        np.testing.assert_allclose(a, 2 * math.pi * 1e-4 * V, rtol=1e-14)
        np.testing.assert_allclose(b, 2 * math.pi * 0.1 * math.sqrt(256e-6 * V),
                                   rtol=1e-14)


# --------------------------------------------------------------------------
# Random road profile, eq. (56)
# --------------------------------------------------------------------------
def _integrate_eq56(road, t_eval):
    """eq. (56) integrated numerically, interval by interval with the held
    sample: dz/dt = -2 pi n_z V z + 2 pi n0 sqrt(G V) omega_k."""
    V = road.speed
    a = 2 * math.pi * road.n_z * V
    b = 2 * math.pi * road.n0 * math.sqrt(road.G_z_n0 * V)
    h = road.hold_time
    omega = road_noise(road, float(t_eval[-1]))
    out = np.empty((2, t_eval.size))
    z = 0.0
    k = 0
    while k * h <= t_eval[-1]:
        t0, t1 = k * h, (k + 1) * h
        inside = (t_eval >= t0) & (t_eval < t1)
        sol = solve_ivp(lambda t, x: -a * x + b * omega[k], (t0, t1), [z],
                        t_eval=np.concatenate([t_eval[inside], [t1]]),
                        rtol=1e-12, atol=1e-15, method="DOP853")
        out[0, inside] = sol.y[0, :-1]
        out[1, inside] = -a * sol.y[0, :-1] + b * omega[k]
        z = sol.y[0, -1]
        k += 1
    return out


@pytest.mark.parametrize("speed, n_z, hold", [
    (100.0, 1e-4, 0.01), (20.0, 1e-4, 0.01), (60.0, 0.0, 0.01),
    (100.0, 0.05, 0.007), (40.0, 1e-4, 0.01)])
def test_random_road_profile_matches_ode(speed, n_z, hold):
    """road_profile's exact solution of the linear filter agrees with a
    numerical integration of eq. (56) to 1e-8, inside the hold intervals
    (zr_dot jumps at their edges)."""
    road = RandomRoad(speed_kmh=speed, n_z=n_z, hold_time=hold, seed=7)
    k = np.arange(40)
    t = np.sort(np.concatenate([(k + 0.25) * hold, (k + 0.8) * hold]))
    got = road_profile(road, t)
    ref = _integrate_eq56(road, t)
    np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-8)
    np.testing.assert_allclose(got[1], ref[1], rtol=0, atol=1e-8)
    assert np.max(np.abs(got[0])) > 1e-4      # a non-trivial profile


def test_random_road_profile_starts_at_zero_and_prefix():
    """zr(0) = 0, and the profile on [0, 1] does not depend on the horizon."""
    road = RandomRoad(seed=9)
    t = np.linspace(0.0, 1.0, 101)
    p1 = road_profile(road, t)
    p2 = road_profile(road, t, duration=20.0)
    assert p1[0, 0] == 0.0
    np.testing.assert_array_equal(p1, p2)


def test_random_road_block_outputs():
    """The road block pair (filter + held noise) produce omega_k on
    [k h, (k+1) h) and zr_dot = -a zr + b omega."""
    road = RandomRoad(seed=11)
    filt, noise = road_blocks(road, 1.0)
    prm = road_params(road, 1.0)
    omega = prm["noise.omega"]
    a, b = prm["road.cutoff"], prm["road.gain"]
    for t in (0.0, 0.0049, 0.0101, 0.5555, 0.999):
        om = noise.output(t, [], [])
        np.testing.assert_array_equal(om, [omega[int(t // 0.01)]])
        np.testing.assert_allclose(filt.output(t, [0.003], om),
                                   [0.003, -a * 0.003 + b * om[0]], rtol=1e-14)


@pytest.mark.parametrize("bad, message", [
    (np.array([]), "t is invalid: must be a non-empty, finite, sorted 1-D array"),
    (np.array([0.2, 0.1]), "t is invalid: must be a non-empty, finite, sorted 1-D array"),
    (np.array([-0.1, 0.0]), "t[0] = -0.1 is invalid: must be >= 0"),
    (np.array([0.0, np.nan]), "t is invalid: must be a non-empty, finite, sorted 1-D array")])
def test_road_profile_bad_grid(bad, message):
    """An empty, unsorted, negative or non-finite time grid is refused."""
    with pytest.raises(ValueError, match=re.escape(message)):
        road_profile(RandomRoad(), bad)


# --------------------------------------------------------------------------
# Bump road, eq. (58), and sine road, Sec. 4.3
# --------------------------------------------------------------------------
@pytest.mark.parametrize("speed, height, length", [
    (40.0, 0.1, 5.0), (20.0, 0.05, 3.0), (100.0, 0.2, 8.0)])
def test_bump_road_peak_and_support(speed, height, length):
    """Eq. (58) with alpha/4 as printed: zr = alpha/4 (1 - cos(2 pi V t / l)),
    peak alpha/2 at t = l/(2V), zero before 0 ... and after l/V."""
    road = BumpRoad(speed_kmh=speed, height=height, length=length)
    V = speed * KMH
    T = length / V
    peak = road_profile(road, np.array([0.5 * T]))
    np.testing.assert_allclose(peak[0], height / 2, rtol=1e-14)
    np.testing.assert_allclose(peak[1], 0.0, atol=1e-12)
    t = np.linspace(0.0, 3 * T, 601)
    zr, zr_dot = road_profile(road, t)
    np.testing.assert_allclose(zr.max(), height / 2, rtol=1e-12)
    after = t > T * (1 + 1e-12)
    assert after.sum() > 100
    np.testing.assert_array_equal(zr[after], 0.0)
    np.testing.assert_array_equal(zr_dot[after], 0.0)
    during = t <= T
    np.testing.assert_allclose(
        zr[during], height / 4 * (1 - np.cos(2 * np.pi * V * t[during] / length)),
        rtol=1e-12, atol=1e-15)


def test_bump_road_derivative_and_divisor():
    """zr_dot is the derivative of zr, and amplitude_divisor = 2 makes the
    height the peak (the common reading elsewhere)."""
    road = BumpRoad()
    T = road.length / road.speed
    t = np.linspace(0.01 * T, 0.99 * T, 50)
    h = 1e-6
    fd = (road_profile(road, t + h)[0] - road_profile(road, t - h)[0]) / (2 * h)
    np.testing.assert_allclose(road_profile(road, t)[1], fd, rtol=1e-6, atol=1e-9)
    two = BumpRoad(amplitude_divisor=2.0)
    np.testing.assert_allclose(road_profile(two, np.array([T / 2]))[0], 0.1, rtol=1e-14)


@pytest.mark.parametrize("amplitude, frequency", [(0.025, 1.0), (0.01, 3.5)])
def test_sine_road(amplitude, frequency):
    """zr = A sin(2 pi f t), zr_dot = 2 pi f A cos(2 pi f t); the paper's
    Sec. 4.3 road is A = 0.025 m, f = 1 Hz."""
    road = SineRoad(amplitude=amplitude, frequency=frequency)
    t = np.linspace(0.0, 2.0, 4001)
    zr, zr_dot = road_profile(road, t)
    w = 2 * np.pi * frequency
    np.testing.assert_allclose(zr, amplitude * np.sin(w * t), rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(zr_dot, amplitude * w * np.cos(w * t), rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(np.abs(zr).max(), amplitude, rtol=1e-5)
    np.testing.assert_allclose(np.abs(zr_dot).max(), amplitude * w, rtol=1e-5)


@pytest.mark.parametrize("road", [BumpRoad(), SineRoad()])
def test_static_road_block_matches_profile(road):
    """The python-control block of a static road outputs road_profile."""
    (blk,) = road_blocks(road, 1.0)
    for t in (0.0, 0.1, 0.3, 0.7):
        np.testing.assert_allclose(blk.output(t, [], []),
                                   road_profile(road, np.array([t]))[:, 0], rtol=1e-14)


# --------------------------------------------------------------------------
# ISO 8608
# --------------------------------------------------------------------------
def test_iso8608_class_c_is_paper_value():
    """Class C's geometric mean G_d(n0) is the paper's 256e-6 m^3."""
    assert iso8608_roughness("C") == 256e-6
    assert iso8608_roughness("c") == 256e-6
    assert iso8608_road("C", 60.0).G_z_n0 == 256e-6


def test_iso8608_classes_grow_by_four():
    """Each class from A to H is four times rougher than the previous one,
    starting at 16e-6 m^3 (A)."""
    vals = [iso8608_roughness(c) for c in "ABCDEFGH"]
    np.testing.assert_allclose(vals[0], 16e-6)
    np.testing.assert_allclose(np.array(vals[1:]) / np.array(vals[:-1]), 4.0,
                               rtol=1e-14)
    assert list(ISO8608_CLASSES) == list("ABCDEFGH")


@pytest.mark.parametrize("bad", ["I", "Z", "", "AB", 3])
def test_iso8608_bad_class(bad):
    """An unknown class is refused with a message naming road_class."""
    with pytest.raises(ValueError, match=re.escape(
            f"road_class = {bad!r} is invalid: must be one of A, B, C, D, E, F, G, H")):
        iso8608_roughness(bad)


# --------------------------------------------------------------------------
# Measured road files
# --------------------------------------------------------------------------
def _write(tmp_path, text, name="road.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_read_csv_t_zr(tmp_path):
    """t,zr: times and heights read; zr_dot from the gradient of zr."""
    path = _write(tmp_path, "t,zr\n0,0\n0.5,0.01\n1.0,0.03\n")
    road = read_road_csv(path)
    assert isinstance(road, FileRoad) and road.source == str(path)
    np.testing.assert_array_equal(road.t, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(road.zr, [0.0, 0.01, 0.03])
    np.testing.assert_allclose(road.zr_dot, np.gradient([0.0, 0.01, 0.03], [0.0, 0.5, 1.0]))
    assert road.speed_kmh == 0.0


def test_read_csv_t_zr_zr_dot(tmp_path):
    """t,zr,zr_dot: the rate column is used as given (header case and spaces
    do not matter)."""
    path = _write(tmp_path, " T , ZR ,zr_dot\n0,0,1\n0.1,0.1,2\n0.2,0.3,3\n")
    road = read_road_csv(path)
    np.testing.assert_array_equal(road.zr_dot, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(road.t, [0.0, 0.1, 0.2])


def test_read_csv_distance(tmp_path):
    """x,zr with a speed: t = x / V."""
    path = _write(tmp_path, "x,zr\n0,0\n10,0.02\n20,0.01\n")
    road = read_road_csv(path, speed_kmh=36.0)           # 10 m/s
    np.testing.assert_allclose(road.t, [0.0, 1.0, 2.0], rtol=1e-14)
    assert road.speed_kmh == 36.0


def test_file_road_block_interpolates(tmp_path):
    """The file road's block interpolates linearly and holds the last value."""
    road = read_road_csv(_write(tmp_path, "t,zr,zr_dot\n0,0,0\n1,0.1,0.2\n2,0.3,0.4\n"))
    (blk,) = road_blocks(road, 3.0)
    np.testing.assert_allclose(blk.output(0.5, [], []), [0.05, 0.1])
    np.testing.assert_allclose(blk.output(1.5, [], []), [0.2, 0.3])
    np.testing.assert_allclose(blk.output(2.5, [], []), [0.3, 0.4])


@pytest.mark.parametrize("text, speed, problem", [
    ("t,zr\n0,0\n0.2,0.1\n0.1,0.2\n", None,
     r"road\.t = .* is invalid: must be strictly increasing"),
    ("t,zr\n0,0\n0.1,0.1\n0.1,0.2\n", None,
     r"road\.t = .* is invalid: must be strictly increasing"),
    ("t,zr\n0,0\n0.1,nan\n0.2,0.2\n", None,
     r"road\.zr = 'nan at row 1' is invalid: must be finite"),
    ("t,zr,zr_dot\n0,0,0\n0.1,0.1,inf\n", None,
     r"road\.zr_dot = 'inf at row 1' is invalid: must be finite"),
    ("t,zr\n0,0\n0.1,abc\n", None, "line 3 column 'zr' = 'abc' is invalid: must be a number"),
    ("t,zr\n0,0\n0.1\n", None, "line 3 column 'zr' = '<missing>' is invalid: must be a number"),
    ("t,zr\n0,0\n", None, "road.t = '1 rows' is invalid: must be >= 2 rows"),
    ("t,z\n0,0\n0.1,0.1\n", None, r"header \['t', 'z'\] is invalid: must name columns"),
    ("zr\n0\n0.1\n", None, r"header \['zr'\] is invalid: must name columns"),
    ("x,zr\n0,0\n1,0.1\n", None, "gives distance x: speed_kmh = None is invalid: must be > 0"),
    ("x,zr\n0,0\n1,0.1\n", 0.0, "gives distance x: speed_kmh = 0.0 is invalid: must be > 0"),
    ("", None, "is empty: must have a header"),
    ("\n\n", None, "is empty: must have a header"),
])
def test_read_csv_errors(tmp_path, text, speed, problem):
    """Malformed files raise ValueError naming the file and the problem."""
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as exc:
        read_road_csv(path, speed_kmh=speed)
    msg = str(exc.value)
    assert str(path) in msg
    assert re.search(problem, msg), msg


def test_read_csv_missing_file(tmp_path):
    """A file that does not exist is a ValueError naming it, not an OSError."""
    path = tmp_path / "nope.csv"
    with pytest.raises(ValueError, match=re.escape(str(path)) + ".*cannot be read"):
        read_road_csv(path)


# --------------------------------------------------------------------------
# Disturbance (Table 5)
# --------------------------------------------------------------------------
T_DIST = np.array([0.0, 0.013, 0.1, 0.37, 1.0, 2.71])


def _w(t):
    return np.sin(3 * np.pi * t) + 0.2 * np.sin(30 * np.pi * t)


def test_disturbance_enabled():
    """w = sin(3 pi t) + 0.2 sin(30 pi t) as a sprung-mass acceleration."""
    blk = disturbance_block(Disturbance(enabled=True))
    got = [blk.output(t, [], [])[0] for t in T_DIST]
    np.testing.assert_allclose(got, _w(T_DIST), rtol=1e-13, atol=1e-15)
    assert np.max(np.abs(got)) > 0.5


def test_disturbance_default_block_enabled():
    """disturbance_block() without arguments is Table 5's disturbance."""
    blk = disturbance_block()
    np.testing.assert_allclose(blk.output(0.37, [], []), [_w(0.37)], rtol=1e-13)


def test_disturbance_disabled():
    """A disabled disturbance outputs exactly zero."""
    blk = disturbance_block(Disturbance(enabled=False))
    for t in T_DIST:
        assert blk.output(t, [], [])[0] == 0.0


@pytest.mark.parametrize("m_s", [240.0, 210.0])
def test_disturbance_force_divides_by_mass(m_s):
    """kind='force' reads w in newtons: the acceleration is w / m_s."""
    blk = disturbance_block(Disturbance(enabled=True, kind="force"), m_s=m_s)
    got = [blk.output(t, [], [])[0] for t in T_DIST]
    np.testing.assert_allclose(got, _w(T_DIST) / m_s, rtol=1e-13, atol=1e-17)


def test_bump_and_sine_share_the_offsets_road_acceleration_reads():
    """road_acceleration reads a bump's amplitude and speed before branching on
    the kind; a sine's amplitude and frequency must sit at the same offsets."""
    from ppfctl.blocks.roads import BUMP_ROAD, SINE_ROAD
    assert BUMP_ROAD.offset("amplitude") == SINE_ROAD.offset("amplitude")
    assert BUMP_ROAD.offset("speed") == SINE_ROAD.offset("frequency")


@pytest.mark.parametrize("road, key, field", [
    ("sine", "road.amplitude", {"road.amplitude": 0.04}),
    ("bump", "road.speed", {"road.speed_kmh": 20.0}),
    ("random", "road.gain", {"road.G_z_n0": 64e-6}),
    ("random", "disturbance.gain", {"disturbance.enabled": True}),
])
def test_python_control_params_override_by_key(road, key, field):
    """A python-control user changes a road or the disturbance by its key in
    ``params=``: the response equals that of the scenario with the field changed,
    and differs from the unchanged loop's."""
    import control
    import ppfctl
    from ppfctl.loop.closedloop import loop_params
    from ppfctl.params.scenario import paper_scenario

    scn = paper_scenario(road).with_overrides({"duration": 0.3})
    changed = scn.with_overrides(field)
    value = loop_params("passive", changed)[key]
    sys = ppfctl.closed_loop("passive", scn)
    T = np.linspace(0.0, 0.3, 31)
    X0 = np.zeros(sys.nstates)
    kw = {"solve_ivp_kwargs": {"rtol": 1e-9, "atol": 1e-12, "max_step": 0.01}}
    got = control.input_output_response(sys, T, 0.0, X0, params={key: value}, **kw)
    want = control.input_output_response(ppfctl.closed_loop("passive", changed), T, 0.0,
                                         X0, **kw)
    plain = control.input_output_response(sys, T, 0.0, X0, **kw)
    np.testing.assert_allclose(got.outputs, want.outputs, rtol=1e-12, atol=1e-15)
    assert not np.allclose(got.outputs, plain.outputs, rtol=1e-6, atol=0)
