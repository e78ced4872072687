"""`export-c`: the exported C detector decides bit for bit like the Python core.

The C source is generated from the packaged thresholds, built with gcc
(``-O2 -fno-fast-math -ffp-contract=off``) as a shared library and driven with
ctypes.  For every recording, the transitions (sample index, source, target,
leg, feature, and the exact stamp, value and threshold), the mode and the
staleness at every sample, the counters and what was learnt about the wearer
must be identical to the Python ``Detector.update``.
"""
import dataclasses
import itertools
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import transition_detector.detector as detector_module
from transition_detector import Detector, Mode, faults, sources, synth
from transition_detector.bagio import bag_to_recording, read_bag
from transition_detector.config import load_config
from transition_detector.export_c import (CDetector, FEATURE_IDS, LEG_IDS, bench, compile_shared, export_c,
                                          load_library)

BAG = Path(__file__).resolve().parents[1] / "bags" / "demo"

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    c_path, _ = export_c(None, tmp_path_factory.mktemp("export_c"))
    return load_library(compile_shared(c_path))


@pytest.fixture(scope="module")
def demo():
    return synth.simulate(subject=synth.Subject(name="demo", rate_hz=200.0), seed=7)


def _bits(x: float) -> str:
    return float(x).hex() if x == x else "nan"


DEAD = []  # per _python run: did an insole go dead (the thigh-only event path)?
FLAGGED = []  # per _python run: did a heel strike show the other insole dead (no flight phase)?


def _python(rows, det: Detector):
    det.reset()
    trs, mode, stale = [], [], []
    dead = False
    for i, row in enumerate(rows):
        tr = det.update(*row)
        if tr is not None:
            trs.append((i, int(tr.source), int(tr.target), LEG_IDS[tr.leg], FEATURE_IDS[tr.feature],
                        _bits(tr.t_s), _bits(tr.value), _bits(tr.threshold)))
        mode.append(int(det.mode))
        stale.append(det.stale)
        dead = dead or det._left.dead or det._right.dead
    DEAD.append(dead)
    FLAGGED.append(det._left.t_flag > -np.inf or det._right.t_flag > -np.inf)
    counters = [det.samples, det.gaps, det.transitions, det.decisions, *det.rejected.values(),
                *det.fault_counts.values()]
    learnt = [_bits(x) for x in (*det.standing_angles(), *det.seated_angles(), det.adaptation_scale, det.icf_scale)]
    return trs, np.array(mode, dtype=np.int8), np.array(stale), counters, learnt


def _c(rows, cd: CDetector):
    cd.reset()
    cols = np.array(rows, dtype=np.float64).reshape(-1, 5).T
    out, mode, stale = cd.run(*cols)
    trs = [(i, s, t, leg, f, _bits(ts), _bits(v), _bits(thr)) for i, s, t, ts, leg, f, v, thr in out]
    return trs, mode, stale, cd.counters(), [_bits(x) for x in cd.learnt()]


def _assert_same(rows, det: Detector, cd: CDetector, what: str) -> list:
    p = _python(rows, det)
    c = _c(rows, cd)
    key = lambda trs: [tr[:5] for tr in trs]  # noqa: E731
    assert key(c[0]) == key(p[0]), f"{what}: transitions (index, source, target, leg, feature) differ"
    assert c[0] == p[0], f"{what}: a transition's stamp, value or threshold differs in its bits"
    bad = np.flatnonzero(c[1] != p[1])
    assert not len(bad), f"{what}: mode differs at {len(bad)} samples, first {bad[:5]}"
    bad = np.flatnonzero(c[2] != p[2])
    assert not len(bad), f"{what}: stale differs at {len(bad)} samples, first {bad[:5]}"
    assert c[3] == p[3], f"{what}: counters (samples, gaps, transitions, decisions, rejects, faults) differ"
    assert c[4] == p[4], f"{what}: learnt standing/seated angles or adaptation / ICF scale differ"
    return p[0]


def _rows(rec) -> list:
    return list(rec.rows())


# -- the export itself ---------------------------------------------------------------------
def test_export_writes_one_c99_source_and_header_without_allocation_or_libm(tmp_path):
    c_path, h_path = export_c(None, tmp_path / "out")
    assert (c_path.name, h_path.name) == ("td_detector.c", "td_detector.h")
    src, hdr = c_path.read_text(), h_path.read_text()
    for api in ("void td_init(td_state *s)", "void td_reset(td_state *s)", "int td_update(td_state *s, double t",
                "int td_mode(const td_state *s)", "int td_stale(const td_state *s)"):
        assert api in hdr
    for word in ("malloc", "calloc", "realloc", "free(", "printf"):
        assert word not in src
    # the packaged cuts are baked in exactly
    cfg = load_config(None)
    for c in cfg.classifiers.values():
        for lo, hi in c.intervals:
            for v in (lo, hi):
                if math.isfinite(v):
                    assert v.hex() in src
    # strict C99 and no libm: the object links against nothing (math functions would be undefined symbols)
    obj = tmp_path / "td.o"
    subprocess.run(["gcc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2", "-fno-fast-math",
                    "-ffp-contract=off", "-c", "-o", str(obj), str(c_path)], check=True)
    if shutil.which("nm"):
        undefined = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout.split()
        # gcc may turn the insertion loop into memmove (libc, not libm); nothing else is called
        assert set(undefined) - {"U", "memmove", "memcpy", "memset"} == set(), undefined


# -- the golden bag and the synthetic population --------------------------------------------
def test_golden_bag_gives_the_same_transitions_at_the_same_samples(lib):
    rec = bag_to_recording(read_bag(BAG))
    rows = _rows(rec)
    trs = _assert_same(rows, Detector.from_yaml(), CDetector(lib), "golden bag")
    assert len(trs) == len(rec.changes()) == 8
    # the per-sample C API through ctypes gives the same as the batch loop
    cd = CDetector(lib)
    got = []
    for i, row in enumerate(rows):
        tr = cd.update(*row)
        if tr is not None:
            got.append((i, tr[0], tr[1], tr[3], tr[4], _bits(tr[2]), _bits(tr[5]), _bits(tr[6])))
    assert got == trs


@pytest.mark.parametrize("i", range(4))
def test_synthetic_population_subject_gives_the_same_transitions(lib, i):
    rec = list(sources.synthetic_population(4, seed=4242))[i]
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), rec.name)
    assert len(trs) >= 6


def test_walking_off_the_stairs_as_the_stance_foot_leaves_is_the_same(lib):
    rec = list(sources.synthetic_population(5, seed=1000))[4]  # its other foot leaves 30 ms before the heel strike
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), rec.name)
    assert (int(Mode.STAIR_DESCENT), int(Mode.WALK), FEATURE_IDS["contra_hs"]) in {(t[1], t[2], t[4]) for t in trs}


def test_an_insole_sticking_while_a_descent_waits_is_the_same(lib):
    rec = list(sources.synthetic_population(1, seed=5000))[0]
    bad = faults.stuck_insole(rec, "left", 32.9, 35.9)  # just after the right heel strike that meets W->SD
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), "stuck while a W->SD waits")
    assert any(t[2] == int(Mode.STAIR_DESCENT) and 32.85 < float.fromhex(t[5]) < 33.45 for t in trs)


@pytest.mark.parametrize("course", ["stand:3,sit:5,stand:2,walk:4,stand:2", "sit:5,stand:2,walk:4,stand:2"])
def test_a_stand_up_at_seat_off_is_the_same(lib, course):
    """The feet taking the weight off the seat (against the standing load, or the seated one before any
    standing): the same sample, value and cut."""
    rec = synth.simulate(course, synth.Subject(name="m", rate_hz=200.0, rise_momentum_s=0.5), seed=3)
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), course)
    assert FEATURE_IDS["foot_load"] in {t[4] for t in trs}


def test_demo_course_gives_the_same_transitions(lib, demo):
    trs = _assert_same(_rows(demo), Detector.from_yaml(), CDetector(lib), "demo")
    assert {(t[1], t[2]) for t in trs} >= {(1, 0), (0, 1), (1, 2), (2, 1), (1, 3), (3, 1)}


@pytest.mark.parametrize("kind", faults.SCENARIOS)
def test_injected_faults_give_the_same_transitions(lib, demo, kind):
    subject = next(iter(sources.synthetic_population(1, seed=4242)))
    features, flagged = set(), False
    for seed, rec in ((3, demo), (11, subject), (3, subject)):
        trs = _assert_same(_rows(faults.inject(rec, kind, seed=seed)), Detector.from_yaml(), CDetector(lib),
                           f"{kind} on {rec.name}")
        features |= {t[4] for t in trs}
        flagged = flagged or FLAGGED[-1]
        if "insole" in kind:
            assert DEAD[-1], "the dead-insole path was not reached"
    if "insole" in kind:  # the descent's toe-off exit, which still works with one insole dead
        assert FEATURE_IDS["to_angle"] in features
    if kind == "zero_insole":
        assert flagged, "no heel strike showed the other insole dead"


def _stop_on_stairs(rec, mode: Mode, hold_s: float = 1.5, left_deg: float = 5.0) -> list:
    """The recording with the wearer stopping in double support in the middle of the first
    stretch detected as ``mode``: the thighs move to ``left_deg`` / 5 deg in 0.5 s (a smooth ramp: a thigh cannot stop
    dead, and readings that repeat after a thigh moved fast are held ones), hold still for ``hold_s``
    and move back; quiet standing ends the stair mode."""
    rows = _rows(rec)
    det = Detector.from_yaml()
    spans, start = [], None
    for i, row in enumerate(rows):
        det.update(*row)
        if det.mode is mode and start is None:
            start = i
        elif det.mode is not mode and start is not None:
            spans.append((start, i))
            start = None
    a, b = spans[0]
    det.reset()
    for i, row in enumerate(rows):
        det.update(*row)
        if i >= (a + b) // 2 and all(det.contact()):
            break
    t, thl, thr, ll, lr = rows[i]
    dt = rows[i + 1][0] - t
    ramp, hold = int(0.5 / dt), int(hold_s / dt)
    pose = []
    for k in range(1, 2 * ramp + hold):
        w = 0.5 - 0.5 * math.cos(math.pi * min(k, ramp, 2 * ramp + hold - k) / ramp)  # 0 -> 1, hold, 1 -> 0
        pose.append((t + k * dt, thl + w * (left_deg - thl), thr + w * (5.0 - thr), ll, lr))
    tail = [(r[0] + len(pose) * dt, *r[1:]) for r in rows[i + 1:]]
    return rows[: i + 1] + pose + tail


@pytest.mark.parametrize("left_deg", [5.0, 22.0])  # upright (0.2 s), and still with a thigh flexed (0.5 s)
@pytest.mark.parametrize("mode", [Mode.STAIR_ASCENT, Mode.STAIR_DESCENT])
def test_quiet_standing_on_stairs_ends_the_stair_mode_the_same(lib, demo, mode, left_deg):
    trs = _assert_same(_stop_on_stairs(demo, mode, left_deg=left_deg), Detector.from_yaml(), CDetector(lib),
                       f"stop in {mode.label}")
    ends = [t for t in trs if (t[1], t[2], t[4]) == (int(mode), int(Mode.WALK), FEATURE_IDS["standing_s"])]
    assert ends and (ends[0][7] == _bits(0.2)) == (left_deg == 5.0)  # the cut: the upright hold or standing_hold_s


def _hostile(rec, seed: int) -> list:
    """The demo with bad samples of every kind the core rejects, clock steps, gaps,
    persistent spikes and a stretch of random sensor noise at a jittered rate."""
    rng = np.random.default_rng(seed)
    src = [list(r) for r in rec.rows()]
    out: list = []
    shift, spike_left, i = 0.0, 0, 0
    while i < len(src):
        t, a, b, ll, lr = src[i]
        t += shift
        if spike_left:
            a += 40.0
            spike_left -= 1
        u = rng.random()
        last = out[-1][0] if out else t
        if u < 0.004:
            out.append([t, math.nan, b, ll, lr])
        elif u < 0.006:
            out.append([t, a, math.inf, ll, lr])
        elif u < 0.008:
            out.append([t, 200.0, b, ll, lr])
        elif u < 0.010:
            out.append([t, a, b, -10.0, lr] if u < 0.009 else [t, a, b, ll, -40.0])  # a zero offset: read as 0 N
        elif u < 0.012:
            ll = -3.0  # sensor offset: read as 0 N
        elif u < 0.014:
            out.append([last, a, b, ll, lr])  # repeated stamp
        elif u < 0.015:
            out.append([last + 1e-7, a, b, ll, lr])  # too close
        elif u < 0.016:
            out.append([t - 0.05, a, b, ll, lr])  # a stamp from the past
        elif u < 0.017:
            out.append([t + 20.0, a, b, ll, lr])  # one stamp far ahead
        elif u < 0.0175:
            shift += 30.0  # the clock steps forward and stays
        elif u < 0.0180:
            shift -= 5.0  # ... or back
        elif u < 0.0185:
            i += int(rng.integers(30, 120))  # a gap: restart, posture mode
            continue
        elif u < 0.0190:
            spike_left = int(rng.integers(2, 30))  # a jump that may persist: a new level
        elif u < 0.0195:
            out.append([math.nan if u < 0.01925 else math.inf, a, b, ll, lr])
        elif u < 0.0200:
            out.append([t, 0.0, 0.0, 0.0, 0.0])  # a lost reading filled with zeros
        elif u < 0.0203 and out:
            held = out[-1][1:]  # a bridge holding the last reading for 0.2-0.4 s
            for k in range(int(rng.integers(40, 80))):
                out.append([t + 0.005 * k, *held])
            shift += 0.005 * k + 0.005
            i += 1
            continue
        out.append([t, a, b, ll, lr])
        i += 1
    t = out[-1][0]
    for _ in range(3000):  # noise: random thighs and loads, jittered sample times
        t += float(rng.uniform(0.001, 0.02))
        out.append([t, float(rng.uniform(-40, 110)), float(rng.uniform(-40, 110)),
                    float(rng.choice([0.0, rng.uniform(0, 900)])), float(rng.choice([0.0, rng.uniform(0, 900)]))])
    return out


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_bad_samples_clock_jumps_gaps_and_spikes_are_handled_the_same(lib, demo, seed):
    rows = _hostile(demo, seed)
    _assert_same(rows, Detector.from_yaml(), CDetector(lib), f"hostile stream {seed}")
    det = Detector.from_yaml()
    _python(rows, det)
    # the stream did reach every path that C can receive (a ctypes double is always a number)
    assert all(v > 0 for k, v in det.rejected.items() if k != "not_numeric"), det.rejected
    assert det.fault_counts["clock_jump"] > 0 and det.gaps > 0
    assert det.fault_counts["insole_left_negative"] > 0 and det.fault_counts["insole_right_negative"] > 0


def test_adaptation_halving_its_sorted_lists_is_the_same(lib, monkeypatch):
    """A long, misaligned wearer: more than 2 * 256 level strides, so the sorted
    lists are halved (del[::2]) on the way, and the cuts shrink."""
    real = detector_module.insort
    n = [0]

    def counting(a, x):
        n[0] += 1
        real(a, x)

    monkeypatch.setattr(detector_module, "insort", counting)
    rec = next(iter(sources.synthetic_population(1, seed=99, rom_range=(0.6, 0.7), warmup_steps=2000,
                                                 rate_hz=100.0)))
    det = Detector.from_yaml()
    _assert_same(_rows(rec), det, CDetector(lib), "long misaligned wearer")
    assert n[0] / 3 > 2 * 256 + 1 and len(det._strides) <= 2 * 256
    assert det.adaptation_scale < 0.8


def test_another_thresholds_file_with_multi_interval_cuts_and_other_options(tmp_path, demo):
    import yaml

    data = yaml.safe_load((Path(load_config(None).source)).read_text())
    data.pop("training", None)
    for c in data["classifiers"].values():
        c.pop("model", None), c.pop("sha256", None)
        for g in c.get("gates", []):
            g.pop("model", None), g.pop("sha256", None)
    data["classifiers"]["walk_to_stair_ascent"]["intervals"] = [[30.0, 31.0], [44.0, 200.0]]
    data["classifiers"]["stair_descent_to_walk"]["intervals"] = [[-math.inf, 5.0], [6.0, 10.5]]
    data["classifiers"]["sit_to_walk"]["intervals"] = [[-math.inf, math.inf]]
    data["detector"].update(standing_reference=0.0, level_contra_deg=-60.0, stand_rise_deg=0.0, adapt_min_strides=5.0,
                            one_step_rule=0.0, standing_ends_stairs=0.0, sit_boundary_deg=40.0,
                            descent_icf2_exit=1.0)  # the paper's SD->W, exported as well
    path = tmp_path / "alt.yaml"
    path.write_text(yaml.safe_dump(data))
    c_path, _ = export_c(path, tmp_path / "c", name="alt_detector")
    alt = load_library(compile_shared(c_path))
    cfg = load_config(path)
    subject = next(iter(sources.synthetic_population(1, seed=4242)))
    for rec in (demo, subject, faults.inject(demo, "dropout", seed=5)):
        _assert_same(_rows(rec), Detector(cfg), CDetector(alt), f"alt config on {rec.name}")
    # posture off: the given initial mode is kept; td_init_mode is Detector(initial_mode=...)
    data["detector"]["posture_mode"] = 0.0
    path.write_text(yaml.safe_dump(data))
    c_path, _ = export_c(path, tmp_path / "c2")
    cd = CDetector(load_library(compile_shared(c_path)))
    cd.lib.td_init_mode(cd.state, int(Mode.SIT))
    _assert_same(_rows(demo), Detector(load_config(path), initial_mode=Mode.SIT), cd, "posture off, initial sit")


def test_bench_reports_c_and_python_ns_per_step():
    r = bench(20_000, repeats=2)
    print(f"\nC {r['c_ns_per_step']:.1f} ns/step, Python {r['python_ns_per_step']:.0f} ns/step, "
          f"C via ctypes per call {r['c_via_ctypes_ns_per_step']:.0f} ns")
    assert r["c_ns_per_step"] > 0 and r["python_ns_per_step"] > 0


def test_main_writes_the_files_and_refuses_a_bad_thresholds_file(tmp_path, capsys):
    from transition_detector.export_c import main

    assert main(["--out", str(tmp_path / "o"), "--name", "det"]) == 0
    assert (tmp_path / "o" / "det.c").is_file() and (tmp_path / "o" / "det.h").is_file()
    bad = tmp_path / "bad.yaml"
    bad.write_text("detector: {velocity_tau_s: 99}\n")
    assert main(["--config", str(bad), "--out", str(tmp_path / "p")]) == 2
    assert "velocity_tau_s" in capsys.readouterr().err


def test_the_clock_step_tolerance_is_the_cores(tmp_path):
    from transition_detector.detector import CLOCK_BACK_S

    c_path, _ = export_c(None, tmp_path)
    assert f"#define TD_CLOCK_BACK_S {CLOCK_BACK_S!r} " in c_path.read_text()


def test_every_constant_the_c_source_names_as_the_cores_has_the_cores_value(tmp_path):
    """A ``#define TD_... value /* detector._NAME */`` carries the Python core's constant: a constant changed on one
    side only would keep most twin tests equal (only the cases near it differ)."""
    import re

    c_path, _ = export_c(None, tmp_path)
    found = re.findall(r"#define (TD_\w+) \(?(-?[0-9.e+]+)\)? /\* detector\.(\w+) \*/", c_path.read_text())
    assert len(found) >= 40
    for c_name, value, py_name in found:
        assert float(value) == float(getattr(detector_module, py_name)), (c_name, py_name)


def test_a_fast_level_swing_whose_stance_thigh_goes_back_fast_is_the_same(lib):
    from conftest import large_brisk_climber

    trs = _assert_same(_rows(large_brisk_climber()), Detector.from_yaml(), CDetector(lib), "fast level swing")
    assert [t[2] for t in trs].count(int(Mode.STAIR_ASCENT)) == 3  # (5 without the stance-speed rule)


def test_a_second_stair_swing_whose_stance_lifts_the_body_fast_is_the_same(lib):
    from conftest import fast_climber_with_a_low_first_stair_swing

    rec = fast_climber_with_a_low_first_stair_swing()
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), "fast stance on the first stair")
    assert [t[2] for t in trs].count(int(Mode.STAIR_ASCENT)) == 3


def test_a_sit_boundary_moved_with_the_standing_angle_is_the_same(lib):
    from conftest import camargo_trials, homed_high_larger_wearer
    from transition_detector.camargo import read_camargo

    trials = [p for p in camargo_trials() if "ccw_slow" in str(p)]
    if not trials:
        pytest.skip("../shared/data/camargo_gt21 not present")
    rec = homed_high_larger_wearer(read_camargo(trials[0]), 1.3, 10.0)
    assert _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), "encoders homed 10 deg high") == []


@pytest.mark.parametrize("seed", (4, 10))
def test_a_shallow_trailing_knee_beside_a_dead_insole_is_the_same(lib, seed):
    from conftest import shallow_trailing_knee_beside_a_zero_insole

    bad, _t_hs, _lead, _trail = shallow_trailing_knee_beside_a_zero_insole(seed)
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), "shallow trailing knee, dead insole")
    assert int(Mode.STAIR_DESCENT) in [t[2] for t in trs]


def test_a_late_heel_strike_beside_a_dead_swinging_thigh_is_the_same(lib):
    from conftest import late_contacts_beside_a_zero_insole

    _assert_same(_rows(late_contacts_beside_a_zero_insole()), Detector.from_yaml(), CDetector(lib), "late contacts, dead swinging thigh")


def test_a_step_to_wearer_is_left_to_quiet_standing_the_same(lib):
    from conftest import step_to_descent_rows

    trs = _assert_same(step_to_descent_rows(), Detector.from_yaml(), CDetector(lib), "step-to descent")
    ends = [t for t in trs if t[4] == FEATURE_IDS["standing_s"]]
    assert [t[7] for t in ends] == [_bits(0.2), _bits(1.5)]  # the stop, then a step-to wearer's quiet standing


def test_an_insole_stuck_mid_stance_is_named_at_the_other_heel_strike_the_same(lib):
    from conftest import stuck_mid_stance

    rec, left, _ = stuck_mid_stance()
    rows = [tuple(map(float, r)) for r in zip(rec.t_s, rec.thigh_left_deg, rec.thigh_right_deg, left,
                                              rec.load_right_n)]
    _assert_same(rows, Detector.from_yaml(), CDetector(lib), "stuck mid-stance")
    assert DEAD[-1]  # the thigh-only path ran


def test_an_insole_stuck_in_the_last_stair_stance_named_at_the_other_toe_off_is_the_same(lib):
    rec = next(itertools.islice(sources.synthetic_population(40, seed=5000), 26, None))
    bad = faults.stuck_insole(rec, "left", 33.84, 78.96)  # S5000-26 as robustness injects it
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), "stuck in the last stair stance")
    ends = [t for t in trs if t[2] == int(Mode.WALK) and 33.0 < float.fromhex(t[5]) < 36.0]
    assert [t[4] for t in ends] == [FEATURE_IDS["to_angle"]], ends


def test_a_descent_exit_inside_the_band_with_an_insole_dead_is_the_same(lib):
    rec = list(sources.synthetic_population(4, seed=1000))[3]
    bad = faults.zero_insole(rec, "right", 37.093, 86.549)  # S1000-03: exits at 44.572 s on ICF-2 8.2 deg
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), "a dead insole's exit inside the band")
    assert any(t[2] == int(Mode.WALK) and t[4] == FEATURE_IDS["icf2"] and 44.5 < float.fromhex(t[5]) < 44.6
               for t in trs), trs


@pytest.mark.parametrize("seed", range(2))
def test_an_insole_stuck_mid_swing_and_a_dead_one_after_the_stairs_are_the_same(lib, seed):
    from conftest import ascent_course, stuck_mid_swing_on_stairs

    rec = ascent_course(seed)
    trs = _assert_same(_rows(stuck_mid_swing_on_stairs(rec)), Detector.from_yaml(), CDetector(lib), "stuck mid-swing")
    assert [t[2] for t in trs] == [int(Mode.STAIR_ASCENT), int(Mode.WALK)]  # no early walk back at the fault
    t_walk = rec.t_s[np.flatnonzero(rec.mode == int(Mode.STAIR_ASCENT))[-1] + 1]
    features = set()
    for leg in ("left", "right"):
        trs = _assert_same(_rows(faults.zero_insole(rec, leg, t_walk - 4.0)), Detector.from_yaml(), CDetector(lib),
                           f"{leg} insole dead after the stairs")
        assert DEAD[-1]
        features |= {t[4] for t in trs}
    assert FEATURE_IDS["stance_min"] in features  # the live stance ended the ascent


def test_an_ascent_whose_level_step_is_seen_early_ends_the_same(lib):
    from conftest import ascent_course

    trs = _assert_same(_rows(faults.shift_contacts(ascent_course(4), -0.15)), Detector.from_yaml(), CDetector(lib),
                       "level step seen 150 ms early")
    assert [t[4] for t in trs] == [FEATURE_IDS["icf1"], FEATURE_IDS["stance_min"]]  # the double support ended it


def test_an_over_extended_stair_stance_is_the_same(lib):
    from conftest import over_extended_ascent

    trs = _assert_same(_rows(over_extended_ascent(1, 9.0)), Detector.from_yaml(), CDetector(lib),
                       "stair stances 9 deg further back")
    assert [t[2] for t in trs] == [int(Mode.STAIR_ASCENT), int(Mode.WALK)]  # the speed condition held the ascent


def test_a_low_stair_swing_caught_at_its_landing_is_the_same(lib):
    rec = synth.simulate("stand:2,walk:6,stairs_up:8,walk:6,stand:2",
                         synth.Subject(name="m", rate_hz=200.0, stair_peak_deg=46.0), seed=0)
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), "low stair swing")
    assert trs[0][4] == FEATURE_IDS["hs_angle"]  # the stair step at the heel strike found the ascent


def _with_detector(tmp_path, **detector):
    """(config, compiled library) of the shipped thresholds with these ``detector:`` parameters."""
    import yaml

    data = yaml.safe_load((Path(load_config(None).source)).read_text())
    data["detector"].update(detector)
    path = tmp_path / "with.yaml"
    path.write_text(yaml.safe_dump(data))
    c_path, _ = export_c(path, tmp_path / "with_c")
    return load_config(path), load_library(compile_shared(c_path))


def test_a_stair_step_after_an_exit_mid_flight_is_the_same(tmp_path):
    rec = list(sources.synthetic_population(20, 1000, rom_range=(0.5, 0.8)))[15]
    cfg, alt = _with_detector(tmp_path, adapt_min_strides=0.0)
    trs = _assert_same(_rows(rec), Detector(cfg), CDetector(alt), "misaligned, no warm-up, no adaptation")
    assert FEATURE_IDS["hs_angle"] in {t[4] for t in trs}


def test_a_misaligned_wearers_first_flight_read_at_the_early_icf_scale_is_the_same(lib):
    recs = list(sources.synthetic_population(20, 1000, rom_range=(0.5, 0.8)))
    trs = _assert_same(_rows(recs[15]), Detector.from_yaml(), CDetector(lib), "misaligned, no warm-up")
    first = [t for t in trs if t[2] == int(Mode.STAIR_ASCENT)][0]
    assert first[4] == FEATURE_IDS["icf1"]  # (hs_angle, a landing later, with the scale at 20 strides only)
    # S1000-04: a W->SD on ICF-2 at 11.7 s, 14 strides in (its value is ICF-2 over the early scale, 0.84)
    cut = _rows(recs[4])
    cut = [r for r in cut if r[0] < 12.0]
    det = Detector.from_yaml()
    trs = _assert_same(cut, det, CDetector(lib), "misaligned, W->SD in the early window")
    assert [t[2] for t in trs][-1:] == [int(Mode.STAIR_DESCENT)] and 0.8 < det.icf_scale < 0.9
    assert det.adaptation_scale == 1.0
    # ... and with its leading (right) insole reading zero from 10 s: the dead-lead descent at the left toe-off
    bad = [r for r in _rows(faults.zero_insole(recs[4], "right", 10.0, 20.0)) if r[0] < 12.0]
    det = Detector.from_yaml()
    trs = _assert_same(bad, det, CDetector(lib), "misaligned, dead-lead W->SD in the early window")
    assert [t[2] for t in trs][-1:] == [int(Mode.STAIR_DESCENT)] and "right insole dead" in det.mode_reason


def test_an_insole_dying_just_after_the_other_toe_off_is_named_the_same(lib):
    # S5000-05, its left insole zero 5 ms after the right toe-off of the first descent step: named 0.1 s after the
    # right heel strike (the feet left together but did not land together), W->SD at the right toe-off
    rec = list(sources.synthetic_population(6, 5000))[5]
    rows = [r for r in _rows(faults.zero_insole(rec, "left", 34.8705, float(rec.t_s[-1]))) if r[0] < 36.5]
    det = Detector.from_yaml()
    trs = _assert_same(rows, det, CDetector(lib), "zero insole just after the other toe-off")
    assert trs[-1][2] == int(Mode.STAIR_DESCENT) and 35.8 < rows[trs[-1][0]][0] < 36.0, trs[-1]
    assert "left insole dead" in det.mode_reason


def test_a_stand_up_on_one_foot_beside_a_zero_insole_is_the_same(lib):
    # S1000-00, its left insole zero through the sitting and the stand-up: seat-off on the right foot alone
    rec = list(sources.synthetic_population(1, 1000))[0]
    start = float(rec.t_s[np.flatnonzero(rec.mode == int(Mode.SIT))[0]]) + 2.0
    rows = [r for r in _rows(faults.zero_insole(rec, "left", start, 45.94)) if r[0] < 47.0]
    trs = _assert_same(rows, Detector.from_yaml(), CDetector(lib), "stand-up beside a zero insole")
    up = [t for t in trs if t[2] == int(Mode.WALK) and 42.0 < rows[t[0]][0] < 44.0]
    assert len(up) == 1 and up[0][4] == FEATURE_IDS["foot_load"] and up[0][3] == LEG_IDS["right"], up
    # ... the left insole named dead while walking, before the sitting (the right foot's own seated load)
    rows = [r for r in _rows(faults.zero_insole(rec, "left", start - 12.0, 45.94)) if r[0] < 47.0]
    trs = _assert_same(rows, Detector.from_yaml(), CDetector(lib), "stand-up beside an insole dead before sitting")
    assert [t[4] for t in trs if 42.0 < rows[t[0]][0] < 44.0] == [FEATURE_IDS["foot_load"]]
    # ... the right insole stuck at its seated reading instead; and a seat-off on one foot that the seated posture
    # does not take back (the thighs on the seat 0.9 s more, the feet reading under 60 % of the standing load)
    rows = [r for r in _rows(faults.stuck_insole(rec, "right", start, 45.94)) if r[0] < 47.0]
    trs = _assert_same(rows, Detector.from_yaml(), CDetector(lib), "stand-up beside a stuck insole")
    assert [t[4] for t in trs if 42.0 < rows[t[0]][0] < 44.0] == [FEATURE_IDS["foot_load"]]
    from conftest import seat_off_on_one_foot_then_thighs_on_the_seat

    trs = _assert_same(seat_off_on_one_foot_then_thighs_on_the_seat(), Detector.from_yaml(), CDetector(lib),
                       "one-foot seat-off held")
    assert [t[4] for t in trs] == [FEATURE_IDS["icf3"], FEATURE_IDS["foot_load"]]


def test_upright_stops_with_trembling_thighs_are_the_same(lib):
    from conftest import step_to_descent_rows

    rows = [(t, thl + 0.9 * math.sin(20.0 * math.pi * t), thr - 0.9 * math.sin(20.0 * math.pi * t), ll, lr)
            for t, thl, thr, ll, lr in step_to_descent_rows()]  # the thigh rate swings +-35 deg/s on each pause
    trs = _assert_same(rows, Detector.from_yaml(), CDetector(lib), "step-to pauses, 10 Hz tremble")
    assert FEATURE_IDS["standing_s"] in {t[4] for t in trs}  # a pause read as standing upright


def test_a_swing_crossing_the_sit_boundary_beside_a_dead_insole_is_the_same(lib):
    from conftest import ascent_course

    rec = ascent_course(4)
    t_sa = rec.t_s[np.flatnonzero(rec.mode == int(Mode.STAIR_ASCENT))[0]]
    trs = _assert_same(_rows(faults.zero_insole(rec, "left", t_sa - 1.5)), Detector.from_yaml(), CDetector(lib),
                       "swing across the sit boundary, other insole dead")
    assert [t[2] for t in trs] == [int(Mode.STAIR_ASCENT), int(Mode.WALK)]  # no W->S at the first stair swing


def test_an_insole_that_reads_again_as_its_foot_lands_off_the_stairs_is_the_same(lib):
    from conftest import revive_at_landing

    rec = synth.simulate("stand:2,walk:6,stairs_down:8,walk:6,stand:2", synth.Subject(name="d", rate_hz=200.0), seed=0)
    trs = _assert_same(_rows(revive_at_landing(rec, "left")), Detector.from_yaml(), CDetector(lib),
                       "insole reads again at the landing off the stairs")
    assert FEATURE_IDS["to_angle"] in {t[4] for t in trs}


def test_a_sit_down_whose_second_thigh_follows_late_is_the_same(lib):
    from conftest import late_following_sit

    r, _ = late_following_sit(0, 0.5)
    trs = _assert_same(_rows(r), Detector.from_yaml(), CDetector(lib), "a sit-down whose second thigh follows late")
    assert [t[2] for t in trs] == [int(Mode.SIT), int(Mode.WALK)]


def test_a_stopping_step_on_a_constant_kinematic_load_is_the_same(lib):
    from conftest import camargo_trials, larger_wearer
    from transition_detector.camargo import read_camargo

    trials = [p for p in camargo_trials() if "cw_slow" in str(p) and "ccw" not in str(p)]
    if not trials:
        pytest.skip("../shared/data/camargo_gt21 not present")
    rec = read_camargo(trials[0])  # test_camargo's larger wearer: range of motion x 1.3, contacts +50 ms
    big = larger_wearer(rec, 1.3, 4.25, 7.30)
    trs = _assert_same(_rows(faults.shift_contacts(big, 0.05)), Detector.from_yaml(), CDetector(lib), "kinematic")
    assert trs == []


@pytest.mark.parametrize("kind", ("cross", "lean_back", "asym"))
def test_what_a_seated_wearer_does_is_the_same(lib, kind):
    from conftest import seated_activity

    rec, up = seated_activity(kind, 0)
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), kind)
    assert [t[4] for t in trs if t[1] == int(Mode.SIT)] == [FEATURE_IDS["foot_load"]]


@pytest.mark.parametrize("given", [Mode.WALK, Mode.SIT])
def test_a_posture_held_after_a_mode_given_wrong_is_the_same(lib, given):
    from conftest import seated_activity

    rec, up = seated_activity("asym", 0)
    at = int(np.searchsorted(rec.t_s, up - 6.0 if given is Mode.WALK else up + 3.0))
    det, cd = Detector.from_yaml(), CDetector(lib)
    py, c = [], []
    for i, row in enumerate(rec.rows()):
        if i == at:
            det.set_mode(given)
            lib.td_set_mode(cd.state, int(given))
        tr = det.update(*row)
        if tr is not None:
            py.append((i, int(tr.source), int(tr.target), tr.feature, _bits(tr.value), _bits(tr.threshold)))
        tc = cd.update(*row)
        if tc is not None:
            c.append((i, tc[0], tc[1], {v: k for k, v in FEATURE_IDS.items()}[tc[4]], _bits(tc[5]), _bits(tc[6])))
    assert c == py
    assert any(i > at and f == "posture" for i, _, _, f, _, _ in py), py


@pytest.mark.parametrize("leg", ["left", "right"])
def test_an_insole_preloaded_then_taken_off_is_the_same(lib, leg):
    rec = synth.simulate("stand:2,walk:6,stairs_up:10,walk:4,stairs_down:10,walk:4,stand:2",
                         synth.Subject(name="pre"), seed=3)
    bad = faults.offset_insole(rec, leg, rec.t_s[0], rec.t_s[len(rec.t_s) // 2], 30.0)
    det = Detector.from_yaml()
    trs = _assert_same(_rows(bad), det, CDetector(lib), "preloaded insole")
    assert DEAD[-1] and len(trs) == 4


@pytest.mark.parametrize("sd", [15.0, 40.0])
def test_noisy_insoles_raising_their_heel_strike_bar_are_the_same(lib, sd):
    rec = synth.simulate("stand:2,walk:6,stairs_up:10,walk:4,stairs_down:10,walk:4,stand:2",
                         synth.Subject(name="noisy"), seed=3)
    rng = np.random.default_rng(5)
    noisy = dataclasses.replace(rec, load_left_n=rec.load_left_n + rng.normal(0.0, sd, len(rec)),
                                load_right_n=rec.load_right_n + rng.normal(0.0, sd, len(rec)))
    trs = _assert_same(_rows(noisy), Detector.from_yaml(), CDetector(lib), f"insoles with {sd:g} N of noise")
    assert len(trs) == 4


def test_a_seated_load_learnt_again_after_a_slow_sit_down_is_the_same(lib):
    from conftest import slow_sit_and_rise

    rows, _ = slow_sit_and_rise()
    trs = _assert_same(rows, Detector.from_yaml(), CDetector(lib), "slow sit-down, seat-off")
    assert [t[2] for t in trs] == [int(Mode.SIT), int(Mode.WALK)]


def test_a_foot_shifted_while_sitting_down_after_a_stop_is_the_same(lib):
    rec = synth.simulate("walk:6,stand:0.5,sit:6,walk:4", synth.Subject(name="s", stopping=True, initiation=True),
                         seed=4)
    ll = rec.load_left_n.copy()
    shifted = (rec.t_s >= 5.18) & (rec.t_s < 5.45)
    ll[shifted] = np.minimum(ll[shifted], 5.0)
    trs = _assert_same(_rows(dataclasses.replace(rec, load_left_n=ll)), Detector.from_yaml(), CDetector(lib),
                       "a foot shifted while sitting down")
    assert [t[2] for t in trs] == [int(Mode.SIT), int(Mode.WALK)]


def test_a_noisy_encoder_at_1_khz_with_spikes_is_the_same(lib):
    rec = synth.simulate(synth.DEMO_COURSE, synth.Subject(name="n", rate_hz=1000.0, noise_deg=1.0), seed=7)
    th = rec.thigh_right_deg.copy()
    th[np.arange(1500, len(th), 1997)] += 40.0
    trs = _assert_same(_rows(dataclasses.replace(rec, thigh_right_deg=th)), Detector.from_yaml(), CDetector(lib),
                       "noisy encoder at 1 kHz with spikes")
    assert len(trs) == 8


def test_a_zero_insole_from_the_start_and_a_missing_sample_are_the_same(lib):
    rec = list(sources.synthetic_population(2, seed=1000))[1]
    bad = faults.zero_insole(rec, "left", float(rec.t_s[0]), float(rec.t_s[-1]))
    rows = [r for i, r in enumerate(_rows(bad)) if i % 997 != 500]  # and a sample lost every ~5 s
    _assert_same(rows, Detector.from_yaml(), CDetector(lib), "zero from the start, samples lost")


@pytest.mark.parametrize("seed", range(3))
def test_a_stand_up_from_a_seated_start_is_the_same(lib, seed):
    rec = synth.simulate("sit:5,stand:2,walk:4,stand:2", synth.Subject(name="s", rate_hz=200.0, rise_momentum_s=0.45),
                         seed=seed)
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), "seated start")
    assert [t[4] for t in trs if t[1] == int(Mode.SIT)] == [FEATURE_IDS["foot_load"]]


def test_a_noisy_encoder_learning_the_standing_angle_is_the_same(lib):
    rec = synth.simulate("stand:3,walk:6,stand:3,sit:4,stand:3,walk:4",
                         synth.Subject(name="n", rate_hz=200.0, stand_angle_deg=-3.0, noise_deg=1.0), seed=0)
    det = Detector.from_yaml()
    _assert_same(_rows(rec), det, CDetector(lib), "noisy encoder, standing")
    assert abs(det.standing_angles()[0] + 3.0) < 0.5


def test_a_dead_insoles_noisy_swing_start_is_the_same(lib):
    from conftest import ascent_with_an_insole_zero

    bad = ascent_with_an_insole_zero(0, "left", 0.5)
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), "dead insole, noisy swing start")
    assert [t[2] for t in trs] == [int(Mode.STAIR_ASCENT), int(Mode.WALK)]


@pytest.mark.parametrize("sa_other", (5000.0, 60.0, 0.0))
def test_a_level_swing_peak_with_the_other_foot_off_is_the_same(tmp_path, sa_other):
    from conftest import camargo_trials, larger_wearer
    from transition_detector.camargo import read_camargo

    trials = [p for p in camargo_trials() if "cw_fast" in str(p) and "ccw" not in str(p)]
    if not trials:
        pytest.skip("../shared/data/camargo_gt21 not present")
    rec = read_camargo(trials[0])
    big = larger_wearer(rec, 1.3, 5.0, 5.0)
    from transition_detector.export_c import generate

    cfg = load_config(None, {"ascent_other_max_dps": sa_other})
    src, hdr = generate(cfg, "td_detector")
    (tmp_path / "td_detector.h").write_text(hdr)
    c_path = tmp_path / "td_detector.c"
    c_path.write_text(src)
    trs = _assert_same(_rows(big), Detector(cfg), CDetector(load_library(compile_shared(c_path))), "other foot off")
    # off: two W->SA / SA->W pairs; on, the one swing with the other foot down has its stance thigh going back at
    # 215 deg/s (Detector._SA_STANCE_BACK_DPS): none
    assert len(trs) == (4 if sa_other == 5000.0 else 0)


@pytest.mark.parametrize("leg", ["left", "right"])
def test_a_heel_strike_beside_a_dead_insole_whose_thigh_swings_is_the_same(lib, leg):
    from conftest import camargo_trials
    from transition_detector.camargo import read_camargo

    trials = [p for p in camargo_trials() if "ccw_fast" in str(p)]
    if not trials:
        pytest.skip("../shared/data/camargo_gt21 not present")
    late = faults.shift_contacts(read_camargo(trials[0]), 0.05)
    bad = faults.zero_insole(late, leg, late.t_s[0], late.t_s[-1])
    assert _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), f"{leg} insole dead, contacts late") == []
    # cw_normal, a longer right stride: a step off after 2.3 s of standing beside the dead insole
    from conftest import longer_right_stride

    (cw,) = [p for p in camargo_trials() if "cw_normal" in str(p) and "ccw" not in str(p)]
    longer = faults.shift_contacts(longer_right_stride(read_camargo(cw), 1.15), 0.05)
    bad = faults.zero_insole(longer, leg, longer.t_s[0], longer.t_s[-1])
    _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), f"{leg} insole dead, a step off after standing")
    # and a descent whose dead trailing thigh flexes slowly at the leading heel strike still reads it (S1000-01)
    import itertools

    rec = next(itertools.islice(sources.synthetic_population(2, seed=1000), 1, None))
    trs = _assert_same(_rows(faults.zero_insole(rec, leg, 15.7, 33.9)), Detector.from_yaml(), CDetector(lib),
                       f"{leg} insole dead through two descents")
    assert sum(t[2] == int(Mode.STAIR_DESCENT) for t in trs) == 2


@pytest.mark.parametrize("seed", (3, 6))
def test_a_noisy_ascent_whose_swing_starts_flexing_is_the_same(lib, seed):
    rec = synth.simulate("stand:2,walk:6,stairs_up:14,walk:6,stand:2",
                         synth.Subject(name="a", rate_hz=200.0, noise_deg=1.5), seed=seed)
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), "noisy ascent")
    assert [t[2] for t in trs] == [int(Mode.STAIR_ASCENT), int(Mode.WALK)]


@pytest.mark.parametrize("leg", ["left", "right"])
def test_a_descent_led_by_a_dead_insole_is_the_same(lib, leg):
    import itertools

    rec = next(itertools.islice(sources.synthetic_population(2, seed=1000), 1, None))  # S1000-01
    bad = faults.zero_insole(rec, leg, 15.7, 33.9)  # its two descents, each leg leading one
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), f"{leg} insole dead through two descents")
    assert any(t[2] == int(Mode.STAIR_DESCENT) and t[4] == FEATURE_IDS["icf2"] for t in trs)


def test_a_stand_up_beside_an_insole_zeroed_seated_is_the_same(lib):
    from conftest import stand_up_beside_an_insole_zeroed_seated

    trs = _assert_same(stand_up_beside_an_insole_zeroed_seated(), Detector.from_yaml(), CDetector(lib),
                       "stand-up beside an insole zeroed seated")
    assert [t[2] for t in trs] == [int(Mode.SIT), int(Mode.WALK)] and trs[1][4] == FEATURE_IDS["foot_load"]
    from conftest import one_foot_lifted_lean_back

    trs = _assert_same(one_foot_lifted_lean_back(), Detector.from_yaml(), CDetector(lib), "one foot lifted, lean back")
    assert [t[2] for t in trs] == [int(Mode.SIT)]


def test_a_slow_sit_down_led_by_one_thigh_is_the_same(lib):
    from conftest import slow_sit_led_by_left

    trs = _assert_same(slow_sit_led_by_left(0.25), Detector.from_yaml(), CDetector(lib), "a slow sit-down led by the left thigh")
    assert [t[2] for t in trs][:1] == [int(Mode.SIT)]


def test_a_seated_thigh_beside_a_dead_insole_is_the_same(lib):
    from conftest import late_following_sit

    rec, _ = late_following_sit(0, 0.5)
    bad = faults.zero_insole(rec, "right", 3.0, float(rec.t_s[-1]))
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), "a sit-down beside a dead insole")
    assert int(Mode.STAIR_ASCENT) not in [t[2] for t in trs]


@pytest.mark.parametrize("toe_off_deg", (None, 6.0))
def test_a_first_descent_step_whose_trailing_knee_bends_little_is_the_same(lib, toe_off_deg):
    from conftest import shallow_trailing_knee_descent

    rec, t_hs, t_to = shallow_trailing_knee_descent(3, toe_off_deg=toe_off_deg)
    trs = _assert_same(_rows(rec), Detector.from_yaml(), CDetector(lib), "trailing thigh under the contra_hs gate")
    sd = [t for t in trs if t[2] == int(Mode.STAIR_DESCENT)]
    at_to = abs(rec.t_s[sd[0][0]] - t_to) < 0.011
    assert len(sd) == 1 and at_to == (toe_off_deg is None)


@pytest.mark.parametrize("seed, leg", [(1, "right"), (8, "left")])
def test_a_dead_insoles_noisy_swing_peak_is_the_same(lib, seed, leg):
    from conftest import ascent_with_an_insole_zero

    bad = ascent_with_an_insole_zero(seed, leg, 1.5)
    trs = _assert_same(_rows(bad), Detector.from_yaml(), CDetector(lib), f"{leg} insole dead, a noisy ascent")
    assert [t[2] for t in trs] == [int(Mode.STAIR_ASCENT), int(Mode.WALK)]


@pytest.mark.parametrize("leg, what", [("right", "a slow walker's stance thigh beside a dead insole (no sit-down)"),
                                       ("left", "a slow swing under the quiet speed (no quiet standing)")])
def test_a_slow_walker_beside_a_dead_insole_is_the_same(lib, leg, what):
    from conftest import slow_walker_descent_with_an_insole_zero

    trs = _assert_same(_rows(slow_walker_descent_with_an_insole_zero(leg)), Detector.from_yaml(), CDetector(lib), what)
    assert [t[2] for t in trs] == [int(Mode.STAIR_DESCENT), int(Mode.WALK)]
