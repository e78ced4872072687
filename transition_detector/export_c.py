"""The detector as one C99 source and header, bit for bit (``transition-detector export-c``).

:func:`export_c` reads a thresholds YAML (``None`` = the packaged
``config/thresholds.yaml``) and writes ``<name>.c`` and ``<name>.h``: the
same per-leg events, filters, gates and four-state machine as
:class:`transition_detector.Detector` with the ``threshold`` back end, every
parameter and every classifier's intervals and gates baked in as constants.
The C code allocates nothing (the per-wearer adaptation's sorted lists are
fixed arrays of ``2 * 256 + 1`` doubles, the most Python ever holds before it
halves them), calls no libm function (``<math.h>`` only for ``INFINITY`` and
``NAN``), and does the same float64 operations in the same order and
association as the Python core, so compiled without fast-math and without FMA
contraction (``gcc -std=c99 -O2 -fno-fast-math -ffp-contract=off``) it
returns the same transitions at the same samples, with the same feature
values and thresholds, as the Python detector.

The C API (see the generated header)::

    td_state s;  td_transition tr;
    td_init(&s);                       /* once; td_init_mode(&s, TD_SIT) for a given initial mode */
    if (td_update(&s, t, thl, thr, ll, lr, &tr)) { /* tr.source -> tr.target, tr.leg, tr.feature ... */ }
    td_mode(&s); td_stale(&s); td_reset(&s);

``td_run`` feeds a whole array of samples (replays, benchmarks, tests).

Not exported: the ``model`` back end (scikit-learn), the event sink,
``mode_reason`` strings and the per-wearer YAML (the learnt angles and scale
are readable with ``td_learnt``; nothing in the C code reads a clock).

CLI (to be wired as ``transition-detector export-c``): ``python -m
transition_detector.export_c [--config thresholds.yaml] [--out DIR] [--name td_detector]``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import Sequence

from .config import ClassifierConfig, DetectorConfig, load_config
from .detector import adapt_early_strides
from .modes import TRANSITIONS, EventKind, Mode

__all__ = ["export_c", "generate", "compile_shared", "load_library", "CDetector", "bench", "main",
           "FEATURE_IDS", "LEG_IDS", "CFLAGS"]

#: ``td_transition.feature`` values.
FEATURE_IDS = {"icf1": 0, "icf2": 1, "icf3": 2, "contra_hs": 3, "hs_angle": 4, "posture": 5, "standing_s": 6,
               "to_angle": 7, "foot_load": 8, "stance_min": 9}
#: ``td_transition.leg`` values.
LEG_IDS = {"left": 0, "right": 1, "both": 2}
#: The flags the bit-for-bit claim holds for (no fast-math, no FMA contraction).
CFLAGS = ("-std=c99", "-O2", "-fno-fast-math", "-ffp-contract=off", "-Wall", "-Wextra", "-pedantic")

_MODE_C = {Mode.SIT: "TD_SIT", Mode.WALK: "TD_WALK", Mode.STAIR_ASCENT: "TD_STAIR_ASCENT",
           Mode.STAIR_DESCENT: "TD_STAIR_DESCENT"}
_BIT_C = {EventKind.MHF: "TD_MHF", EventKind.HS: "TD_HS", EventKind.CROSS: "TD_CROSS"}
_FEAT_C = {"icf1": "TD_F_ICF1", "icf2": "TD_F_ICF2", "icf3": "TD_F_ICF3", "contra_hs": "TD_F_CONTRA_HS",
           "hs_angle": "TD_F_HS_ANGLE"}
_SCALED = ("icf1", "icf2")  # detector._SCALED: the order of the adaptation's histories


def _d(x: float) -> str:
    """An exact C double literal (hex float), with the decimal value as a comment."""
    x = float(x)
    if x != x:
        return "NAN"
    if x == math.inf:
        return "INFINITY"
    if x == -math.inf:
        return "(-INFINITY)"
    return f"{x.hex()} /* {x!r} */" if x >= 0 else f"(-{(-x).hex()}) /* {x!r} */"


def _decider_expr(intervals: tuple[tuple[float, float], ...], var: str = "x") -> str:
    """The C form of :func:`classifiers.threshold_decider`, comparison for comparison."""
    if len(intervals) == 1:
        lo, hi = intervals[0]
        if hi == math.inf and lo == -math.inf:
            return f"{var} == {var}"
        if hi == math.inf:
            return f"{var} > {_d(lo)}"
        if lo == -math.inf:
            return f"{var} <= {_d(hi)}"
        return f"({_d(lo)} < {var} && {var} <= {_d(hi)})"
    return " || ".join(f"({_d(lo)} < {var} && {var} <= {_d(hi)})" for lo, hi in intervals)


def _nearest_body(cfg: ClassifierConfig) -> str:
    """C body of :meth:`ClassifierConfig.nearest_threshold` (``min`` keeps the first of equals)."""
    ends = [v for iv in cfg.intervals for v in iv if math.isfinite(v)]
    if not ends:
        return "    (void)x;\n    (void)td_abs;\n    return NAN;\n"
    lines = [f"    double best = {_d(ends[0])}, bd = td_abs({_d(ends[0])} - x){', d' if len(ends) > 1 else ''};\n"]
    for e in ends[1:]:
        lines.append(f"    d = td_abs({_d(e)} - x);\n    if (d < bd) {{ bd = d; best = {_d(e)}; }}\n")
    lines.append("    (void)bd;\n    return best;\n")
    return "".join(lines)


def _cname(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name)


def _rules(config: DetectorConfig) -> tuple[dict, dict, float]:
    """Per mode, [spec, classifier, gates] as Detector._build_rules binds them; the walking-side cuts; the W->SA
    cut less stair_hysteresis_deg (Detector._stair_near: a swing this high is no clear level one)."""
    ev = config.events
    rules: dict[Mode, list] = {m: [] for m in Mode}
    for spec in TRANSITIONS:
        cfg = config.classifiers[spec.name]
        gates = [(g.feature, g.intervals, False) for g in cfg.gates]  # (feature, intervals, only while both live)
        rules[spec.source].append([spec, cfg, gates])
    entry = {}
    for spec in TRANSITIONS:
        if spec.source is Mode.WALK and spec.target in (Mode.STAIR_ASCENT, Mode.STAIR_DESCENT):
            lo = config.classifiers[spec.name].intervals[0][0]
            entry[spec.target] = lo - ev.stair_hysteresis_deg if math.isfinite(lo) else math.inf
    for spec in TRANSITIONS:
        if spec.source in (Mode.STAIR_ASCENT, Mode.STAIR_DESCENT) and spec.target is Mode.WALK:
            hi = entry.get(spec.source, math.inf)
            for r in rules[spec.source]:
                if r[0].target is Mode.WALK and math.isfinite(hi):  # _at_most(hi): x <= hi; the descent's
                    r[2] = r[2] + [(spec.feature, ((-math.inf, hi),), spec.source is Mode.STAIR_DESCENT)]  # live
    walk_cuts: dict[str, float] = {}
    for spec in TRANSITIONS:
        if spec.source is Mode.WALK and spec.feature in _SCALED and not config.classifiers[spec.name].gates:
            lo = config.classifiers[spec.name].intervals[0][0]
            if math.isfinite(lo):
                walk_cuts[spec.feature] = lo
    return rules, walk_cuts, entry.get(Mode.STAIR_ASCENT, math.inf)


def _params(ev) -> str:
    """The event parameters as C constants (doubles bit for bit, flags and counts as macros)."""
    level = {
        Mode.STAIR_DESCENT: ev.level_contra_deg if ev.level_contra_deg > -60.0 else -math.inf,
        Mode.STAIR_ASCENT: ev.level_contra_ascent_deg if ev.level_contra_ascent_deg > -60.0 else -math.inf,
    }
    learn_ref = bool(ev.standing_reference)
    ref0 = ev.standing_default_deg if learn_ref else 0.0
    stair_hs = ev.ascent_hs_angle_deg if ev.ascent_hs_angle_deg < 90.0 else math.inf
    sa_other = ev.ascent_other_max_dps if ev.ascent_other_max_dps < 5000.0 else math.inf

    consts = [
        ("TAU", ev.velocity_tau_s), ("MAX_GAP", ev.max_gap_s), ("RESYNC", ev.resync_s),
        ("NEG_TOL", -ev.load_negative_tolerance_n), ("REF0", ref0), ("QUIET_V", ev.standing_quiet_dps),
        ("QUIET_HOLD", ev.standing_hold_s), ("REF_TAU", ev.standing_tau_s), ("SEAT_TAU", ev.seated_tau_s),
        ("BOUNDARY", ev.sit_boundary_deg), ("SEATED_ABOVE", ev.sit_boundary_deg + ev.sit_hysteresis_deg),
        ("SIT_H", ev.sit_hysteresis_deg), ("SIT_DS", ev.sit_min_double_support_s), ("SPLIT", ev.sit_max_split_deg),
        ("SIT_RATE", ev.sit_max_rate_dps), ("LEVEL_SD", level[Mode.STAIR_DESCENT]),
        ("LEVEL_SA", level[Mode.STAIR_ASCENT]), ("MAX_RATE", ev.max_thigh_rate_dps), ("MAX_JUMP", ev.max_jump_s),
        ("FAULT_WIN", ev.fault_window_s), ("FAULT_RANGE", ev.fault_thigh_range_deg),
        ("ADAPT_ROM", ev.adapt_nominal_rom_deg), ("ADAPT_MIN", ev.adapt_min_scale), ("ADAPT_MARGIN", ev.adapt_margin),
        ("ON", ev.contact_on_n), ("OFF", ev.contact_off_n), ("MIN_SWING", ev.min_swing_s),
        ("MIN_STANCE", ev.min_stance_s), ("VMIN", ev.mhf_min_velocity_dps), ("RISE", ev.stand_rise_deg), ("ONSET", ev.sit_onset_deg),
        ("TOL", ev.fault_load_tol_n), ("CONFIRM", ev.descent_confirm_s), ("STAIR_HS", stair_hs), ("SA_OTHER", sa_other),
    ]
    iconsts = [("LEARN_REF", int(learn_ref)), ("ENDS_STAIRS", int(bool(ev.standing_ends_stairs))),
               ("ONE_STEP", int(bool(ev.one_step_rule))), ("ICF2_EXIT", int(bool(ev.descent_icf2_exit))),
               ("POSTURE", int(bool(ev.posture_mode))),
               ("ADAPT_N", int(ev.adapt_min_strides)),
               ("ADAPT_EARLY", adapt_early_strides(int(ev.adapt_min_strides)))]  # (Detector._adapt_early)
    params = "".join(f"static const double P_{k} = {_d(v)};\n" for k, v in consts)
    params += "".join(f"#define P_{k} {v}\n" for k, v in iconsts)

    return params


def _deciders(config: DetectorConfig) -> str:
    """Per transition, its decision and its nearest-threshold function."""
    funcs = []
    for spec in TRANSITIONS:
        cfg = config.classifiers[spec.name]
        n = _cname(spec.name)
        funcs.append(f"/* {spec.name}: {spec.feature} in {list(cfg.intervals)} */\n"
                     f"static int dec_{n}(double x) {{ return {_decider_expr(cfg.intervals)}; }}\n"
                     f"static double near_{n}(double x) {{\n{_nearest_body(cfg)}}}\n")
    return "".join(funcs)


def _decide_cases(rules: dict) -> str:
    """The body of td_decide: per mode, its rules in order."""
    cases = []
    for m in Mode:
        body = []
        if m is Mode.STAIR_DESCENT and rules[m]:  # as Detector._decide (descent_icf2_exit)
            body.append("        if (!P_ICF2_EXIT && !s->left.dead && !s->right.dead && g->contra_hs == g->contra_hs &&\n"
                        "            !(td_feature(s, g, TD_F_CONTRA_HS) <= TD_SD_EXIT_CONTRA_DEG))\n"
                        "            break;\n")
        for spec, cfg, gates in rules[m]:
            n = _cname(spec.name)
            bit = _BIT_C[spec.event]
            lines = [f"        if (ev & {bit}) {{  /* {spec.name} */\n"]
            if spec.event is not EventKind.CROSS:
                lines.append("            if (!(P_ONE_STEP && g->t_swing <= s->t_last)) {\n")
            else:
                lines.append("            {\n")
            lines.append("                s->decisions++;\n")
            lines.append(f"                x = td_feature(s, g, {_FEAT_C[spec.feature]});\n")
            cond = [f"dec_{n}(x)"]
            if spec.target is Mode.STAIR_ASCENT and spec.event is EventKind.MHF:  # (Detector._decide)
                cond.append(f"td_other_supports(s, g, x, near_{n}(x))")
            if m is Mode.STAIR_ASCENT and spec.target is Mode.WALK and spec.event is EventKind.MHF:
                cond.append("!(g->theta_mhf - g->sstart < TD_MHF_MIN_RISE_DEG)")
            gate_c = {}
            for f, ivs, live in gates:  # (Detector._at_most_live: the descent exit's band, both insoles live)
                both = "s->left.dead || s->right.dead || " if live else ""
                gate_c[f] = "(" + both + _decider_expr(ivs, f"td_feature(s, g, {_FEAT_C[f]})") + ")"
            lines.append(f"                if ({' && '.join(cond + list(gate_c.values()))})\n")
            fire = "td_descent(s, t, " if spec.target is Mode.STAIR_DESCENT else f"td_fire(s, t, {_MODE_C[spec.target]}, "
            lines.append(f"                    return {fire}leg, {_FEAT_C[spec.feature]}, x, near_{n}(x), out);\n")
            if spec.target is Mode.STAIR_DESCENT and "contra_hs" in gate_c:  # (Detector._decide: flexed=True)
                band = cond + [c for f, c in gate_c.items() if f != "contra_hs"] + [
                    "!" + gate_c["contra_hs"], "td_feature(s, g, TD_F_CONTRA_HS) > TD_SD_EXIT_CONTRA_DEG",
                    f"td_hold(s, t, leg, {_FEAT_C[spec.feature]}, x, near_{n}(x), 1)"]
                lines.append(f"                if (P_CONFIRM > 0.0 && {' && '.join(band)})\n                    return 0;\n")
            lines.append("            }\n        }\n")
            body.append("".join(lines))
        cases.append(f"    case {_MODE_C[m]}:\n" + "".join(body) + "        break;\n")
    decide = "".join(cases)
    return decide


def generate(config: DetectorConfig, name: str = "td_detector") -> tuple[str, str]:
    """The (C source, header) text for ``config`` (threshold back end)."""
    guard = _cname(name).upper() + "_H"
    rules, walk_cuts, stair_near = _rules(config)
    params = _params(config.events) + f"static const double P_STAIR_NEAR = {_d(stair_near)};\n"
    funcs = _deciders(config)
    decide = _decide_cases(rules)
    # -- the adaptation's walking-side cuts -------------------------------------------------
    cuts = "".join(
        f"    if (s->n_hist[{_SCALED.index(f)}] >= TD_ADAPT_Q95_MIN) {{  /* {f} */\n"
        f"        q95 = s->hist[{_SCALED.index(f)}][(int)(0.95 * (double)(s->n_hist[{_SCALED.index(f)}] - 1))];\n"
        f"        c = q95 / ({_d(cut)} * (1.0 - P_ADAPT_MARGIN));\n"
        f"        scale = c > scale ? c : scale;\n    }}\n" for f, cut in walk_cuts.items())
    header = _HEADER.replace("@GUARD@", guard).replace("@SOURCE@", str(config.source))
    source = (_SOURCE.replace("@NAME@", name).replace("@SOURCE@", str(config.source))
              .replace("@PARAMS@", params).replace("@DECIDERS@", funcs)
              .replace("@DECIDE@", decide).replace("@CUTS@", cuts))
    return source, header


def export_c(thresholds_yaml: str | os.PathLike | None, out_dir: str | os.PathLike,
             name: str = "td_detector") -> tuple[Path, Path]:
    """Write ``<out_dir>/<name>.c`` and ``<name>.h`` from a thresholds YAML.

    Args:
        thresholds_yaml: the thresholds file (``None``: the packaged one).
        out_dir: folder to write into (made if missing).
        name: base name of the two files (a C identifier is advisable).

    Returns:
        ``(c_path, h_path)``.  Build with
        ``gcc -std=c99 -O2 -fno-fast-math -ffp-contract=off -c <name>.c``
        (see :data:`CFLAGS`); the bit-for-bit equality with the Python core
        holds only without fast-math and FMA contraction.
    """
    cfg = load_config(thresholds_yaml)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    src, hdr = generate(cfg, name)
    c_path, h_path = out / f"{name}.c", out / f"{name}.h"
    h_path.write_text(hdr, encoding="utf-8")
    c_path.write_text(src, encoding="utf-8")
    return c_path, h_path


# -- building and loading (tests, benchmark) -------------------------------------------------
def compile_shared(c_path: str | os.PathLike, out: str | os.PathLike | None = None, cc: str = "gcc") -> Path:
    """Build the exported source as a shared library with :data:`CFLAGS` (raises on a compiler error)."""
    import subprocess

    c_path = Path(c_path)
    so = Path(out) if out is not None else c_path.with_suffix(".so")
    cmd = [cc, *CFLAGS, "-Werror", "-shared", "-fPIC", "-o", str(so), str(c_path)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{res.stdout}{res.stderr}")
    return so


def load_library(so_path: str | os.PathLike):
    """ctypes handle of a compiled export, with argument types set."""
    import ctypes as C

    lib = C.CDLL(str(so_path))
    st = C.c_void_p
    dp = C.POINTER(C.c_double)
    lib.td_state_size.restype = C.c_size_t
    lib.td_init.argtypes = [st]
    lib.td_init_mode.argtypes = [st, C.c_int]
    lib.td_reset.argtypes = [st]
    lib.td_update.argtypes = [st] + [C.c_double] * 5 + [C.c_void_p]
    lib.td_update.restype = C.c_int
    lib.td_mode.argtypes = [st]
    lib.td_mode.restype = C.c_int
    lib.td_stale.argtypes = [st]
    lib.td_stale.restype = C.c_int
    lib.td_counters.argtypes = [st, C.POINTER(C.c_longlong)]
    lib.td_learnt.argtypes = [st, dp]
    lib.td_run.argtypes = [st, C.c_longlong, dp, dp, dp, dp, dp, C.c_void_p, C.c_void_p, C.c_void_p,
                           C.c_void_p, C.c_longlong]
    lib.td_run.restype = C.c_longlong
    return lib


class CDetector:
    """A thin ctypes wrapper of one ``td_state`` (tests and benchmark)."""

    def __init__(self, lib) -> None:
        import ctypes as C

        class Tr(C.Structure):
            _fields_ = [("source", C.c_int), ("target", C.c_int), ("leg", C.c_int), ("feature", C.c_int),
                        ("t", C.c_double), ("value", C.c_double), ("threshold", C.c_double)]

        self._C = C
        self.Tr = Tr
        self.lib = lib
        self._buf = C.create_string_buffer(lib.td_state_size() + 64)
        addr = C.addressof(self._buf)
        self.state = C.c_void_p(addr + (-addr % 64))  # aligned, whatever the buffer's own alignment
        lib.td_init(self.state)
        self._tr = Tr()

    def reset(self) -> None:
        self.lib.td_reset(self.state)

    def update(self, t, thl, thr, ll, lr):
        """One ``td_update``: ``(source, target, t, leg, feature, value, threshold)`` or ``None``."""
        tr = self._tr
        if self.lib.td_update(self.state, t, thl, thr, ll, lr, self._C.byref(tr)):
            return (tr.source, tr.target, tr.t, tr.leg, tr.feature, tr.value, tr.threshold)
        return None

    @property
    def mode(self) -> int:
        return self.lib.td_mode(self.state)

    @property
    def stale(self) -> bool:
        return bool(self.lib.td_stale(self.state))

    def counters(self) -> list[int]:
        """samples, gaps, transitions, decisions, then the 7 rejects and the 6 fault counts."""
        out = (self._C.c_longlong * 17)()
        self.lib.td_counters(self.state, out)
        return list(out)

    def learnt(self) -> list[float]:
        """standing left/right, seated left/right, adaptation scale, ICF-1/ICF-2 scale."""
        out = (self._C.c_double * 6)()
        self.lib.td_learnt(self.state, out)
        return list(out)

    def run(self, t, thl, thr, ll, lr):
        """``td_run`` over float64 arrays: (transitions as :meth:`update` tuples with the sample
        index first, mode per sample, stale per sample) as numpy arrays / list."""
        import numpy as np

        C = self._C
        cols = [np.ascontiguousarray(c, dtype=np.float64) for c in (t, thl, thr, ll, lr)]
        n = len(cols[0])
        mode = np.empty(n, dtype=np.int8)
        stale = np.empty(n, dtype=np.int8)
        cap = 4096
        idx = np.empty(cap, dtype=np.int64)
        trs = (self.Tr * cap)()
        dp = C.POINTER(C.c_double)
        k = self.lib.td_run(self.state, n, *(c.ctypes.data_as(dp) for c in cols), mode.ctypes.data,
                            stale.ctypes.data, idx.ctypes.data, C.addressof(trs), cap)
        if k > cap:
            raise RuntimeError(f"{k} transitions; more than {cap} kept")
        out = [(int(idx[i]), trs[i].source, trs[i].target, trs[i].t, trs[i].leg, trs[i].feature,
                trs[i].value, trs[i].threshold) for i in range(k)]
        return out, mode, stale.astype(bool)


def bench(n: int = 200_000, config: str | os.PathLike | None = None, repeats: int = 5) -> dict:
    """ns per step of the exported C detector (``td_run`` over ``n`` samples, best of ``repeats``) beside
    the Python ``Detector.update`` on the same samples (the demo course at 1 kHz, repeated to ``n``),
    measured in the same run.  Needs gcc."""
    import tempfile

    import numpy as np

    from .detector import Detector
    from .synth import Subject, simulate

    rec = simulate(subject=Subject(name="bench", rate_hz=1000.0), seed=7)
    m = len(rec)
    reps = -(-n // m)
    dur = float(rec.t_s[-1] - rec.t_s[0]) + 1.0 / rec.rate_hz
    t = np.concatenate([rec.t_s + k * dur for k in range(reps)])[:n]
    cols = [np.tile(np.asarray(c, dtype=np.float64), reps)[:n]
            for c in (rec.thigh_left_deg, rec.thigh_right_deg, rec.load_left_n, rec.load_right_n)]
    rows = list(zip(t.tolist(), *(c.tolist() for c in cols)))
    with tempfile.TemporaryDirectory() as tmp:
        c_path, _ = export_c(config, tmp)
        lib = load_library(compile_shared(c_path))
        cd = CDetector(lib)
        c_best = math.inf
        for _ in range(repeats):
            cd.reset()
            t0 = time.perf_counter()
            cd.run(t, *cols)
            c_best = min(c_best, time.perf_counter() - t0)
        # the per-call ctypes cost of td_update, for reference (what calling C from Python costs)
        cd.reset()
        upd, st, byref, tr = lib.td_update, cd.state, cd._C.byref, cd._tr
        k = min(n, 50_000)
        t0 = time.perf_counter()
        for row in rows[:k]:
            upd(st, *row, byref(tr))
        ctypes_ns = (time.perf_counter() - t0) / k * 1e9
    det = Detector(load_config(config))
    py_best = math.inf
    for _ in range(max(1, min(repeats, 3))):
        det.reset()
        update = det.update
        t0 = time.perf_counter()
        for row in rows:
            update(*row)
        py_best = min(py_best, time.perf_counter() - t0)
    return {"n": n, "c_ns_per_step": c_best / n * 1e9, "python_ns_per_step": py_best / n * 1e9,
            "c_via_ctypes_ns_per_step": ctypes_ns, "cflags": " ".join(CFLAGS)}


def main(argv: Sequence[str] | None = None) -> int:
    """``transition-detector export-c [--config YAML] [--out DIR] [--name NAME] [--bench N]``."""
    ap = argparse.ArgumentParser(prog="transition-detector export-c",
                                 description="write the detector (threshold back end) as one C99 source and header")
    ap.add_argument("--config", help="thresholds YAML (default: the packaged config/thresholds.yaml)")
    ap.add_argument("--out", default=".", help="output folder (default: .)")
    ap.add_argument("--name", default="td_detector", help="base name of the .c/.h files (default td_detector)")
    ap.add_argument("--bench", type=int, default=0, metavar="N",
                    help="also build it with gcc and print ns per step of C and Python over N samples")
    args = ap.parse_args(argv)
    from .errors import TransitionDetectorError

    try:
        c_path, h_path = export_c(args.config, args.out, args.name)
    except (TransitionDetectorError, OSError) as err:
        print(f"export-c: {err}", file=sys.stderr)
        return 2
    print(f"wrote {c_path} and {h_path}; build: gcc {' '.join(CFLAGS)} -c {c_path}")
    if args.bench:
        r = bench(args.bench, args.config)
        print(f"C {r['c_ns_per_step']:.0f} ns/step, Python {r['python_ns_per_step']:.0f} ns/step "
              f"(C through ctypes per call: {r['c_via_ctypes_ns_per_step']:.0f} ns)")
    return 0


_HEADER = r"""/* Locomotion-mode transition detector (threshold back end), exported by
 * `transition-detector export-c` from @SOURCE@.
 * Generated code: edit the thresholds YAML and export again.
 * C99, no allocation, no libm function.  Build without fast-math and without
 * FMA contraction (gcc -std=c99 -O2 -fno-fast-math -ffp-contract=off) for
 * the same results, bit for bit, as the Python core.
 */
#ifndef @GUARD@
#define @GUARD@

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* modes (the ROS ids) */
enum { TD_SIT = 0, TD_WALK = 1, TD_STAIR_ASCENT = 2, TD_STAIR_DESCENT = 3 };
/* td_transition.leg */
enum { TD_LEFT = 0, TD_RIGHT = 1, TD_BOTH = 2 };
/* td_transition.feature */
enum { TD_F_ICF1 = 0, TD_F_ICF2 = 1, TD_F_ICF3 = 2, TD_F_CONTRA_HS = 3, TD_F_HS_ANGLE = 4,
       TD_F_POSTURE = 5, TD_F_STANDING_S = 6, TD_F_TO_ANGLE = 7, TD_F_FOOT_LOAD = 8, TD_F_STANCE_MIN = 9 };
/* reasons a sample is rejected (Detector.rejected), indices of td_state.rejected */
enum { TD_R_NOT_FINITE = 0, TD_R_NOT_NUMERIC = 1, TD_R_ANGLE_RANGE = 2, TD_R_TIME_NOT_INCREASING = 3,
       TD_R_TIME_JUMP = 4, TD_R_SPIKE = 5, TD_R_ZERO_FILLED = 6, TD_N_REJECT = 7 };
/* transient faults (Detector.fault_counts), indices of td_state.fault_counts / fault_t */
enum { TD_FAULT_ENCODER_LEFT_SPIKE = 0, TD_FAULT_ENCODER_RIGHT_SPIKE = 1, TD_FAULT_DROPOUT = 2,
       TD_FAULT_CLOCK_JUMP = 3, TD_FAULT_INSOLE_LEFT_NEGATIVE = 4, TD_FAULT_INSOLE_RIGHT_NEGATIVE = 5,
       TD_N_FAULTS = 6 };

#define TD_ADAPT_CAP 513 /* 2 * 256 + 1: the adaptation's lists are halved past 2 * 256 */

typedef struct {
    int source, target; /* modes */
    int leg;            /* TD_LEFT, TD_RIGHT, TD_BOTH */
    int feature;        /* TD_F_* */
    double t;           /* stamp of the sample that caused it, s */
    double value;       /* the feature there */
    double threshold;   /* the decision boundary nearest to value */
} td_transition;

typedef struct {
    double tf, v, vs, t_change, t_swing, smax, smin, sstart, rom, theta_mhf, theta_hs, contra_hs;
    double ref, seat, raw, anchor, t_anchor, thmin, thmax, b, h, theta_to, t_hs, t_flag, t_revive;
    int contact, fast, mhf_done, up_armed, down_armed, rise_armed, dead;
    int sink_armed; /* armed below half P_ONSET above the standing angle */
    int was_on; /* the last sample's load read at or over P_ON */
    int stance_moved; /* this stance's load moved between two loaded readings */
    double lmax; /* the largest load read since the restart */
    double load; /* this foot's load at the last sample, N */
    double seat_load; /* this foot's load seated still (learnt each sitting), N */
    double seat_own; /* ... learnt with the other insole dead (seat_load is not, nor the feet's), N */
    double sw_lo, sw_hi, sw_lift; /* lowest, highest angle since the other foot's heel strike; largest rise */
    double sw_t0; /* that heel strike's time */
    int preload; /* named preloaded: its load never fell below P_OFF while its thigh swung */
    double nm, nd; /* this insole's swing readings: their mean and mean absolute deviation, N */
    double en; /* this encoder's noise: mean absolute error of predicting a sample from the last, deg */
} td_leg;

typedef struct {
    td_leg left, right;
    int mode, initial_mode, stale, started, jump_n, ref_new; /* ref_new: no quiet standing seen yet */
    double drift_since, quiet_l, quiet_r; /* a thigh's last drift while still, and where the thighs stood then */
    double t, fresh_from, quiet_since, upright_since, seat_since, t_last, dt_typ, spike_since, spike_t, spike_l, spike_r, jump_t, scale;
    double icf_scale; /* ICF-1 / ICF-2's: scale, or before P_ADAPT_N strides the early one (Detector._icf_scale) */
    int keep_mode; /* the restart was an angle step: keep the mode after it */
    double stop_t; /* the last stair mode ended by standing upright, and which mode it was */
    int stop_from, step_to; /* step_to: back on those stairs within TD_STEP_TO_S: no more such stops */
    int stair_own; /* the stair mode now was detected (entered by td_fire), not given */
    int level_seen; /* a clear level heel strike (the other thigh behind) since the last transition */
    double last_in[4], same_since; /* the last sample's readings, and since when they repeat */
    int held, moving_in; /* repeated for TD_FROZEN_S after a thigh moved into them: held by a bridge */
    double t_in; /* the last sample's stamp */
    double w_stand, w_seat; /* both feet's load standing quietly / seated still (learnt), N */
    double upright_sit; /* a thigh upright since, in sit */
    double seat_low; /* seated still with the feet's load below the seated band since */
    double en_n; /* samples the encoders' noise was learnt from (a running mean until the low-pass takes over) */
    double one_since; /* still and upright on one loaded foot since */
    int off_foot; /* the foot a seat-off on one foot read the last stand-up on (-1: none) */
    int pend_leg, pend_feature, pend_flexed; /* a W->SD waiting for the other foot's toe-off (pend_leg -1: none) */
    double pend_until, pend_x, pend_thr, pend_theta0, pend_top; /* the other thigh at that HS, its highest since */
    int n_strides;
    int n_hist[2]; /* icf1, icf2 */
    double strides[TD_ADAPT_CAP];
    double hist[2][TD_ADAPT_CAP];
    double fault_t[TD_N_FAULTS];
    long long samples, gaps, transitions, decisions;
    long long rejected[TD_N_REJECT];
    long long fault_counts[TD_N_FAULTS];
} td_state;

/* Once per state: counters zeroed, then td_reset (initial mode from posture). */
void td_init(td_state *s);
/* td_init with a given initial mode (TD_SIT..TD_STAIR_DESCENT; -1 = from posture). */
void td_init_mode(td_state *s, int initial_mode);
/* Start over (a new wearer): initial mode, no history, nothing learnt; reject/fault counters kept. */
void td_reset(td_state *s);
/* One sample: time s, thigh angles deg, foot loads N.  Returns 1 and fills *out (may be NULL)
 * when the sample causes a transition, else 0.  Never fails: bad samples are counted. */
int td_update(td_state *s, double t, double thigh_left_deg, double thigh_right_deg,
              double load_left_n, double load_right_n, td_transition *out);
int td_mode(const td_state *s);
int td_stale(const td_state *s);
/* Force the mode (a supervisor's override); history is kept. */
void td_set_mode(td_state *s, int mode);
size_t td_state_size(void);
/* samples, gaps, transitions, decisions, rejected[7], fault_counts[6] */
void td_counters(const td_state *s, long long out[17]);
/* standing left/right, seated left/right (NaN until seated still), adaptation scale, ICF-1/ICF-2 scale */
void td_learnt(const td_state *s, double out[6]);
/* Feed n samples; mode_out/stale_out (n each) and tr_index/tr_out (max_tr each) may be NULL.
 * Returns the number of transitions (only the first max_tr are stored). */
long long td_run(td_state *s, long long n, const double *t, const double *thl, const double *thr,
                 const double *ll, const double *lr, signed char *mode_out, signed char *stale_out,
                 long long *tr_index, td_transition *tr_out, long long max_tr);

#ifdef __cplusplus
}
#endif
#endif
"""

_SOURCE = r"""/* Locomotion-mode transition detector (threshold back end), exported by
 * `transition-detector export-c` from @SOURCE@.
 * Generated code: every expression follows transition_detector/detector.py
 * operation for operation.  Build without fast-math and FMA contraction:
 *   gcc -std=c99 -O2 -fno-fast-math -ffp-contract=off -c @NAME@.c
 */
#include "@NAME@.h"
#include <math.h> /* INFINITY and NAN only: no libm function is called */

#define TD_MHF 1
#define TD_HS 2
#define TD_CROSS 4
#define TD_RISE 8 /* internal: the thigh left the learnt seated angle */
#define TD_SINK 32 /* internal: the thigh flexed P_ONSET above its standing angle */
#define TD_CONTACT_CLEAR 2.0 /* detector._CONTACT_CLEAR */
#define TD_TO 16  /* internal: toe-off */
#define TD_ADAPT_KEEP 256
#define TD_SPIKE_PERSIST_S 0.05
#define TD_FROZEN_S 0.1
#define TD_HELD_LOAD_N 5.0
#define TD_SPIKE_ACC_DPS2 1.0e4
#define TD_SEAT_OFF_FRAC 0.85
#define TD_SEAT_OFF_RATIO 3.5
#define TD_SEAT_OFF_OWN 1.5 /* detector._SEAT_OFF_OWN */
#define TD_SEAT_OFF_ONE_FOOT_FRAC 0.5 /* detector._SEAT_OFF_ONE_FOOT_FRAC */
#define TD_SEAT_OFF_MOVING_S 0.5 /* detector._SEAT_OFF_MOVING_S */
#define TD_SEAT_OFF_STILL_S 1.0 /* detector._SEAT_OFF_STILL_S */
#define TD_SEAT_OFF_LEAVING_RATIO 2.5 /* detector._SEAT_OFF_LEAVING_RATIO */
#define TD_SEAT_OFF_LEAVING_DEG 2.0 /* detector._SEAT_OFF_LEAVING_DEG */
#define TD_RISE_LOAD_RATIO 1.2 /* detector._RISE_LOAD_RATIO */
#define TD_SIT_LOAD_RATIO 1.5 /* detector._SIT_LOAD_RATIO */
#define TD_SEAT_OFF_MIN_ON 5.0
#define TD_SEATED_LOAD_FRAC 0.6
#define TD_SEAT_BAND_LO 0.75
#define TD_SEAT_BAND_HI 1.25
#define TD_SPIKE_NOISE_DEG 2.0
#define TD_SPIKE_NOISE_K 6.0 /* detector._SPIKE_NOISE_K */
#define TD_ENC_NOISE_TAU_S 0.5 /* detector._ENC_NOISE_TAU_S */
#define TD_LEVEL_CONTRA_DEG (-6.0)
#define TD_CLOCK_BACK_S 0.1 /* detector.CLOCK_BACK_S */
#define TD_GAIT_STRIDE_DEG 10.0 /* detector._GAIT_STRIDE_DEG */
#define TD_FLIGHT_LEAD_S 0.1 /* detector._FLIGHT_LEAD_S */
#define TD_PRELOAD_STANCE_S 2.5 /* detector._PRELOAD_STANCE_S */
#define TD_SWING_NOISE_K 6.0 /* detector._SWING_NOISE_K */
#define TD_SWING_NOISE_TAU_S 0.1 /* detector._SWING_NOISE_TAU_S */
#define TD_DROPOUT_RATIO 1.5 /* detector._DROPOUT_RATIO */
#define TD_SIT_SPEED_RATIO 4.0 /* detector._SIT_SPEED_RATIO */
#define TD_QUIET_DRIFT_DEG 5.0 /* detector._QUIET_DRIFT_DEG */
#define TD_SIT_SPEED_SLACK_DPS 60.0 /* detector._SIT_SPEED_SLACK_DPS */
#define TD_STANCE_MIN_MARGIN_DEG 4.0 /* detector._STANCE_MIN_MARGIN_DEG */
#define TD_DS_BACK_DPS 60.0 /* detector._DS_BACK_DPS */
#define TD_MHF_MIN_RISE_DEG 5.0 /* detector._MHF_MIN_RISE_DEG */
#define TD_SA_FAST_BAND_DEG 8.0 /* detector._SA_FAST_BAND_DEG */
#define TD_SA_STANCE_BACK_DPS 120.0 /* detector._SA_STANCE_BACK_DPS */
#define TD_ADAPT_Q95_MIN 10 /* detector._ADAPT_Q95_MIN */
#define TD_SA_LEVEL_STANCE_DEG (-1.0) /* detector._SA_LEVEL_STANCE_DEG */
#define TD_FLEXED_DEAD_DPS 80.0 /* detector._FLEXED_DEAD_DPS */
#define TD_SD_EXIT_CONTRA_DEG 0.0 /* detector._SD_EXIT_CONTRA_DEG */
#define TD_DEAD_TO_RISE_DEG 2.0 /* detector._DEAD_TO_RISE_DEG */
#define TD_DEAD_LEAD_TO_DEG 10.0 /* detector._DEAD_LEAD_TO_DEG */
#define TD_DEAD_LEAD_STANCE_MIN_DEG (-10.0) /* detector._DEAD_LEAD_STANCE_MIN_DEG */
#define TD_DEAD_SWING_DPS 200.0 /* detector._DEAD_SWING_DPS */
#define TD_DEAD_LEAD_RECENT_S 2.0 /* detector._DEAD_LEAD_RECENT_S */
#define TD_RISE_ONE_FOOT_FRAC 0.35 /* detector._RISE_ONE_FOOT_FRAC */
#define TD_SINK_OTHER_FRAC 0.5 /* detector._SINK_OTHER_FRAC */
#define TD_SINK_LOAD_FRAC 0.2 /* detector._SINK_LOAD_FRAC */
#define TD_STILL_LOAD_S 0.1 /* detector._STILL_LOAD_S */
#define TD_LOADED_FAULT_S 0.4 /* detector._LOADED_FAULT_S */
#define TD_STANDING_SPLIT_DEG 10.0 /* detector._STANDING_SPLIT_DEG */
#define TD_STAIR_STOP_S 0.2 /* detector._STAIR_STOP_S */
#define TD_STAIR_STOP_BAND_DEG 8.0 /* detector._STAIR_STOP_BAND_DEG */
#define TD_STAIR_STOP_V_RATIO 1.5 /* detector._STAIR_STOP_V_RATIO */
#define TD_STILL_TAU_S 0.05 /* detector._STILL_TAU_S */
#define TD_STEP_TO_S 2.0 /* detector._STEP_TO_S */
#define TD_STEP_TO_HOLD_S 1.5 /* detector._STEP_TO_HOLD_S */

/* parameters */
@PARAMS@
static double td_abs(double x) { return x < 0.0 ? -x : x; }

@DECIDERS@
/* -- one leg ------------------------------------------------------------------ */
static void leg_restart(td_leg *g, double t, double theta, double load) {
    g->tf = theta;
    g->v = 0.0;
    g->vs = 0.0;
    g->raw = theta;
    g->contact = load >= P_ON;
    g->was_on = g->contact;
    g->t_change = t;
    g->t_swing = g->contact ? -INFINITY : t;
    g->fast = 0;
    g->mhf_done = 1;
    g->smax = theta;
    g->smin = theta;
    g->sstart = theta;
    g->rom = NAN;
    g->theta_mhf = NAN;
    g->theta_hs = NAN;
    g->contra_hs = NAN;
    g->up_armed = theta < g->b - g->h;
    g->down_armed = theta > g->b + g->h;
    g->rise_armed = 0;
    g->sink_armed = 0;
    g->anchor = load;
    g->t_anchor = t;
    g->stance_moved = 0;
    g->lmax = load;
    g->thmin = theta;
    g->thmax = 0.0;
    g->dead = 0;
    g->theta_to = NAN;
    g->t_hs = t;
    g->t_flag = -INFINITY;
    g->t_revive = -INFINITY;
    g->preload = 0;
    g->sw_lo = g->sw_hi = theta;
    g->sw_t0 = -INFINITY;
    g->sw_lift = 0.0;
}

/* _Leg.die: the insole is named stuck or zero; the thigh alone gives the swings, the next one looked for from now */
static void leg_die(td_leg *g) {
    g->dead = 1;
    g->mhf_done = 0;
    g->fast = 0;
    g->smax = g->sstart = g->tf;
}

/* _Leg.unseen_since: this foot's heel strikes may have gone unseen since t (insole dead, or read again after t) */
static int leg_unseen_since(const td_leg *g, double t) {
    return g->dead || g->t_revive > t;
}

/* _Leg.revive: the insole reads again; contact from the load now, no event */
static void leg_revive(td_leg *g, double t, double load) {
    g->dead = 0;
    g->t_revive = t;
    g->contact = load >= P_ON;
    g->t_change = g->contact ? -INFINITY : t; /* back loaded: a stance of unknown start */
    g->stance_moved = 0;
    g->mhf_done = 1;
    g->fast = 0;
    g->theta_mhf = NAN;
    g->theta_to = NAN; /* its last toe-off was before the fault */
    g->smax = g->smin = g->tf;
}

/* _Leg.learn_noise: the encoder's noise, this reading's error against the last one and the velocity (up to
 * TD_SPIKE_NOISE_DEG), low-passed with ae; before leg_step takes the reading */
static void leg_learn_noise(td_leg *g, double theta, double dt, double ae) {
    double e = theta - g->raw - g->v * dt;
    e = e >= 0.0 ? e : -e;
    g->en += ae * ((e < TD_SPIKE_NOISE_DEG ? e : TD_SPIKE_NOISE_DEG) - g->en);
}

static int leg_step(td_leg *g, double t, double theta, double load, double a, double inv_dt, double an) {
    double tf_old = g->tf;
    double tf = tf_old + a * (theta - tf_old);
    double v = g->v + a * ((tf - tf_old) * inv_dt - g->v);
    double b;
    int moved;
    int over = load >= P_ON;
    double on, d;
    int ev = 0;
    g->tf = tf;
    g->v = v;
    g->raw = theta;
    g->load = load;
    if (g->dead) {
        if (!g->mhf_done) {
            if (tf > g->smax || (v < 0.0 && !g->fast)) /* follow the extension down to the swing's start */
                g->smax = tf;
            if (!g->fast && tf < g->sstart)
                g->sstart = tf;
            if (v > P_VMIN) {
                g->fast = 1;
            } else if (v <= 0.0 && g->fast && g->vs <= 0.0) {
                if (g->smax - g->sstart < TD_MHF_MIN_RISE_DEG) {
                    g->fast = 0; /* a wobble as the swing begins, not its peak: wait for that */
                } else {
                    ev = TD_MHF;
                    g->mhf_done = 1;
                    g->theta_mhf = g->smax;
                }
            }
        } else if (v < -P_VMIN) {
            g->mhf_done = 0;
            g->fast = 0;
            g->smax = g->sstart = tf;
            g->t_swing = t;
        }
    } else if (g->contact) {
        if (tf < g->smin)
            g->smin = tf;
        if (g->fast && !g->mhf_done) { /* landed with the thigh still flexing: its peak is the MHF */
            if (tf > g->smax)
                g->smax = tf;
            if (v <= 0.0) {
                ev = TD_MHF;
                g->mhf_done = 1;
                g->theta_mhf = g->smax;
            }
        }
        if (load < P_OFF && t - g->t_change >= P_MIN_STANCE) {
            g->contact = 0;
            g->t_hs = g->t_change;
            g->t_change = t;
            g->t_swing = t;
            g->fast = 0;
            g->mhf_done = 0;
            g->smax = g->sstart = tf;
            g->theta_mhf = NAN;
            g->theta_to = tf;
            ev |= TD_TO;
        }
    } else {
        if (tf > g->smax)
            g->smax = tf;
        else if (v < 0.0 && !g->fast) /* still extending: the swing's flexion has not begun */
            g->smax = g->sstart = tf;
        if (!g->mhf_done) {
            if (v > P_VMIN) {
                g->fast = 1;
            } else if (v <= 0.0 && g->fast) {
                if (g->smax - g->smin >= TD_MHF_MIN_RISE_DEG) {
                    ev = TD_MHF;
                    g->mhf_done = 1;
                    g->theta_mhf = g->smax;
                } else { /* a wobble just after toe-off, not the swing's flexion peak */
                    g->fast = 0;
                }
            }
        }
        on = g->nm + TD_SWING_NOISE_K * g->nd; /* the insole's own swing noise sets a higher bar */
        if (on < P_ON)
            on = P_ON;
        over = load >= on;
        if (over && (g->was_on || load >= TD_CONTACT_CLEAR * on)) { /* one noisy sample is none */
            if (t - g->t_change >= P_MIN_SWING) {
                ev |= TD_HS;
                g->theta_hs = tf;
                g->rom = g->smax - g->smin;
                g->smin = tf;
            } /* too short for a swing: no heel strike; a flexion under way still gives its peak as the MHF */
            g->contact = 1;
            g->t_change = t;
            g->stance_moved = 0;
        } else if (!over && (g->vs > P_VMIN || g->vs < -P_VMIN)) {
            /* a swing sample under the bar, the thigh moving: the insole's noise; each reading at most
             * TD_CONTACT_CLEAR x P_ON */
            d = (load < TD_CONTACT_CLEAR * P_ON ? load : TD_CONTACT_CLEAR * P_ON) - g->nm;
            g->nm += an * d;
            g->nd += an * ((d >= 0.0 ? d : -d) - g->nd);
        }
    }
    g->was_on = over;
    if (tf < g->sw_lo)
        g->sw_lo = tf;
    else if (tf - g->sw_lo > g->sw_lift)
        g->sw_lift = tf - g->sw_lo;
    if (tf > g->sw_hi)
        g->sw_hi = tf;
    if (load < P_OFF)
        g->preload = 0; /* it reads a foot off the ground again */
    b = g->b;
    if (g->up_armed) {
        if (tf >= b) {
            g->up_armed = 0;
            ev |= TD_CROSS;
        }
    } else if (tf < b - g->h) {
        g->up_armed = 1;
        g->seat = NAN;
        g->rise_armed = 0;
    }
    if (g->down_armed) {
        if (tf <= b) {
            g->down_armed = 0;
            ev |= TD_CROSS;
        }
    } else if (tf > b + g->h) {
        g->down_armed = 1;
    }
    if (g->rise_armed) {
        if (tf <= g->seat - P_RISE) {
            g->rise_armed = 0;
            ev |= TD_RISE;
        }
    } else if (tf >= g->seat - 0.5 * P_RISE) { /* false while the seat is unknown (NaN) */
        g->rise_armed = P_RISE > 0.0;
    }
    if (g->sink_armed) { /* sitting down: the thigh flexes P_ONSET above its standing angle */
        if (tf >= g->ref + P_ONSET) {
            g->sink_armed = 0;
            ev |= TD_SINK;
        }
    } else if (tf <= g->ref + 0.5 * P_ONSET) {
        g->sink_armed = P_ONSET > 0.0;
    }
    /* insole liveness: an unloaded insole lives by a contact, a loaded one by a change of P_TOL */
    if (load > g->lmax)
        g->lmax = load;
    if (g->anchor < P_ON) {
        moved = load >= P_ON;
        if (load < g->anchor)
            g->anchor = load;
    } else {
        moved = load - g->anchor > P_TOL || g->anchor - load > P_TOL;
        if (moved && load >= P_ON)
            g->stance_moved = 1;
    }
    if (moved) {
        g->anchor = load;
        g->t_anchor = t;
        g->thmin = theta;
        g->thmax = 0.0;
    } else if (theta < g->thmin) {
        g->thmin = theta;
    } else if (theta - g->thmin > g->thmax) {
        g->thmax = theta - g->thmin;
    }
    return ev;
}

/* -- the machine ---------------------------------------------------------------- */
static int td_fire(td_state *s, double t, int target, int leg, int feature, double x, double thr,
                   td_transition *out) {
    if (target == s->stop_from && 0.0 <= t - s->stop_t && t - s->stop_t <= TD_STEP_TO_S)
        s->step_to = 1; /* back on the stairs right after standing upright on them: a step-to wearer */
    s->stair_own = target == TD_STAIR_ASCENT || target == TD_STAIR_DESCENT;
    s->upright_sit = INFINITY;
    s->level_seen = 0;
    out->source = s->mode;
    out->target = target;
    out->leg = leg;
    out->feature = feature;
    out->t = t;
    out->value = x;
    out->threshold = thr;
    s->mode = target;
    s->transitions++;
    s->t_last = t;
    s->off_foot = -1;
    return 1;
}

static double td_feature(const td_state *s, const td_leg *g, int f) {
    switch (f) {
    case TD_F_ICF1: return (g->theta_mhf - g->ref) / s->icf_scale;
    case TD_F_ICF2: return (g->theta_mhf - g->theta_hs) / s->icf_scale;
    case TD_F_CONTRA_HS: return g->contra_hs / s->scale;
    case TD_F_HS_ANGLE: return (g->theta_hs - g->ref) / s->scale;
    default: return g->v;
    }
}

/* Detector._hold_descent: a W->SD met at a heel strike waits for the other foot's toe-off (descent_confirm_s);
   flexed (met with the trailing thigh under the contra_hs gate): a live insole's toe-off with its thigh flexed, or a
   dead one's thigh rising, not held if that thigh already flexes faster than TD_FLEXED_DEAD_DPS (x scale) */
static int td_hold(td_state *s, double t, int leg, int feature, double x, double thr, int flexed) {
    const td_leg *o = leg == TD_LEFT ? &s->right : &s->left;
    if ((o->contact && !o->dead) || (o->dead && !(flexed && o->vs > TD_FLEXED_DEAD_DPS * s->scale))) {
        s->pend_until = t + P_CONFIRM;
        s->pend_leg = leg;
        s->pend_feature = feature;
        s->pend_x = x;
        s->pend_thr = thr;
        s->pend_theta0 = s->pend_top = o->tf;
        s->pend_flexed = flexed;
        return 1;
    }
    return 0;
}

/* Detector._flexed_toe_off: that foot left a stair, not the floor */
static int td_flexed_toe_off(const td_state *s, const td_leg *g) {
    return (g->theta_to - g->ref) / s->scale >= TD_DEAD_LEAD_TO_DEG &&
           !((g->smin - g->ref) / s->scale < TD_DEAD_LEAD_STANCE_MIN_DEG);
}

static int td_descent(td_state *s, double t, int leg, int feature, double x, double thr, td_transition *out) {
    if (P_CONFIRM > 0.0 && td_hold(s, t, leg, feature, x, thr, 0))
        return 0;
    return td_fire(s, t, TD_STAIR_DESCENT, leg, feature, x, thr, out);
}

/* Detector._confirm_descent: it fires at that toe-off (a dead insole's: its thigh flexing TD_DEAD_TO_RISE_DEG above
   its angle at the heel strike), lapses after descent_confirm_s (a stopping step) */
static int td_confirm_descent(td_state *s, double t, int evl, int evr, td_transition *out) {
    const td_leg *o = s->pend_leg == TD_LEFT ? &s->right : &s->left;
    int evo = s->pend_leg == TD_LEFT ? evr : evl;
    int leg = s->pend_leg;
    if (s->mode != TD_WALK || t > s->pend_until) {
        s->pend_leg = -1;
        return 0;
    }
    if (o->tf > s->pend_top)
        s->pend_top = o->tf;
    if ((evo & TD_TO) && !o->dead && s->pend_flexed && !td_flexed_toe_off(s, o)) {
        s->pend_leg = -1; /* a foot leaving the floor: no descent */
        return 0;
    }
    if (((evo & TD_TO) && !o->dead) ||
        ((o->dead || (!s->pend_flexed && t - o->t_anchor >= TD_STILL_LOAD_S && o->stance_moved)) &&
         s->pend_top - s->pend_theta0 >= TD_DEAD_TO_RISE_DEG * s->scale)) {
        s->pend_leg = -1;
        return td_fire(s, t, TD_STAIR_DESCENT, leg, s->pend_feature, s->pend_x, s->pend_thr, out);
    }
    return 0;
}

/* Detector._decide: W->SA at an MHF only while the other foot is down (or its insole dead) and its thigh (the slow
   velocity) moves forward no faster than P_SA_OTHER (a stair swing peaks while the other leg lifts the body, its
   thigh extending; a level step's peak read at its landing finds the other foot off or its thigh swinging), never
   with the other thigh past the sit boundary (seated), and refused when all three hold: the peak within
   TD_SA_FAST_BAND_DEG of the cut, that thigh TD_SA_LEVEL_STANCE_DEG or more behind standing (a level stance) and
   going back faster than TD_SA_STANCE_BACK_DPS (a fast level swing's stance thigh turns with the body's forward
   speed) */
static int td_other_supports(const td_state *s, const td_leg *g, double x, double cut) {
    const td_leg *o = g == &s->left ? &s->right : &s->left;
    return !(o->tf > o->b) && /* (and not seated: Detector._decide) */
           (P_SA_OTHER == INFINITY || (!(o->vs > P_SA_OTHER) && (o->contact || o->dead)
                                       && !(o->vs < -TD_SA_STANCE_BACK_DPS && x - cut < TD_SA_FAST_BAND_DEG
                                            && (o->tf - o->ref) / s->scale <= TD_SA_LEVEL_STANCE_DEG)));
}

static int td_decide(td_state *s, const td_leg *g, int leg, int ev, double t, td_transition *out) {
    double x;
    switch (s->mode) {
@DECIDE@    default:
        break;
    }
    (void)x;
    return 0;
}

static int td_level_step(td_state *s, double t, const td_leg *g, int leg, td_transition *out) {
    double x = td_feature(s, g, TD_F_CONTRA_HS);
    double cut = s->mode == TD_STAIR_DESCENT ? P_LEVEL_SD : P_LEVEL_SA;
    if (x <= cut && !(P_ONE_STEP && g->t_swing <= s->t_last))
        return td_fire(s, t, TD_WALK, leg, TD_F_CONTRA_HS, x, cut, out);
    return 0;
}

/* Detector._stair_step: in walk, a heel strike landing like a stair step (thigh still flexed, the other not
   behind, the swing's ICF-1 within stair_hysteresis_deg of the W->SA cut) is a stair ascent */
static int td_stair_step(td_state *s, double t, const td_leg *g, int leg, td_transition *out) {
    double x, c = td_feature(s, g, TD_F_CONTRA_HS);
    if (c <= TD_LEVEL_CONTRA_DEG) {
        s->level_seen = 1; /* only after a clear level heel strike since the last transition */
        return 0;
    }
    if (!s->level_seen || (P_ONE_STEP && g->t_swing <= s->t_last))
        return 0;
    x = td_feature(s, g, TD_F_HS_ANGLE);
    if (x >= P_STAIR_HS && td_feature(s, g, TD_F_ICF1) > P_STAIR_NEAR && c == c) /* (NaN: no supporting thigh) */
        return td_fire(s, t, TD_STAIR_ASCENT, leg, TD_F_HS_ANGLE, x, P_STAIR_HS, out);
    return 0;
}

/* Detector._dead_lead_descent: in walk, with the other insole dead, a live foot leaving a stair with its thigh flexed
   TD_DEAD_LEAD_TO_DEG or more, its stance back no further than TD_DEAD_LEAD_STANCE_MIN_DEG, while the dead leg's
   thigh has dropped from its swing's peak (taken in this stance) by the W->SD cut on ICF-2 is W->SD (its heel strike
   could not show); o: the dead leg, oleg its side */
static int td_dead_lead_descent(td_state *s, double t, const td_leg *g, const td_leg *o, int oleg,
                                td_transition *out) {
    double x;
    if (o->mhf_done || !(o->t_swing > g->t_hs) || (P_ONE_STEP && o->t_swing <= s->t_last) ||
        t - o->t_swing > TD_DEAD_LEAD_RECENT_S)
        return 0;
    if (!td_flexed_toe_off(s, g))
        return 0;
    x = (o->theta_mhf - o->tf) / s->icf_scale;
    if (!dec_walk_to_stair_descent(x))
        return 0;
    return td_fire(s, t, TD_STAIR_DESCENT, oleg, TD_F_ICF2, x, near_walk_to_stair_descent(x), out);
}

/* _Detector._level_toe_off: in a descent, a foot leaving the ground with its thigh behind is a level step */
static int td_level_toe_off(td_state *s, double t, const td_leg *g, int leg, td_transition *out) {
    double x = (g->theta_to - g->ref) / s->scale;
    if (x <= P_LEVEL_SD && !(P_ONE_STEP && g->t_hs <= s->t_last))
        return td_fire(s, t, TD_WALK, leg, TD_F_TO_ANGLE, x, P_LEVEL_SD, out);
    return 0;
}

/* Detector._level_stance: in an ascent, a live stance thigh back past the level cut less TD_STANCE_MIN_MARGIN_DEG
   is level, while the other foot's heel strikes go unseen (its insole dead or read again during this stance) or in
   the double support after the other foot's landing, the thigh still going back TD_DS_BACK_DPS or faster */
static int td_level_stance(td_state *s, double t, const td_leg *g, const td_leg *o, int leg, td_transition *out) {
    double since, x, cut;
    if (!g->contact || g->dead)
        return 0;
    if (leg_unseen_since(o, g->t_change))
        since = g->t_change;
    else if (o->contact && g->t_change < o->t_change && o->t_change < t && g->v <= -TD_DS_BACK_DPS)
        since = o->t_swing; /* after the landing (at it the level step judges), still going back fast; one step */
    else
        return 0;
    x = g->tf - g->ref; /* not scaled by the adaptation */
    cut = P_LEVEL_SA - TD_STANCE_MIN_MARGIN_DEG;
    if (x <= cut && !(P_ONE_STEP && since <= s->t_last))
        return td_fire(s, t, TD_WALK, leg, TD_F_STANCE_MIN, x, cut, out);
    return 0;
}

/* Detector._dead_swing: in walk, the other insole dead and its thigh flexing at TD_DEAD_SWING_DPS or faster: that
 * foot swings (no support to read at this heel strike) */
static int td_dead_swing(const td_state *s, const td_leg *o) {
    return o->dead && s->mode == TD_WALK && o->vs >= TD_DEAD_SWING_DPS * s->scale;
}

/* _Detector._contra_left: in a descent, the other thigh at its toe-off when that foot left within TD_FLIGHT_LEAD_S
 * before this heel strike (walking off the stairs briskly), else none */
static double td_contra_left(const td_state *s, double t, const td_leg *o) {
    if (s->mode == TD_STAIR_DESCENT && t - o->t_change <= TD_FLIGHT_LEAD_S)
        return o->theta_to - o->ref;
    return NAN;
}

/* _Detector._airborne_other: no flight phase in walking; a heel strike whose other foot has read airborne
 * since before this foot's swing began shows that insole dead until its load moves; a toe-off, one still and
 * loaded all through this foot's stance */
static int td_airborne_other(const td_state *s, double t, int ev, const td_leg *g, td_leg *o) {
    double since, stride = TD_GAIT_STRIDE_DEG * s->scale;
    int dead, named = 0;
    if (!(ev & (TD_HS | TD_TO)))
        return 0;
    if (s->mode != TD_SIT && g->rom >= stride && !o->dead) {
        since = (ev & TD_HS) ? g->t_swing : g->t_hs; /* this foot's swing, or (a toe-off) its stance */
        /* airborne since before this swing (not at a toe-off: kinematic contacts read flights); or loaded, moved in
         * that stance, then constant all through this swing or stance; or (a toe-off) loaded all through this stance
         * while its thigh swung (preloaded) */
        if (!o->contact) {
            dead = (ev & TD_HS) && o->t_change < since - TD_FLIGHT_LEAD_S;
        } else {
            dead = o->stance_moved && o->t_anchor < since && o->anchor < o->lmax - P_TOL;
            if (!dead && (ev & TD_TO) && o->sw_t0 == g->t_hs && o->t_change < g->t_hs && !leg_unseen_since(o, g->t_hs)
                && t - g->t_hs <= TD_PRELOAD_STANCE_S && g->theta_hs - g->theta_to >= stride
                && o->sw_lift >= stride && o->sw_hi - o->ref >= stride)
                dead = o->preload = 1;
        }
        if (dead) {
            o->t_flag = t;
            leg_die(o);
            named = 1;
        }
    }
    if (ev & TD_HS) { /* the other thigh's swing is looked for anew, over this foot's next stance */
        o->sw_lo = o->sw_hi = o->tf;
        o->sw_lift = 0.0;
        o->sw_t0 = t;
    }
    return named;
}

/* _Detector._left_behind: the hop's exception ends when the feet do not land together: this foot's heel strike
 * after a gait stride has stood TD_FLIGHT_LEAD_S while the other, which left at the latest TD_FLIGHT_LEAD_S after
 * this foot, still reads airborne: that insole is dead */
static int td_left_behind(const td_state *s, double t, const td_leg *g, td_leg *o) {
    if (!g->contact || o->contact || o->dead || g->dead || t - g->t_change < TD_FLIGHT_LEAD_S
        || o->t_change > g->t_swing + TD_FLIGHT_LEAD_S || g->t_change - g->t_swing < P_MIN_SWING
        || !(g->rom >= TD_GAIT_STRIDE_DEG * s->scale))
        return 0;
    o->t_flag = t;
    leg_die(o);
    return 1;
}

/* Detector._rise_on_one_foot: rising off the seat with the other insole reading its foot off the floor, this foot
 * carries TD_RISE_LOAD_RATIO x its own seated load and TD_RISE_ONE_FOOT_FRAC of the standing load */
static int td_rise_on_one_foot(const td_state *s, const td_leg *a, const td_leg *b) {
    return a->contact && !b->contact && a->load >= TD_RISE_LOAD_RATIO * a->seat_load &&
           a->load >= TD_RISE_ONE_FOOT_FRAC * s->w_stand;
}

static int td_gate_cross(const td_state *s, double t, int ev, const td_leg *g, const td_leg *o, double load) {
    int cross = ev & TD_CROSS, rise = ev & TD_RISE;
    int sink = 0, half;
    double d, a, b, least;
    int dead = g->dead || o->dead, follows;
    if ((ev & TD_SINK) && s->mode == TD_WALK && !s->ref_new) { /* half the onset, both feet carrying weight */
        least = TD_SINK_LOAD_FRAC * s->w_stand;
        half = !dead && g->load >= least && o->load >= least;
        sink = o->tf >= o->ref + (half ? TD_SINK_OTHER_FRAC * P_ONSET : P_ONSET);
    }
    ev &= ~(TD_CROSS | TD_RISE | TD_SINK);
    if (!(cross || rise || sink))
        return ev;
    d = g->tf - o->tf;
    /* a thigh following the other one, already on the seat, down onto it (both insoles live); else together */
    follows = !sink && 0.0 < g->v && g->v <= P_SIT_RATE && o->tf >= o->b && o->v > -P_QUIET_V && !dead;
    if (!follows && !(-P_SPLIT <= d && d <= P_SPLIT && -P_SIT_RATE <= g->v && g->v <= P_SIT_RATE && g->v * o->v > 0.0))
        return ev;
    /* flexing beside a dead insole, the other thigh not yet on the seat: both alike (TD_SIT_SPEED_RATIO,
       TD_SIT_SPEED_SLACK_DPS); both > 0 here */
    if (dead && g->v > 0.0 && o->tf < o->b && (g->vs <= 0.0 || o->vs <= 0.0
                               || g->vs > TD_SIT_SPEED_RATIO * o->vs + TD_SIT_SPEED_SLACK_DPS
                               || o->vs > TD_SIT_SPEED_RATIO * g->vs + TD_SIT_SPEED_SLACK_DPS))
        return ev;
    if ((cross || sink) && (g->contact || g->dead) && (o->contact || o->dead)) {
        a = g->dead ? -INFINITY : g->t_change;
        b = o->dead ? -INFINITY : o->t_change;
        if (t - (b > a ? b : a) >= P_SIT_DS) /* Python max(a, b) */
            return ev | TD_CROSS;
    }
    if (rise && (g->contact || o->contact || g->dead || o->dead)) {
        /* where the seat took weight (insoles live), the feet carry TD_RISE_LOAD_RATIO x the seated load */
        double ws = s->w_seat, wt = s->w_stand;
        if (g->dead || o->dead || !(ws < TD_SEATED_LOAD_FRAC * wt || (ws == ws && wt != wt))
            || load >= TD_RISE_LOAD_RATIO * ws || td_rise_on_one_foot(s, g, o) || td_rise_on_one_foot(s, o, g))
            return ev | TD_CROSS;
    }
    return ev;
}

/* Detector._place_sit_boundary: each sit boundary as far above its standing angle as P_BOUNDARY above the default,
   that span and the hysteresis times the adaptation scale */
static void td_place_boundary(td_state *s) {
    double span = P_BOUNDARY - P_REF0;
    s->left.b = s->left.ref + span * s->scale;
    s->left.h = P_SIT_H * s->scale;
    s->right.b = s->right.ref + span * s->scale;
    s->right.h = P_SIT_H * s->scale;
}

/* _Detector._learn_standing: the standing angles, set at the first quiet standing, then followed */
static void td_learn_standing(td_state *s, double dt) {
    td_leg *L = &s->left, *R = &s->right;
    double k;
    if (P_LEARN_REF) {
        if (s->ref_new && -TD_STANDING_SPLIT_DEG <= L->tf - R->tf && L->tf - R->tf <= TD_STANDING_SPLIT_DEG) {
            L->ref = L->tf; /* the wearer's first quiet standing: their angles, not the default */
            R->ref = R->tf;
            s->ref_new = 0;
        }
        k = dt / (P_REF_TAU + dt);
        L->ref += k * (L->tf - L->ref);
        R->ref += k * (R->tf - R->ref);
        td_place_boundary(s);
    }
}

/* _Detector._quiet_one: one foot loaded, both thighs upright and still for P_QUIET_HOLD: learn the standing angles */
static void td_quiet_one(td_state *s, double t, double dt, int still) {
    td_leg *L = &s->left, *R = &s->right;
    if (!(L->tf < L->b - L->h && R->tf < R->b - R->h && s->mode != TD_SIT && still))
        s->one_since = INFINITY;
    else if (s->one_since == INFINITY)
        s->one_since = t;
    else if (t - s->one_since >= P_QUIET_HOLD)
        td_learn_standing(s, dt);
}

static int td_quiet(td_state *s, double t, double dt, double load, int still) {
    td_leg *L = &s->left, *R = &s->right;
    double qs = TD_STAIR_STOP_V_RATIO * P_QUIET_V, band = TD_STAIR_STOP_BAND_DEG * s->scale, w;
    if (!(L->tf < L->b - L->h && R->tf < R->b - R->h && s->mode != TD_SIT)) {
        s->quiet_since = INFINITY;
        s->upright_since = INFINITY;
        return 0;
    }
    /* upright: both thighs near their standing angles, moving no faster than TD_STAIR_STOP_V_RATIO x quiet */
    if (-qs < L->vs && L->vs < qs && -qs < R->vs && R->vs < qs && -band < L->tf - L->ref && L->tf - L->ref < band
        && -band < R->tf - R->ref && R->tf - R->ref < band) {
        if (s->upright_since == INFINITY)
            s->upright_since = t;
    } else {
        s->upright_since = INFINITY;
    }
    if (still) {
        /* (a thigh that has travelled TD_QUIET_DRIFT_DEG since the stillness began is moving: no stair mode ends) */
        if (s->quiet_since == INFINITY || !(-TD_QUIET_DRIFT_DEG <= L->tf - s->quiet_l && L->tf - s->quiet_l <= TD_QUIET_DRIFT_DEG
                                            && -TD_QUIET_DRIFT_DEG <= R->tf - s->quiet_r && R->tf - s->quiet_r <= TD_QUIET_DRIFT_DEG)) {
            if (s->quiet_since == INFINITY)
                s->quiet_since = t;
            s->drift_since = t;
            s->quiet_l = L->tf;
            s->quiet_r = R->tf;
        }
        if (t - s->quiet_since >= P_QUIET_HOLD) {
            td_learn_standing(s, dt);
            if (!(L->dead || R->dead)) {
                w = s->w_stand;
                s->w_stand = w != w ? load : w + dt / (P_REF_TAU + dt) * (load - w);
            }
            return 1;
        }
    } else {
        s->quiet_since = INFINITY;
    }
    return t - s->upright_since >= TD_STAIR_STOP_S && !s->step_to;
}

static void td_learn_seat(td_state *s, double t, double dt, double ll, double lr, int still) {
    td_leg *L = &s->left, *R = &s->right;
    double k, w, load = ll + lr;
    int alive, lc, rc;
    if (still) {
        if (s->seat_since == INFINITY) {
            s->seat_since = t;
            s->seat_low = INFINITY; /* read only once this stillness has lasted: no other reset is needed */
        } else if (t - s->seat_since >= 0.5 * P_QUIET_HOLD) {
            alive = !(L->dead || R->dead);
            if (L->seat != L->seat) {
                L->seat = L->tf;
                R->seat = R->tf;
                s->w_seat = alive ? load : NAN;
                L->seat_load = alive ? ll : NAN;
                R->seat_load = alive ? lr : NAN;
                L->seat_own = R->dead && !L->dead ? ll : NAN;
                R->seat_own = L->dead && !R->dead ? lr : NAN;
            } else {
                k = dt / (P_SEAT_TAU + dt);
                lc = L->contact || L->dead; /* a thigh whose foot is off the floor, the other's down: not on the seat */
                rc = R->contact || R->dead;
                if (lc || !rc)
                    L->seat += k * (L->tf - L->seat);
                if (rc || !lc)
                    R->seat += k * (R->tf - R->seat);
                w = s->w_seat;
                if (alive && (w != w || (TD_SEAT_BAND_LO * w <= load && load <= TD_SEAT_BAND_HI * w))) {
                    s->seat_low = INFINITY;
                    s->w_seat = w != w ? load : w + k * (load - w);
                    L->seat_load = L->seat_load != L->seat_load ? ll : L->seat_load + k * (ll - L->seat_load);
                    R->seat_load = R->seat_load != R->seat_load ? lr : R->seat_load + k * (lr - R->seat_load);
                } else if (alive && load < TD_SEAT_BAND_LO * w && L->contact && R->contact) {
                    /* below the band for P_QUIET_HOLD, both feet down: the seat took more weight; learnt anew */
                    if (s->seat_low == INFINITY) {
                        s->seat_low = t;
                    } else if (t - s->seat_low >= P_QUIET_HOLD) {
                        s->seat_low = INFINITY;
                        s->w_seat = load;
                        L->seat_load = ll;
                        R->seat_load = lr;
                    }
                } else {
                    s->seat_low = INFINITY;
                }
            }
        }
    } else {
        s->seat_since = INFINITY;
    }
}

/* _Detector._seat_off_one_foot: seated, the other insole reading nothing (dead, under P_OFF, or its load unmoved
 * for TD_SEAT_OFF_STILL_S), this foot alone carries TD_SEAT_OFF_ONE_FOOT_FRAC of the standing load and
 * TD_SEAT_OFF_OWN x its own seated load (seat_own beside an insole dead since before the sitting), its load moving */
static int td_seat_off_one_foot(td_state *s, double t, double wt, const td_leg *g, const td_leg *o, int leg,
                                td_transition *out) {
    int alone = s->w_seat != s->w_seat; /* sat down beside a dead insole: this foot's own seated load only */
    double own = alone ? g->seat_own : g->seat_load;
    if (g->dead || g->load < TD_SEAT_OFF_ONE_FOOT_FRAC * wt || g->load < TD_SEAT_OFF_OWN * own
        || t - g->t_anchor > TD_SEAT_OFF_MOVING_S || (alone && !(own < 0.5 * TD_SEATED_LOAD_FRAC * wt)))
        return 0;
    if (!(o->dead || o->load < P_OFF || t - o->t_anchor >= TD_SEAT_OFF_STILL_S))
        return 0;
    td_fire(s, t, TD_WALK, leg, TD_F_FOOT_LOAD, g->load / wt, TD_SEAT_OFF_ONE_FOOT_FRAC, out);
    s->off_foot = leg;
    return 1;
}

/* seated: the feet take the body's weight off the seat, each its share (detector.py _seat_off) */
static int td_seat_off(td_state *s, double t, double ll, double lr, td_transition *out) {
    double ws = s->w_seat, wt = s->w_stand, cut, ref;
    if (wt == wt && (ws < TD_SEATED_LOAD_FRAC * wt || (ws != ws && (s->left.dead || s->right.dead)))
        && (td_seat_off_one_foot(s, t, wt, &s->left, &s->right, TD_LEFT, out)
            || td_seat_off_one_foot(s, t, wt, &s->right, &s->left, TD_RIGHT, out)))
        return 1;
    if (s->left.dead || s->right.dead)
        return 0;
    if (wt == wt) {
        if (!(ws < TD_SEATED_LOAD_FRAC * wt))
            return 0;
        cut = TD_SEAT_OFF_FRAC;
        ref = wt;
    } else if (ws > 0.0) {
        cut = TD_SEAT_OFF_RATIO;
        ref = ws;
        /* or TD_SEAT_OFF_LEAVING_RATIO x it, both thighs TD_SEAT_OFF_LEAVING_DEG off the seat and extending */
        if (TD_SEAT_OFF_LEAVING_RATIO * ws <= ll + lr && ll + lr < cut * ws && s->left.v < 0.0 && s->right.v < 0.0
            && s->left.tf <= s->left.seat - TD_SEAT_OFF_LEAVING_DEG
            && s->right.tf <= s->right.seat - TD_SEAT_OFF_LEAVING_DEG)
            cut = TD_SEAT_OFF_LEAVING_RATIO;
    } else {
        return 0;
    }
    /* each foot TD_SEAT_OFF_OWN x its own seated load and in contact */
    if (ll + lr >= cut * ref && ll >= TD_SEAT_OFF_OWN * s->left.seat_load && lr >= TD_SEAT_OFF_OWN * s->right.seat_load
        && ll >= P_ON && lr >= P_ON && ll + lr >= TD_SEAT_OFF_MIN_ON * P_ON)
        return td_fire(s, t, TD_WALK, TD_BOTH, TD_F_FOOT_LOAD, (ll + lr) / ref, cut, out);
    return 0;
}

/* _Detector._posture_held: in sit, a thigh upright for P_QUIET_HOLD is walk; in walk, both seated and still
 * since the last transition, a foot down, the feet under TD_SIT_LOAD_RATIO x the seated load (or TD_SEATED_LOAD_FRAC
 * of the standing), is sit */
static int td_posture_held(td_state *s, double t, double load, td_transition *out) {
    td_leg *L = &s->left, *R = &s->right;
    double ws = s->w_seat, wt = s->w_stand, since;
    if (s->mode == TD_SIT) {
        if (!(L->tf < L->b - L->h || R->tf < R->b - R->h) || L->vs > P_QUIET_V || R->vs > P_QUIET_V) {
            s->upright_sit = INFINITY; /* (a thigh still flexing: a sit-down under way, read at its onset) */
            return 0;
        }
        if (s->upright_sit == INFINITY)
            s->upright_sit = t;
        if (t - s->upright_sit < P_QUIET_HOLD)
            return 0;
        return td_fire(s, t, TD_WALK, TD_BOTH, TD_F_POSTURE, 0.5 * (L->tf + R->tf), P_BOUNDARY - P_SIT_H, out);
    }
    since = s->seat_since > s->t_last ? s->seat_since : s->t_last; /* Python max(seat_since, t_last) */
    if (t - since < P_QUIET_HOLD || L->dead || R->dead || !(L->contact || R->contact)
        || !(load < TD_SIT_LOAD_RATIO * ws || load < TD_SEATED_LOAD_FRAC * wt))
        return 0;
    if (s->off_foot >= 0 && (s->off_foot == TD_LEFT ? L : R)->load >= TD_RISE_ONE_FOOT_FRAC * wt)
        return 0; /* (a stand-up read on one foot, that foot still carrying a rising foot's share: not sitting) */
    return td_fire(s, t, TD_SIT, TD_BOTH, TD_F_POSTURE, 0.5 * (L->tf + R->tf), P_SEATED_ABOVE, out);
}

static int td_from_posture(td_state *s, double t, td_transition *out) {
    td_leg *L = &s->left, *R = &s->right;
    int seated = L->tf > P_SEATED_ABOVE && R->tf > P_SEATED_ABOVE;
    int first = !s->started, target;
    s->started = 1;
    if (first && s->initial_mode >= 0)
        return 0;
    if (!P_POSTURE)
        return 0;
    target = seated ? TD_SIT : ((s->mode == TD_SIT || first) ? TD_WALK : s->mode);
    if (target == s->mode)
        return 0;
    if (first) {
        s->mode = target;
        s->off_foot = -1;
        return 0;
    }
    return td_fire(s, t, target, TD_BOTH, TD_F_POSTURE, 0.5 * (L->tf + R->tf), P_SEATED_ABOVE, out);
}

static void td_insort(double *a, int *n, double x) {
    int lo = 0, hi = *n, mid, i, j;
    while (lo < hi) { /* bisect.insort_right */
        mid = (lo + hi) / 2;
        if (x < a[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    for (i = *n; i > lo; i--)
        a[i] = a[i - 1];
    a[lo] = x;
    (*n)++;
    if (*n > 2 * TD_ADAPT_KEEP) { /* del a[::2] */
        for (i = 1, j = 0; i < *n; i += 2)
            a[j++] = a[i];
        *n = j;
    }
}

static void td_adapt(td_state *s, int evl, int evr) {
    td_leg *L = &s->left, *R = &s->right, *g;
    double rom, scale, r, x, q95, c, peak;
    int i, ev, n, early;
    if (s->mode != TD_WALK || s->stale)
        return;
    for (i = 0; i < 2; i++) {
        g = i ? R : L;
        ev = i ? evr : evl;
        if (!(ev & TD_HS) || !(g->rom == g->rom) || g->t_swing <= s->t_last)
            continue;
        if (!(g->contra_hs <= TD_LEVEL_CONTRA_DEG * s->scale))
            continue;
        td_insort(s->strides, &s->n_strides, g->rom);
        peak = g->fast && !g->mhf_done ? g->smax : g->theta_mhf; /* an MHF still to come: its peak so far */
        x = peak - g->ref;
        if (x == x)
            td_insort(s->hist[0], &s->n_hist[0], x);
        x = peak - g->theta_hs;
        if (x == x)
            td_insort(s->hist[1], &s->n_hist[1], x);
    }
    n = s->n_strides;
    early = n < P_ADAPT_N;
    if (early && (n < P_ADAPT_EARLY || s->n_hist[0] < TD_ADAPT_Q95_MIN || s->n_hist[1] < TD_ADAPT_Q95_MIN))
        return;
    rom = s->strides[n / 2];
    r = rom / P_ADAPT_ROM;
    r = r > P_ADAPT_MIN ? r : P_ADAPT_MIN; /* max(adapt_min, r) */
    scale = r < 1.0 ? r : 1.0;             /* min(1.0, r) */
@CUTS@    if (early) { /* ICF-1 / ICF-2 only */
        s->icf_scale = scale < 1.0 ? scale : 1.0;
        return;
    }
    s->scale = s->icf_scale = scale < 1.0 ? scale : 1.0;
    td_place_boundary(s);
    (void)q95;
    (void)c;
}

static int td_insole_fault(const td_state *s, td_leg *g, const td_leg *o) {
    double win, d;
    if (g->preload)
        return 1;
    if (g->t_anchor <= g->t_flag)
        return 1;
    if (!g->dead && g->tf > g->b + g->h && o->tf > o->b + o->h) {
        g->thmin = g->raw; /* not while seated: the sitting is no swing, the flexion counts again from here */
        g->thmax = 0.0;
        return 0;
    }
    if (g->anchor < P_ON) {
        win = P_FAULT_WIN;
    } else { /* loaded: not while both thighs move together the same way; once named, dead until it moves */
        if (!g->dead) {
            d = g->tf - o->tf;
            if (-TD_STANDING_SPLIT_DEG <= d && d <= TD_STANDING_SPLIT_DEG && g->v * o->v > 0.0)
                return 0;
        }
        win = P_FAULT_WIN < TD_LOADED_FAULT_S ? P_FAULT_WIN : TD_LOADED_FAULT_S;
    }
    return s->t - g->t_anchor >= win && g->thmax >= P_FAULT_RANGE && (o->t_anchor > g->t_anchor || o->dead);
}

static void td_fault(td_state *s, int k, double t) {
    s->fault_counts[k]++;
    s->fault_t[k] = t;
}

static void td_restart(td_state *s, double t, double thl, double thr, double ll, double lr) {
    s->t = t;
    s->stale = 1;
    s->pend_leg = -1;
    s->fresh_from = t + P_RESYNC;
    s->keep_mode = 0;
    s->spike_since = INFINITY;
    s->spike_l = s->spike_r = NAN;
    s->quiet_since = INFINITY;
    s->upright_since = INFINITY;
    s->seat_since = INFINITY;
    s->upright_sit = INFINITY;
    s->one_since = INFINITY;
    leg_restart(&s->left, t, thl, ll);
    leg_restart(&s->right, t, thr, lr);
}

/* restart as after a gap without re-inferring the mode (an encoder step or held readings are no posture) */
static void td_restart_keeping_mode(td_state *s, double t, double thl, double thr, double ll, double lr,
                                    int dropout) {
    s->samples++;
    s->gaps++;
    if (dropout)
        td_fault(s, TD_FAULT_DROPOUT, t);
    td_restart(s, t, thl, thr, ll, lr);
    s->keep_mode = 1;
}

static void td_spike(td_state *s, double t, double thl, double thr, double ll, double lr, int bad_l,
                     int bad_r) {
    if (s->spike_since != INFINITY && t - s->spike_since > TD_SPIKE_PERSIST_S) {
        s->spike_since = INFINITY; /* not a spike: the angle stepped; accept it as after a gap */
        td_restart_keeping_mode(s, t, thl, thr, ll, lr, 0);
        return;
    }
    s->rejected[TD_R_SPIKE]++;
    if (bad_l)
        td_fault(s, TD_FAULT_ENCODER_LEFT_SPIKE, t);
    if (bad_r)
        td_fault(s, TD_FAULT_ENCODER_RIGHT_SPIKE, t);
    if (s->spike_since == INFINITY)
        s->spike_since = t;
    s->spike_t = t;
    if (bad_l && s->spike_l != s->spike_l) /* the level a thigh jumped to */
        s->spike_l = thl;
    if (bad_r && s->spike_r != s->spike_r)
        s->spike_r = thr;
}

static int td_time_fault(td_state *s, double t) {
    double j;
    if (!(-INFINITY < t && t < INFINITY)) {
        s->rejected[TD_R_NOT_FINITE]++;
        return 0;
    }
    if (s->t == -INFINITY)
        return 1;
    j = s->jump_t;
    if (j == j && 1e-6 <= t - j && t - j <= P_MAX_GAP)
        s->jump_n++;
    else
        s->jump_n = 1;
    s->jump_t = t;
    if (t - s->t > P_MAX_JUMP || t - s->t < -TD_CLOCK_BACK_S) {
        td_fault(s, TD_FAULT_CLOCK_JUMP, t);
        if (s->jump_n >= 3) {
            s->jump_t = NAN;
            s->jump_n = 0;
            s->t = -INFINITY;
            s->t_last = -INFINITY; /* stamps of the old clock */
            s->stop_t = -INFINITY;
            return 1;
        }
        s->rejected[TD_R_TIME_JUMP]++;
        return 0;
    }
    s->rejected[TD_R_TIME_NOT_INCREASING]++;
    return 0;
}

static int td_finite(double x) { return -INFINITY < x && x < INFINITY; }

static void td_reject(td_state *s, double thl, double thr, double ll, double lr) {
    if (!(td_finite(thl) && td_finite(thr) && td_finite(ll) && td_finite(lr)))
        s->rejected[TD_R_NOT_FINITE]++;
    else
        s->rejected[TD_R_ANGLE_RANGE]++;
}

/* -- API ------------------------------------------------------------------------- */
void td_reset(td_state *s) {
    int i;
    s->mode = s->initial_mode >= 0 ? s->initial_mode : TD_WALK;
    s->t = -INFINITY;
    s->fresh_from = INFINITY;
    s->stale = 1;
    s->started = 0;
    s->quiet_since = INFINITY;
    s->drift_since = -INFINITY;
    s->quiet_l = s->quiet_r = 0.0;
    s->upright_since = INFINITY;
    s->stop_t = -INFINITY;
    s->stop_from = TD_WALK;
    s->step_to = 0;
    s->stair_own = 0;
    s->level_seen = 0;
    s->seat_since = s->seat_low = INFINITY;
    s->upright_sit = INFINITY;
    s->one_since = INFINITY;
    s->t_last = -INFINITY;
    s->off_foot = -1;
    s->pend_leg = -1;
    s->left.ref = s->right.ref = P_REF0;
    s->ref_new = 1;
    s->left.seat = s->right.seat = NAN;
    s->left.seat_load = s->right.seat_load = NAN;
    s->left.seat_own = s->right.seat_own = NAN;
    s->left.nm = s->left.nd = s->right.nm = s->right.nd = 0.0; /* the insoles' swing noise is learnt anew */
    s->left.en = s->right.en = 0.0; /* and the encoders' */
    s->en_n = 0.0;
    s->w_stand = NAN;
    s->w_seat = NAN;
    s->left.b = s->right.b = P_BOUNDARY;
    s->left.h = s->right.h = P_SIT_H;
    s->dt_typ = 0.0;
    s->spike_since = INFINITY;
    s->spike_t = INFINITY;
    s->spike_l = s->spike_r = NAN;
    s->keep_mode = 0;
    s->last_in[0] = s->last_in[1] = s->last_in[2] = s->last_in[3] = NAN;
    s->same_since = -INFINITY;
    s->held = 0;
    s->moving_in = 0;
    s->t_in = -INFINITY;
    s->jump_t = NAN;
    s->jump_n = 0;
    for (i = 0; i < TD_N_FAULTS; i++)
        s->fault_t[i] = -INFINITY;
    s->n_strides = 0;
    s->n_hist[0] = s->n_hist[1] = 0;
    s->scale = s->icf_scale = 1.0;
    s->samples = s->gaps = s->transitions = s->decisions = 0;
}

void td_init_mode(td_state *s, int initial_mode) {
    int i;
    td_leg *g;
    for (i = 0; i < 2; i++) {
        g = i ? &s->right : &s->left;
        g->ref = P_REF0;
        g->seat = NAN;
        g->seat_load = NAN;
        g->seat_own = NAN;
        g->b = P_BOUNDARY;
        g->h = P_SIT_H;
        leg_restart(g, 0.0, 0.0, 0.0);
    }
    for (i = 0; i < TD_N_REJECT; i++)
        s->rejected[i] = 0;
    for (i = 0; i < TD_N_FAULTS; i++)
        s->fault_counts[i] = 0;
    s->initial_mode = (initial_mode >= TD_SIT && initial_mode <= TD_STAIR_DESCENT) ? initial_mode : -1;
    td_reset(s);
}

void td_init(td_state *s) { td_init_mode(s, -1); }

int td_update(td_state *s, double t, double thl, double thr, double ll, double lr, td_transition *out) {
    td_transition dummy;
    td_leg *L = &s->left, *R = &s->right;
    int ok, fine, evl, evr, lc, rc, still, bad_l, bad_r, ended, keep;
    double dt, lim, lim_l, lim_r, ae, typ, a, an, aq, inv_dt, dl, dr, step, pl, pr, ql, qr, off, dll, dlr;
    if (!out)
        out = &dummy;
    ok = -180.0 <= thl && thl <= 180.0 && -180.0 <= thr && thr <= 180.0 && td_finite(ll) && td_finite(lr);
    dt = t - s->t;
    fine = 1e-6 <= dt && dt <= P_MAX_JUMP && t < INFINITY;
    if (!ok) {
        td_reject(s, thl, thr, ll, lr);
        return 0;
    }
    if (thl == 0.0 && thr == 0.0 && ll == 0.0 && lr == 0.0) { /* every channel 0: a filled lost reading */
        s->rejected[TD_R_ZERO_FILLED]++;
        return 0;
    }
    if (thl == s->last_in[0] && thr == s->last_in[1] && ll == s->last_in[2] && lr == s->last_in[3]) {
        /* four sensors repeating exactly after a thigh moved into the reading: held readings */
        s->held = s->moving_in && t - s->same_since >= TD_FROZEN_S;
    } else {
        lim = P_QUIET_V * (t - s->t_in);
        dll = ll > 0.0 && s->last_in[2] > 0.0 ? ll - s->last_in[2] : 0.0; /* a switch's edge is no motion */
        dlr = lr > 0.0 && s->last_in[3] > 0.0 ? lr - s->last_in[3] : 0.0;
        s->moving_in = ((thl - s->last_in[0] > lim || s->last_in[0] - thl > lim || thr - s->last_in[1] > lim ||
                         s->last_in[1] - thr > lim) &&
                        (L->v > P_QUIET_V || -L->v > P_QUIET_V || R->v > P_QUIET_V || -R->v > P_QUIET_V)) ||
                       dll > TD_HELD_LOAD_N || -dll > TD_HELD_LOAD_N || dlr > TD_HELD_LOAD_N || -dlr > TD_HELD_LOAD_N;
        s->last_in[0] = thl;
        s->last_in[1] = thr;
        s->last_in[2] = ll;
        s->last_in[3] = lr;
        s->same_since = t;
        if (s->held && fine) { /* the readings come back after a hold: a dropout */
            s->held = 0;
            s->t_in = t;
            td_restart_keeping_mode(s, t, thl, thr, ll > 0.0 ? ll : 0.0, lr > 0.0 ? lr : 0.0, 1);
            return 0;
        }
        s->held = 0;
    }
    s->t_in = t;
    if (!fine) {
        if (!td_time_fault(s, t))
            return 0;
        dt = INFINITY; /* a confirmed clock jump: restart as after a gap */
    }
    if (ll < 0.0) { /* read as 0 N; below the tolerance the insole's zero is off */
        if (ll < P_NEG_TOL)
            td_fault(s, TD_FAULT_INSOLE_LEFT_NEGATIVE, t);
        ll = 0.0;
    }
    if (lr < 0.0) {
        if (lr < P_NEG_TOL)
            td_fault(s, TD_FAULT_INSOLE_RIGHT_NEGATIVE, t);
        lr = 0.0;
    }
    if (dt > P_MAX_GAP) {
        s->samples++;
        if (s->t != -INFINITY) {
            s->gaps++;
            td_fault(s, TD_FAULT_DROPOUT, t);
        }
        td_restart(s, t, thl, thr, ll, lr);
        return 0;
    }
    /* an encoder spike: faster than a thigh can move; within a spike, against where each thigh was heading */
    if (s->spike_since == INFINITY) {
        lim = P_MAX_RATE * dt;
        dl = thl - L->raw;
        dr = thr - R->raw;
    } else {
        step = P_MAX_RATE * (t - s->spike_t); /* one sample at the max rate */
        lim = step + TD_SPIKE_NOISE_DEG + TD_SPIKE_ACC_DPS2 * dt * (2.0 * P_TAU + 0.5 * dt);
        dl = thl - L->raw - L->v * dt;
        dr = thr - R->raw - R->v * dt;
        /* a thigh still on its spike's plateau is still spiking */
        pl = thl - s->spike_l;
        pr = thr - s->spike_r;
        ql = dl - pl; /* the plateau's level against the course */
        qr = dr - pr;
        off = step + TD_SPIKE_NOISE_DEG;
        if (-step <= pl && pl <= step && (ql > off || -ql > off))
            dl = INFINITY;
        if (-step <= pr && pr <= step && (qr > off || -qr > off))
            dr = INFINITY;
    }
    lim_l = lim + TD_SPIKE_NOISE_K * L->en; /* a noisy encoder's own jitter is no spike, nor a spike's end */
    lim_r = lim + TD_SPIKE_NOISE_K * R->en;
    bad_l = dl > lim_l || -dl > lim_l;
    bad_r = dr > lim_r || -dr > lim_r;
    if (bad_l || bad_r) {
        td_spike(s, t, thl, thr, ll, lr, bad_l, bad_r);
        return 0;
    }
    ended = s->spike_since != INFINITY;
    if (ended) {
        s->spike_since = INFINITY;
        s->spike_l = s->spike_r = NAN;
    } else { /* the encoders' noise, from a sample that follows an accepted one (a running mean at first) */
        ae = dt / (TD_ENC_NOISE_TAU_S + dt);
        if (s->en_n * ae < 1.0) {
            s->en_n += 1.0;
            ae = 1.0 / s->en_n;
        }
        leg_learn_noise(L, thl, dt, ae);
        leg_learn_noise(R, thr, dt, ae);
    }
    s->samples++;
    typ = s->dt_typ;
    if (ended) {
        /* the samples between were a spike, not missing: neither a dropout nor the sample period */
    } else if (dt > TD_DROPOUT_RATIO * typ) {
        if (typ > 0.0)
            td_fault(s, TD_FAULT_DROPOUT, t);
        else
            s->dt_typ = dt;
    } else {
        s->dt_typ = typ + 0.01 * (dt - typ);
    }
    s->t = t;
    a = dt / (P_TAU + dt);
    inv_dt = 1.0 / dt;
    an = dt / (TD_SWING_NOISE_TAU_S + dt);
    evl = leg_step(L, t, thl, ll, a, inv_dt, an);
    evr = leg_step(R, t, thr, lr, a, inv_dt, an);
    aq = dt / (TD_STILL_TAU_S + dt); /* stillness is judged on the velocity low-passed once more */
    L->vs += aq * (L->v - L->vs);
    R->vs += aq * (R->v - R->vs);
    if (s->held) { /* held readings: no gait event, no standing */
        evl = evr = 0;
        s->quiet_since = INFINITY;
        s->upright_since = INFINITY;
    }
    if (L->dead) {
        if (!td_insole_fault(s, L, R))
            leg_revive(L, t, ll);
    } else if (td_insole_fault(s, L, R)) {
        leg_die(L);
    }
    if (R->dead) {
        if (!td_insole_fault(s, R, L))
            leg_revive(R, t, lr);
    } else if (td_insole_fault(s, R, L)) {
        leg_die(R);
    }
    if (s->mode != TD_SIT && !(L->contact && R->contact) && !td_left_behind(s, t, L, R))
        td_left_behind(s, t, R, L);
    lc = L->contact || L->dead;
    rc = R->contact || R->dead;
    still = -P_QUIET_V < L->vs && L->vs < P_QUIET_V && -P_QUIET_V < R->vs && R->vs < P_QUIET_V; /* both thighs */
    if (lc && rc) {
        s->one_since = INFINITY;
        if (td_quiet(s, t, dt, ll + lr, still) && (s->mode == TD_STAIR_ASCENT || s->mode == TD_STAIR_DESCENT) && P_ENDS_STAIRS &&
            !s->stale && !s->held) {
            double hold = P_QUIET_HOLD > TD_STEP_TO_HOLD_S ? P_QUIET_HOLD : TD_STEP_TO_HOLD_S, x, cut;
            double since = s->quiet_since > s->drift_since ? s->quiet_since : s->drift_since;
            int ok = 1;
            if (s->step_to) { /* a step-to wearer: quiet standing for hold only */
                x = t - since;
                cut = hold;
            } else if (t - since >= P_QUIET_HOLD) {
                x = t - since;
                cut = P_QUIET_HOLD;
            } else {
                x = t - s->upright_since;
                cut = TD_STAIR_STOP_S;
                ok = x >= TD_STAIR_STOP_S; /* (still, but a thigh drifted: a slow swing, not a stop) */
            }
            if (ok && (!s->step_to || x >= hold)) {
                if (s->stair_own && s->upright_since != INFINITY) {
                    s->stop_t = t;
                    s->stop_from = s->mode;
                }
                return td_fire(s, t, TD_WALK, TD_BOTH, TD_F_STANDING_S, x, cut, out);
            }
        }
    } else {
        s->quiet_since = INFINITY;
        s->upright_since = INFINITY;
        if (lc || rc)
            td_quiet_one(s, t, dt, still);
        else
            s->one_since = INFINITY;
    }
    if (L->tf > L->b + L->h && R->tf > R->b + R->h) /* seated (the wearer's adapted boundary) */
        td_learn_seat(s, t, dt, ll, lr, still);
    else
        s->seat_since = INFINITY;
    if (s->stale) {
        if (t < s->fresh_from)
            return 0;
        s->stale = 0;
        keep = s->keep_mode && s->started; /* at start-up the posture still decides */
        s->keep_mode = 0;
        if (!keep && td_from_posture(s, t, out))
            return 1;
    }
    if (s->mode == TD_SIT && L->seat == L->seat && td_seat_off(s, t, ll, lr, out))
        return 1;
    if ((s->mode == TD_SIT || (s->mode == TD_WALK && s->seat_since != INFINITY)) && td_posture_held(s, t, ll + lr, out))
        return 1;
    if (s->mode == TD_STAIR_ASCENT && (td_level_stance(s, t, L, R, TD_LEFT, out)
                                       || td_level_stance(s, t, R, L, TD_RIGHT, out)))
        return 1;
    if (s->pend_leg >= 0 && td_confirm_descent(s, t, evl, evr, out))
        return 1;
    if (!(evl || evr))
        return 0;
    if ((evl | evr) & (TD_CROSS | TD_RISE | TD_SINK)) {
        evl = td_gate_cross(s, t, evl, L, R, ll + lr);
        evr = td_gate_cross(s, t, evr, R, L, ll + lr);
    }
    if ((evl | evr) & (TD_HS | TD_TO)) {
        int named = td_airborne_other(s, t, evl, L, R); /* left first, as detector.py */
        named |= td_airborne_other(s, t, evr, R, L);
        if (named) {
            lc = L->contact || L->dead;
            rc = R->contact || R->dead;
        }
    }
    if ((evl | evr) & TD_HS) {
        /* Detector._dead_swing: in walk, a dead insole's thigh flexing at TD_DEAD_SWING_DPS swings */
        if (evl & TD_HS)
            L->contra_hs = rc && !td_dead_swing(s, R) ? R->tf - R->ref : td_contra_left(s, t, R);
        if (evr & TD_HS)
            R->contra_hs = lc && !td_dead_swing(s, L) ? L->tf - L->ref : td_contra_left(s, t, L);
        if (P_ADAPT_N)
            td_adapt(s, evl, evr);
    }
    if (evl && td_decide(s, L, TD_LEFT, evl, t, out))
        return 1;
    if (evr && td_decide(s, R, TD_RIGHT, evr, t, out))
        return 1;
    if ((s->mode == TD_STAIR_ASCENT || s->mode == TD_STAIR_DESCENT) && ((evl | evr) & TD_HS)) {
        if ((evl & TD_HS) ? td_level_step(s, t, L, TD_LEFT, out) : td_level_step(s, t, R, TD_RIGHT, out))
            return 1;
    }
    if (s->mode == TD_WALK && ((evl | evr) & TD_HS) && P_STAIR_HS != INFINITY) {
        if ((evl & TD_HS) ? td_stair_step(s, t, L, TD_LEFT, out) : td_stair_step(s, t, R, TD_RIGHT, out))
            return 1;
    }
    if (s->mode == TD_STAIR_DESCENT && ((evl | evr) & TD_TO)) { /* the other's heel strikes unseen in this stance */
        if (evl & TD_TO)
            return leg_unseen_since(R, L->t_hs) ? td_level_toe_off(s, t, L, TD_LEFT, out) : 0;
        return leg_unseen_since(L, R->t_hs) ? td_level_toe_off(s, t, R, TD_RIGHT, out) : 0;
    }
    if (s->mode == TD_WALK && ((evl | evr) & TD_TO)) { /* Detector._dead_lead_descent */
        if (evl & TD_TO)
            return R->dead && !L->dead ? td_dead_lead_descent(s, t, L, R, TD_RIGHT, out) : 0;
        return L->dead && !R->dead ? td_dead_lead_descent(s, t, R, L, TD_LEFT, out) : 0;
    }
    return 0;
}

int td_mode(const td_state *s) { return s->mode; }

int td_stale(const td_state *s) { return s->stale; }

void td_set_mode(td_state *s, int mode) {
    if (mode >= TD_SIT && mode <= TD_STAIR_DESCENT) {
        s->mode = mode;
        s->pend_leg = -1;
        s->started = 1;
        s->quiet_since = s->upright_since = INFINITY; /* a standing under way does not undo it at once */
        s->upright_sit = s->seat_since = INFINITY; /* (nor a posture held: it counts from now) */
        s->stop_t = -INFINITY;
        s->stair_own = 0; /* a stair mode given, not detected */
        s->level_seen = 0;
    }
}

size_t td_state_size(void) { return sizeof(td_state); }

void td_counters(const td_state *s, long long out[17]) {
    int i;
    out[0] = s->samples;
    out[1] = s->gaps;
    out[2] = s->transitions;
    out[3] = s->decisions;
    for (i = 0; i < TD_N_REJECT; i++)
        out[4 + i] = s->rejected[i];
    for (i = 0; i < TD_N_FAULTS; i++)
        out[4 + TD_N_REJECT + i] = s->fault_counts[i];
}

void td_learnt(const td_state *s, double out[6]) {
    out[0] = s->left.ref;
    out[1] = s->right.ref;
    out[2] = s->left.seat;
    out[3] = s->right.seat;
    out[4] = s->scale;
    out[5] = s->icf_scale;
}

long long td_run(td_state *s, long long n, const double *t, const double *thl, const double *thr,
                 const double *ll, const double *lr, signed char *mode_out, signed char *stale_out,
                 long long *tr_index, td_transition *tr_out, long long max_tr) {
    long long i, k = 0;
    td_transition tr;
    for (i = 0; i < n; i++) {
        if (td_update(s, t[i], thl[i], thr[i], ll[i], lr[i], &tr)) {
            if (k < max_tr) {
                if (tr_index)
                    tr_index[k] = i;
                if (tr_out)
                    tr_out[k] = tr;
            }
            k++;
        }
        if (mode_out)
            mode_out[i] = (signed char)s->mode;
        if (stale_out)
            stale_out[i] = (signed char)s->stale;
    }
    return k;
}
"""

if __name__ == "__main__":
    sys.exit(main())
