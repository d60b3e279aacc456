"""Parameter sets: bad-input catalogue, dotted overrides, the paper's presets.

Every dataclass of :mod:`ppfctl.params.model` validates itself at construction; a
bad value must raise :class:`ValueError` whose message names the offending
field (``"<owner>.<field> = <value> is invalid: ..."``), so that a user who
mistypes one number on the command line is told which one.
"""
import dataclasses
import math
import re

import numpy as np
import pytest

from ppfctl.params.roads import KMH, BumpRoad, Disturbance, FileRoad, RandomRoad, SineRoad
from ppfctl.params.model import PPF, BioinspiredParams, ControllerParams, SuspensionParams
from ppfctl.params.scenario import Scenario, paper_scenario

NAN, INF = float("nan"), float("inf")


def _names(owner, field):
    """Regex of a validation message that names the field, its value and the
    rule: ``owner.field = VALUE is invalid: must RULE``."""
    return re.escape(f"{owner}.{field} = ") + r"\S.* is invalid: must \S"


# --------------------------------------------------------------------------
# Bad-input catalogue
# --------------------------------------------------------------------------
SUSPENSION_BAD = [
    ("m_s", -240.0), ("m_s", 0.0), ("m_s", NAN), ("m_s", INF),
    ("m_u", -1.0), ("m_u", NAN),
    ("k_s1", NAN), ("k_s2", INF), ("k_s3", -INF),
    ("k_t", 0.0), ("k_t", -1.0),
    ("c_s1", NAN), ("c_s2", INF),
    ("c_t", -1.0),
    ("damper", "x"), ("damper", "Printed"),
    ("g", 0.0), ("g", NAN),
    ("z_max", 0.0), ("z_max", -0.1),
]


@pytest.mark.parametrize("field, value", SUSPENSION_BAD)
def test_suspension_bad_input(field, value):
    """A non-positive mass, non-finite coefficient or unknown damper reading
    is rejected and the message names the field."""
    with pytest.raises(ValueError, match=_names("plant", field)):
        SuspensionParams(**{field: value})


BIOINSPIRED_BAD = [
    ("M", -1.0), ("M", 0.0), ("M", NAN),
    ("k_v", -1.0), ("k_h", -500.0), ("k_h", INF),
    ("L1", 0.0), ("L1", -0.1), ("L1", 0.2), ("L1", 0.3),   # L1 >= L2 = 0.2
    ("L2", -0.2),
    ("theta1", 0.0), ("theta1", -0.1), ("theta1", math.pi / 2),
    ("theta1", 2.0), ("theta1", NAN),
    ("mu1", -1.0), ("mu2", -0.155), ("n_x", -3.0), ("n_x", NAN),
]


@pytest.mark.parametrize("field, value", BIOINSPIRED_BAD)
def test_bioinspired_bad_input(field, value):
    """Table 2 rules: positive lengths and mass, L1 < L2, theta1 in (0, pi/2),
    non-negative springs and damping."""
    with pytest.raises(ValueError, match=_names("reference", field)):
        BioinspiredParams(**{field: value})


def test_bioinspired_L1_ge_L2_message_names_L2():
    """The L1 < L2 rule states the other length too, so the user sees why."""
    with pytest.raises(ValueError, match=r"reference\.L1 = 0\.3 .*< L2 = 0\.2"):
        BioinspiredParams(L1=0.3)


PPF_GOOD = dict(rho0=1.0, rho_inf=0.1, l=2.0)
LOWER_GOOD = dict(lower_rho0=0.5, lower_rho_inf=0.05, lower_l=1.0)
PPF_BAD = [
    ("rho0", dict(rho0=0.05)),                        # rho0 < rho_inf
    ("rho0", dict(rho0=NAN)),
    ("rho0", dict(rho0=INF)),
    ("rho_inf", dict(rho_inf=0.0)),
    ("rho_inf", dict(rho_inf=-0.1, rho0=1.0)),
    ("rho_inf", dict(rho_inf=NAN)),
    ("l", dict(l=-1.0)),
    ("l", dict(l=NAN)),
    ("delta_L", dict(delta_L=0.0)),
    ("delta_L", dict(delta_L=-1.0)),
    ("delta_U", dict(delta_U=0.0)),
    ("delta_U", dict(delta_U=INF)),
    # partial lower funnels (Remark 1 needs all three numbers)
    ("lower_rho0", dict(lower_rho0=0.5)),
    ("lower_rho0", dict(lower_rho_inf=0.05)),
    ("lower_rho0", dict(lower_l=1.0)),
    ("lower_rho0", dict(lower_rho0=0.5, lower_rho_inf=0.05)),
    # complete but invalid lower funnels
    ("lower_rho0", dict(LOWER_GOOD, lower_rho0=0.01)),  # < lower_rho_inf
    ("lower_rho0", dict(LOWER_GOOD, lower_rho0=NAN)),
    ("lower_rho_inf", dict(LOWER_GOOD, lower_rho_inf=0.0)),
    ("lower_l", dict(LOWER_GOOD, lower_l=-1.0)),
    ("lower_l", dict(LOWER_GOOD, lower_l=INF)),
]


@pytest.mark.parametrize("field, kw", PPF_BAD)
def test_ppf_bad_input(field, kw):
    """rho0 >= rho_inf > 0, l >= 0, delta > 0, and all-or-none lower funnel."""
    with pytest.raises(ValueError, match=_names("ppf", field)):
        PPF(**(PPF_GOOD | kw))


def test_ppf_owner_in_message():
    """A funnel built for a controller step reports its full dotted name."""
    with pytest.raises(ValueError, match=_names("controller.ppf2", "rho0")):
        PPF(0.01, 0.1, 15.0, owner="controller.ppf2")


@pytest.mark.parametrize("kw", [
    dict(), dict(rho0=0.1, rho_inf=0.1, l=0.0),       # constant funnel allowed
    LOWER_GOOD, dict(delta_L=0.5, delta_U=3.0)])
def test_ppf_good_input(kw):
    """Valid funnels construct and report their two sides consistently."""
    f = PPF(**(PPF_GOOD | kw))
    assert f.upper() == (f.rho0, f.rho_inf, f.l)
    if "lower_rho0" in kw:
        assert f.asymmetric and f.lower() == (0.5, 0.05, 1.0)
    else:
        assert not f.asymmetric and f.lower() == f.upper()


CONTROLLER_BAD = [
    ("k1", 0.0), ("k1", -0.01), ("k2", -1.0), ("k3", NAN), ("k3", INF),
    ("clip_margin", 0.0), ("clip_margin", 1.0), ("clip_margin", NAN),
    ("u2_form", "x"), ("u2_form", "eq17"),
    ("transform", "x"), ("transform", "log"),
    ("on_breach", "x"), ("on_breach", "ignore"),
    ("m_s_nominal", 0.0), ("m_s_nominal", -240.0), ("m_s_nominal", NAN),
    ("ppf1", "not a funnel"), ("ppf2", (0.55, 0.1, 15.0)), ("ppf3", None),
]


@pytest.mark.parametrize("field, value", CONTROLLER_BAD)
def test_controller_bad_input(field, value):
    """Positive gains, known reading options, a positive nominal mass and
    PPF objects for the three funnels."""
    with pytest.raises(ValueError, match=_names("controller", field)):
        ControllerParams(**{field: value})


RANDOM_BAD = [
    ("speed_kmh", 0.0), ("speed_kmh", -100.0), ("speed_kmh", NAN),
    ("n_z", -1e-4), ("n0", 0.0), ("G_z_n0", -256e-6), ("G_z_n0", INF),
    ("hold_time", 0.0), ("hold_time", -0.01),
    ("noise", "x"), ("noise", "pink"),
    ("seed", -1), ("seed", 1.5), ("seed", True), ("seed", "0"), ("seed", NAN),
]


@pytest.mark.parametrize("field, value", RANDOM_BAD)
def test_random_road_bad_input(field, value):
    """Eq. (56) parameters: positive speed, roughness and hold time, a known
    noise convention and a non-negative integer seed."""
    with pytest.raises(ValueError, match=_names("road", field)):
        RandomRoad(**{field: value})


def test_random_road_numpy_integer_seed():
    """A numpy integer is an integer seed (as produced by np.arange loops)."""
    assert RandomRoad(seed=np.int64(3)).seed == 3


BUMP_BAD = [
    ("speed_kmh", 0.0), ("speed_kmh", -40.0), ("length", 0.0),
    ("length", -5.0), ("amplitude_divisor", 0.0), ("height", NAN),
    ("height", INF),
]


@pytest.mark.parametrize("field, value", BUMP_BAD)
def test_bump_road_bad_input(field, value):
    """Eq. (58): positive speed, length and divisor; finite height."""
    with pytest.raises(ValueError, match=_names("road", field)):
        BumpRoad(**{field: value})


SINE_BAD = [("frequency", 0.0), ("frequency", -1.0), ("speed_kmh", -1.0),
            ("amplitude", NAN), ("amplitude", INF)]


@pytest.mark.parametrize("field, value", SINE_BAD)
def test_sine_road_bad_input(field, value):
    """Sec. 4.3 road: positive frequency and speed, finite amplitude."""
    with pytest.raises(ValueError, match=_names("road", field)):
        SineRoad(**{field: value})


FILE_BAD = [
    ("t", dict(t=[0.0, 2.0, 1.0], zr=[0.0, 0.0, 0.0])),          # unsorted
    ("t", dict(t=[0.0, 1.0, 1.0], zr=[0.0, 0.0, 0.0])),          # repeated
    ("t", dict(t=[0.0], zr=[0.0])),                              # one row
    ("t", dict(t=[0.0, NAN, 2.0], zr=[0.0, 0.0, 0.0])),
    ("zr", dict(t=[0.0, 1.0, 2.0], zr=[0.0, NAN, 0.0])),
    ("zr", dict(t=[0.0, 1.0, 2.0], zr=[0.0, INF, 0.0])),
    ("zr", dict(t=[0.0, 1.0, 2.0], zr=[0.0, 0.0])),              # shape
    ("zr", dict(t=[[0.0, 1.0]], zr=[[0.0, 1.0]])),               # 2-D
    ("zr_dot", dict(t=[0.0, 1.0, 2.0], zr=[0.0] * 3, zr_dot=[0.0] * 2)),
    ("zr_dot", dict(t=[0.0, 1.0, 2.0], zr=[0.0] * 3, zr_dot=[0.0, NAN, 0.0])),
]


@pytest.mark.parametrize("field, kw", FILE_BAD)
def test_file_road_bad_input(field, kw):
    """A measured profile needs >= 2 finite samples on a strictly increasing
    time axis, with matching shapes."""
    with pytest.raises(ValueError, match=_names("road", field)):
        FileRoad(**kw)


def test_file_road_default_derivative():
    """Without zr_dot the road uses the finite-difference gradient of zr."""
    t = np.linspace(0.0, 1.0, 11)
    road = FileRoad(t=t, zr=3.0 * t)
    np.testing.assert_allclose(road.zr_dot, 3.0, rtol=1e-12)


DISTURBANCE_BAD = [
    ("f1", -1.5), ("f2", -15.0), ("a1", NAN), ("a2", INF), ("f1", NAN),
    ("kind", "x"), ("kind", "Force"),
    ("enabled", "yes"), ("enabled", 1), ("enabled", None),
]


@pytest.mark.parametrize("field, value", DISTURBANCE_BAD)
def test_disturbance_bad_input(field, value):
    """Table 5 disturbance: finite amplitudes, non-negative frequencies, a
    known kind and a real boolean switch."""
    with pytest.raises(ValueError, match=_names("disturbance", field)):
        Disturbance(**{field: value})


SCENARIO_BAD = [
    ("x0", dict(x0=(0.06, 0.0, 0.0))),                 # 3 numbers
    ("x0", dict(x0=(0.0,) * 5)),
    ("x0", dict(x0=(0.0, NAN, 0.0, 0.0))),
    ("x0", dict(x0=(0.0, 0.0, INF, 0.0))),
    ("y0", dict(y0=(0.0,))),
    ("y0", dict(y0=(0.0, 0.0, 0.0))),
    ("y0", dict(y0=(0.0, NAN))),
    # reference domain of eq. (7) for Table 2 is y1 in (-0.3, 0.1)
    ("y0", dict(y0=(0.11, 0.0))),
    ("y0", dict(y0=(0.2, 0.0))),
    ("y0", dict(y0=(-0.3, 0.0))),
    ("y0", dict(y0=(-1.0, 0.0))),
    ("duration", dict(duration=0.0)),
    ("duration", dict(duration=-1.0)),
    ("duration", dict(duration=NAN)),
    ("duration", dict(duration=INF)),
]


@pytest.mark.parametrize("field, kw", SCENARIO_BAD)
def test_scenario_bad_input(field, kw):
    """Initial states of the right length, finite, with y1 inside the domain
    where eq. (7) is real; a finite positive horizon."""
    with pytest.raises(ValueError, match=_names("scenario", field)):
        Scenario("test", **kw)


def test_scenario_y0_domain_follows_reference():
    """The y1 domain is the reference's own, not a fixed number: a longer L1
    admits y1 = 0.12, which the default geometry (y1 < 0.1) rejects."""
    ref = BioinspiredParams(L1=0.15)
    lo, hi = ref.y1_domain
    v0 = ref.L1 * math.sin(ref.theta1)
    np.testing.assert_allclose([lo, hi], [2 * (-ref.L1 - v0), 2 * (ref.L1 - v0)])
    assert Scenario("test", reference=ref, y0=(0.12, 0.0)).y0 == (0.12, 0.0)
    with pytest.raises(ValueError, match=_names("scenario", "y0")):
        Scenario("test", y0=(0.12, 0.0))


def test_scenario_y0_on_domain_boundary_rejected():
    """y1 = 0.1 is the end of the open domain of eq. (7) for Table 2: the
    reference is NaN there, so the scenario must refuse it at construction."""
    from ppfctl.blocks.reference import pack_reference, reference_forces, reference_params
    p = pack_reference(reference_params(BioinspiredParams()))
    assert math.isnan(reference_forces(0.1, 0.0, p)[0])
    with pytest.raises(ValueError, match=_names("scenario", "y0")):
        Scenario("test", y0=(0.1, 0.0))


@pytest.mark.parametrize("cls", [
    SuspensionParams, BioinspiredParams, ControllerParams, RandomRoad,
    BumpRoad, SineRoad, Disturbance])
def test_defaults_valid_and_frozen(cls):
    """Every default parameter set is valid and immutable."""
    obj = cls()
    f = dataclasses.fields(obj)[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(obj, f.name, getattr(obj, f.name))


# --------------------------------------------------------------------------
# Table 1 and Table 2 readings
# --------------------------------------------------------------------------
def test_printed_table1_is_constructible_and_unstable_stiffness():
    """The literal Table 1 is kept (to demonstrate the misprint); its linear
    spring rate is negative and m_u / k_t carry each other's numbers."""
    p = SuspensionParams.printed_table1()
    assert p.k_s1 < 0
    assert (p.m_u, p.k_t) == (15394.0, 23.61)
    # the corrected default has the cells back in place
    q = SuspensionParams()
    assert q.k_s1 == 15394.0 and q.m_u == 23.61 and q.k_t == 181818.88


def test_theta2_derived_from_geometry():
    """Table 2 omits theta2; L1 sin(theta1) = L2 sin(theta2) gives asin(0.25)."""
    p = BioinspiredParams()
    assert p.theta2 == math.asin(0.25)
    np.testing.assert_allclose(p.L1 * math.sin(p.theta1),
                               p.L2 * math.sin(p.theta2), rtol=1e-15)


# --------------------------------------------------------------------------
# Dotted overrides
# --------------------------------------------------------------------------
@pytest.mark.parametrize("key, text, getter, expected", [
    ("plant.m_s", "250", lambda s: s.plant.m_s, 250.0),
    ("plant.damper", "symmetric", lambda s: s.plant.damper, "symmetric"),
    ("reference.n_x", "2", lambda s: s.reference.n_x, 2.0),
    ("controller.k1", "0.02", lambda s: s.controller.k1, 0.02),
    ("controller.ppf1.rho0", "0.002", lambda s: s.controller.ppf1.rho0, 0.002),
    ("controller.ppf3.delta_U", "2", lambda s: s.controller.ppf3.delta_U, 2.0),
    ("controller.u2_form", "remark4", lambda s: s.controller.u2_form, "remark4"),
    ("controller.m_s_nominal", "250", lambda s: s.controller.m_s_nominal, 250.0),
    ("road.n_z", "1e-3", lambda s: s.road.n_z, 1e-3),
    ("road.seed", "7", lambda s: s.road.seed, 7),
    ("disturbance.enabled", "true", lambda s: s.disturbance.enabled, True),
    ("disturbance.enabled", "off", lambda s: s.disturbance.enabled, False),
    ("duration", "10", lambda s: s.duration, 10.0),
    ("x0", "0.06,0,0,0", lambda s: s.x0, (0.06, 0.0, 0.0, 0.0)),
    ("y0", " -0.01, 0.5 ", lambda s: s.y0, (-0.01, 0.5)),
])
def test_with_overrides_converts_strings(key, text, getter, expected):
    """Command-line strings are converted to the field's type and replace
    the value; the original scenario is unchanged."""
    base = paper_scenario("random")
    new = base.with_overrides({key: text})
    value = getter(new)
    assert value == expected
    assert type(value) is type(expected)
    assert getter(base) != expected or key == "disturbance.enabled"


def test_with_overrides_non_strings_and_several_keys():
    """Typed values pass through; several keys apply together."""
    new = paper_scenario("bump").with_overrides(
        {"plant.m_s": 250, "road.height": 0.05, "x0": (0.01, 0, 0, 0),
         "controller.m_s_nominal": None})
    assert new.plant.m_s == 250 and new.road.height == 0.05
    assert new.x0 == (0.01, 0.0, 0.0, 0.0)
    assert new.controller.m_s_nominal is None
    np.testing.assert_allclose(new.theta_nominal, 1 / 250)


def test_with_overrides_nominal_mass_none_string():
    """'none' resets the controller's nominal mass to the plant's."""
    scn = paper_scenario("random").with_overrides({"controller.m_s_nominal": "240"})
    back = scn.with_overrides({"controller.m_s_nominal": "None"})
    assert back.controller.m_s_nominal is None
    np.testing.assert_allclose(scn.theta_nominal, 1 / 240)


def test_with_overrides_grouped_fields_change_together():
    """Keys of one dataclass are applied together: raising rho_inf above the
    old rho0 is valid when rho0 is raised in the same call, and the pair is
    still validated as a whole."""
    scn = paper_scenario("random")                 # ppf1: rho0 1e-3, rho_inf 1e-4
    new = scn.with_overrides({"controller.ppf1.rho_inf": "0.01",
                              "controller.ppf1.rho0": "0.02"})
    assert (new.controller.ppf1.rho0, new.controller.ppf1.rho_inf) == (0.02, 0.01)
    assert new.controller.ppf1.l == 17.0 and new.controller.ppf2 == scn.controller.ppf2
    with pytest.raises(ValueError, match=_names("controller.ppf1", "rho0")):
        scn.with_overrides({"controller.ppf1.rho_inf": "0.01"})


def test_with_overrides_unknown_key_lists_valid_keys():
    """An unknown key is refused and the message lists the valid keys."""
    scn = paper_scenario("random")
    with pytest.raises(ValueError, match="unknown parameter 'plant.mass'") as exc:
        scn.with_overrides({"plant.mass": "250"})
    msg = str(exc.value)
    for key in ("plant.m_s", "controller.ppf1.rho0", "road.n_z", "duration", "x0"):
        assert key in msg


def test_keys_are_the_leaf_fields():
    """keys() lists leaves only: no nested dataclass, no 'name', no 'owner'."""
    keys = paper_scenario("random").keys()
    assert "plant.m_s" in keys and "controller.ppf2.lower_l" in keys
    assert "controller.ppf1" not in keys and "name" not in keys
    assert not any(k.endswith(".owner") for k in keys)
    assert len(keys) == len(set(keys))


def test_with_overrides_float_field_holding_int():
    """duration is a float field; a fractional string must be accepted even if
    the current value happens to be the int 10."""
    scn = paper_scenario("random", duration=10)
    assert scn.with_overrides({"duration": "2.5"}).duration == 2.5


@pytest.mark.parametrize("key, text", [
    ("plant.m_s", "abc"), ("duration", "ten"), ("road.seed", "1.5"),
    ("x0", "0.06,a,0,0"), ("disturbance.enabled", "maybe"),
    ("controller.m_s_nominal", "heavy"),
])
def test_with_overrides_bad_string_names_key(key, text):
    """A string that is not of the field's type is reported with its key."""
    with pytest.raises(ValueError, match=re.escape(f"{key} = {text!r}")):
        paper_scenario("random").with_overrides({key: text})


@pytest.mark.parametrize("key, text, field", [
    ("plant.m_s", "-1", "plant.m_s"),
    ("controller.ppf1.rho0", "1e-5", "controller.ppf1.rho0"),
    ("controller.ppf2.l", "-1", "controller.ppf2.l"),
    ("road.noise", "pink", "road.noise"),
    ("x0", "0.06,0,0", "scenario.x0"),
    ("y0", "0.5,0", "scenario.y0"),
    ("duration", "0", "scenario.duration"),
])
def test_with_overrides_rule_violation_names_field(key, text, field):
    """A well-typed value that breaks a rule is caught by the field's own
    validation (the funnel keeps its dotted owner name after replacement)."""
    with pytest.raises(ValueError, match=re.escape(f"{field} = ")):
        paper_scenario("random").with_overrides({key: text})


# --------------------------------------------------------------------------
# The paper's presets (Sec. 4)
# --------------------------------------------------------------------------
def _funnel_values(f):
    return (f.rho0, f.rho_inf, f.l, f.delta_L, f.delta_U) + f.lower()


def test_paper_scenario_random():
    """Sec. 4.1: k = (0.01, 0.083, 0.834), all deltas 1,
    rho1 = (0.001-0.0001)e^-17t + 0.0001, rho2 = (0.55-0.1)e^-15t + 0.1,
    rho3 = (1.1-0.95)e^-12t + 0.95, zero initial state, 50 s, eq. (56) values."""
    scn = paper_scenario("random")
    c = scn.controller
    assert (c.k1, c.k2, c.k3) == (0.01, 0.083, 0.834)
    assert _funnel_values(c.ppf1) == (0.001, 0.0001, 17.0, 1, 1, 0.001, 0.0001, 17.0)
    assert _funnel_values(c.ppf2) == (0.55, 0.1, 15.0, 1, 1, 0.55, 0.1, 15.0)
    assert _funnel_values(c.ppf3) == (1.1, 0.95, 12.0, 1, 1, 1.1, 0.95, 12.0)
    assert not any(f.asymmetric for f in c.ppfs())
    assert scn.x0 == (0.0,) * 4 and scn.y0 == (0.0, 0.0)
    assert scn.duration == 50.0
    r = scn.road
    assert isinstance(r, RandomRoad)
    assert (r.n_z, r.n0, r.G_z_n0) == (0.0001, 0.1, 256e-6)
    assert r.speed_kmh == 100.0
    np.testing.assert_allclose(r.speed, 100 / 3.6)
    assert not scn.disturbance.enabled


@pytest.mark.parametrize("speed", [20.0, 40.0, 60.0, 100.0])
def test_paper_scenario_random_speeds(speed):
    """Table 3's four speeds, converted to m/s for eq. (56)."""
    r = paper_scenario("random", speed_kmh=speed).road
    assert r.speed_kmh == speed
    np.testing.assert_allclose(r.speed, speed * KMH, rtol=1e-15)
    np.testing.assert_allclose(r.speed, speed / 3.6, rtol=1e-15)


@pytest.mark.parametrize("name, rate", [("bump", 8.0), ("sine", 7.0)])
def test_paper_scenario_bump_sine(name, rate):
    """Sec. 4.2/4.3: k = (3, 0.033, 4.167), rhoU1 = (0.1-0.0001)e^-lt + 0.0001
    with l = 8 (bump) or 7 (sine), constant rhoL1 = 0.0001,
    rho2 = (1-0.01)e^-5t + 0.01, rho3 = (12.5-0.5)e^-t + 0.5,
    x0 = [0.06, 0, 0, 0], y0 = [0, 0]."""
    scn = paper_scenario(name)
    c = scn.controller
    assert (c.k1, c.k2, c.k3) == (3.0, 0.033, 4.167)
    assert c.ppf1.asymmetric
    assert c.ppf1.upper() == (0.1, 0.0001, rate)
    # a constant lower function: rho0 = rho_inf = 0.0001 (l irrelevant)
    lo0, loinf, _ = c.ppf1.lower()
    assert lo0 == loinf == 0.0001
    assert (c.ppf1.delta_L, c.ppf1.delta_U) == (1, 1)
    assert _funnel_values(c.ppf2) == (1.0, 0.01, 5.0, 1, 1, 1.0, 0.01, 5.0)
    assert _funnel_values(c.ppf3) == (12.5, 0.5, 1.0, 1, 1, 12.5, 0.5, 1.0)
    assert scn.x0 == (0.06, 0.0, 0.0, 0.0) and scn.y0 == (0.0, 0.0)
    assert scn.name == name


def test_paper_scenario_bump_road():
    """Sec. 4.2: alpha = 0.1 m, l = 5 m, V = 40 km/h, eq. (58) divisor 4."""
    r = paper_scenario("bump").road
    assert isinstance(r, BumpRoad)
    assert (r.height, r.length, r.speed_kmh, r.amplitude_divisor) == (0.1, 5.0, 40.0, 4.0)
    np.testing.assert_allclose(r.speed, 40 / 3.6)


def test_paper_scenario_sine_road():
    """Sec. 4.3: z_r = 0.025 sin(2 pi t)."""
    r = paper_scenario("sine").road
    assert isinstance(r, SineRoad)
    assert (r.amplitude, r.frequency) == (0.025, 1.0)


def test_paper_scenario_uses_table1_and_table2():
    """Every preset runs on the corrected Table 1 and on Table 2."""
    for name in ("random", "bump", "sine"):
        scn = paper_scenario(name)
        assert scn.plant == SuspensionParams()
        assert scn.reference == BioinspiredParams()
        p = scn.plant
        assert (p.m_s, p.m_u, p.k_s1, p.k_s2, p.k_s3) == (240.0, 23.61, 15394.0,
                                                          -73696.0, 3170400.0)
        assert (p.k_t, p.c_s1, p.c_s2, p.c_t) == (181818.88, 1385.4, 524.28, 13.8)
        r = scn.reference
        assert (r.M, r.k_v, r.k_h, r.L1, r.L2, r.mu1, r.mu2) == (
            240.0, 250.0, 500.0, 0.1, 0.2, 1.0, 0.155)
        assert r.theta1 == math.pi / 6


def test_paper_scenario_unknown_name():
    """An unknown preset name is refused with the list of valid ones."""
    with pytest.raises(ValueError, match=r"scenario = 'bumpy'.*'random'"):
        paper_scenario("bumpy")


def test_paper_scenario_extra_fields():
    """Extra Scenario fields pass through to the preset."""
    scn = paper_scenario("random", disturbance=Disturbance(enabled=True),
                         duration=5.0)
    assert scn.disturbance.enabled and scn.duration == 5.0
    assert scn.controller.k1 == 0.01
