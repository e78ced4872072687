"""Every text table and markdown report the package prints or writes.

The pictures are the other half of reporting: :mod:`transition_detector.plotting`.
Functions here take the data the pipelines return (:mod:`transition_detector.pipeline`)
and return strings (or write a report file); they compute nothing new.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from ._atomic import atomic_write
from .training import ALGORITHMS

__all__ = ["score_table", "print_evaluation", "training_report", "write_training_report", "crossval_table",
           "evaluation_lines", "demo_detection_line", "benchmark_table", "interval_text", "unused_text",
           "unused_warning"]


# -- scores ---------------------------------------------------------------------

def _fmt(x, digits: int) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def score_table(score) -> str:
    """A :class:`~transition_detector.evaluation.Score`'s per-transition table as plain text."""
    d = score.to_dict()
    lines = [
        f"window [-{score.window[0]:g} s, +{score.window[1]:g} s]   recordings {score.recordings}   "
        f"duration {score.duration_s:.1f} s   steady state {score.steady_s:.1f} s",
        f"{'transition':<28}{'n':>5}{'acc %':>8}{'med delay s':>13}{'worst s':>9}{'false':>7}{'false/h':>9}",
    ]
    for name, r in d["transitions"].items():
        lines.append(
            f"{name:<28}{r['labelled']:>5}{_fmt(r['accuracy_pct'], 1):>8}{_fmt(r['delay_median_s'], 3):>13}"
            f"{_fmt(r['delay_worst_s'], 3):>9}{r['false']:>7}{_fmt(r['false_per_hour'], 2):>9}"
        )
    tot = d["total"]
    acc = 100.0 * tot["detected"] / tot["labelled"] if tot["labelled"] else None
    lines.append(
        f"{'all':<28}{tot['labelled']:>5}{_fmt(acc, 1):>8}{'':>13}{'':>9}{tot['false']:>7}"
        f"{_fmt(tot['false_per_hour'], 2):>9}"
    )
    lines.append(f"steady-state mode accuracy {_fmt(tot['steady_state_mode_accuracy_pct'], 2)} %")
    return "\n".join(lines)


#: how :func:`unused_text` names each count of :func:`transition_detector.pipeline.bag_unused` (one, several)
_UNUSED_WORDS = {
    "files_cut_short": ("file cut short", "files cut short"),
    "regions_skipped": ("damaged region skipped", "damaged regions skipped"),
    "messages_undecodable": ("message that did not decode", "messages that did not decode"),
    "messages_short_of_metadata": ("message fewer than metadata.yaml lists", "messages fewer than metadata.yaml lists"),
    "joint_states_without_hip_joints": ("joint state without the hip joints", "joint states without the hip joints"),
    "unknown_labels": ("unknown ground-truth label", "unknown ground-truth labels"),
    "samples_repeated_stamp": ("joint sample with a repeated stamp", "joint samples with a repeated stamp"),
    "samples_without_fresh_load": ("joint sample without a fresh load", "joint samples without a fresh load"),
}


def unused_text(unused: dict, per_topic: bool = True) -> str:
    """A bag's ``per_recording[].unused`` as one phrase: each non-zero count with its reason (and, with
    ``per_topic``, the messages per topic), or ``nothing``."""
    parts = []
    for key, (one, many) in _UNUSED_WORDS.items():
        v = unused.get(key) or 0
        n = sum(v.values()) if isinstance(v, dict) else v
        if n:
            topics = " (" + ", ".join(f"{t} {k}" for t, k in v.items()) + ")" if per_topic and isinstance(v, dict) \
                else ""
            parts.append(f"{n} {one if n == 1 else many}{topics}")
    if not parts and unused.get("problems"):  # e.g. a metadata.yaml that does not parse
        parts = list(unused["problems"])
    return ", ".join(parts) or "nothing"


def _bags_unused(run, per_topic: bool = True) -> tuple[list[tuple[str, str]], list[str]]:
    """``([(bag, what it could not use)], [bags that used everything])`` in input order."""
    lossy, clean = [], []
    for e in run.per_recording:
        if "unused" in e:
            text = unused_text(e["unused"], per_topic)
            if text == "nothing":
                clean.append(e["recording"])
            else:
                lossy.append((e["recording"], text))
    return lossy, clean


def _unused_lines(run) -> list[str]:
    lossy, clean = _bags_unused(run)
    if not lossy and not clean:
        return []
    lines = ["read from the bags but not used (JSON: per_recording[].unused):"]
    lines += [f"  {name}: {text}" for name, text in lossy]
    if clean:
        more = ", ..." if len(clean) > 6 else ""
        lines.append(f"  nothing, in {len(clean)} bag(s): " + ", ".join(clean[:6]) + more)
    return lines


def unused_warning(run) -> str | None:
    """The one-line warning ``evaluate`` prints on stderr when a bag held anything it could not use."""
    lossy, clean = _bags_unused(run, per_topic=False)
    if not lossy:
        return None
    named = "; ".join(f"{name}: {text}" for name, text in lossy[:6]) + ("; ..." if len(lossy) > 6 else "")
    return (f"transition-detector evaluate: warning: {len(lossy)} of {len(lossy) + len(clean)} bag(s) held "
            f"what could not be used: {named}")


def evaluation_lines(run) -> list[str]:
    """What ``evaluate`` prints about an :class:`~transition_detector.pipeline.EvaluationRun`."""
    lines = [f"source: {run.source}; back end {run.backend}; config {run.config_source}", score_table(run.total)]
    if run.compared is not None:
        mm = run.backend_mismatches
        lines.append(f"back ends threshold and model: "
                     f"{'identical events' if not mm else 'DIFFER on ' + ', '.join(mm)} on {run.compared} recordings")
    if run.live_total is not None:
        lines.append(f"live output of the detector node recorded in {run.live_total.recordings} bag(s):")
        lines.append(score_table(run.live_total))
        lines.append("live and replayed detection: " + (
            "agree event for event (same transitions, same sample stamps)" if not run.live_mismatches
            else "DIFFER on " + ", ".join(run.live_mismatches)))
    return lines + _unused_lines(run)


def print_evaluation(run, json_path: str | None = None, plots: list | tuple = ()) -> int:
    """Print an evaluation (to stderr when ``json_path`` is ``-``: stdout is then the JSON only),
    write its JSON, name its plots; returns the exit code
    (:attr:`transition_detector.pipeline.EvaluationRun.returncode`)."""
    say = (lambda *a: print(*a, file=sys.stderr)) if json_path == "-" else print
    for line in evaluation_lines(run):
        say(line)
    if json_path == "-":
        json.dump(run.to_dict(), sys.stdout, indent=2)
        print()
    elif json_path:
        atomic_write(json_path, json.dumps(run.to_dict(), indent=2) + "\n", make_parents=False)
        print(f"wrote {json_path}")
    for p in plots:
        say(f"plot {p}")
    warning = unused_warning(run)
    if warning:
        print(warning, file=sys.stderr)
    return run.returncode


def demo_detection_line(tr, changes) -> str:
    """One transition of the offline demo, with its delay after the nearest label of its kind."""
    near = min(changes, key=lambda c: abs(c.t_s - tr.t_s) if c.name == tr.name else math.inf, default=None)
    delay = f"delay {tr.t_s - near.t_s:+.3f} s" if near is not None and near.name == tr.name else "no label"
    return (f"  t={tr.t_s:7.3f} s  {tr.name:<24} {tr.feature}={tr.value:7.2f} ({cut_text(tr)}, "
            f"{tr.leg} leg)  {delay}")


def cut_text(tr) -> str:
    """The cut that decided, with its unit; ICF-3's cut is the sign of the thigh velocity."""
    from .modes import FEATURE_UNITS

    if tr.feature == "icf3" and abs(tr.threshold) < 0.5:
        return "cut ≈ 0 °/s (sign of θ̇)"
    unit = {"deg": "°", "deg/s": "°/s"}.get(FEATURE_UNITS.get(tr.feature, ""), "")
    if tr.feature == "standing_s":
        unit = " s"
    return f"cut {tr.threshold:.2f}{unit}"


def crossval_table(folds: list[dict]) -> str:
    """False transitions per held-out recording and contact shift (markdown)."""
    heads = list(folds[0]["by_shift"])
    lines = ["| held-out recording | " + " | ".join(f"false ({h})" for h in heads) + " |",
             "|---|" + "---|" * len(heads)]
    for f in folds:
        lines.append(f"| {f['held_out']} | " + " | ".join(str(f["by_shift"][h]["false"]) for h in heads) + " |")
    tot = {h: sum(f["by_shift"][h]["false"] for f in folds) for h in heads}
    lines.append("| all | " + " | ".join(str(tot[h]) for h in heads) + " |")
    return "\n".join(lines)


# -- training -------------------------------------------------------------------

def _pct(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.1f}"


def interval_text(feature: str, lo: float, hi: float) -> str:
    """``lo < feature <= hi``, open ends written as one-sided cuts."""
    if hi == math.inf:
        return f"{feature} > {lo:.3f}"
    if lo == -math.inf:
        return f"{feature} <= {hi:.3f}"
    return f"{lo:.3f} < {feature} <= {hi:.3f}"


def _cut_text(ch: dict) -> str:
    cond = " or ".join(interval_text(ch["feature"], lo, hi) for lo, hi in ch["intervals"])
    for g in ch["gates"]:
        cond += " **and** " + " or ".join(interval_text(g["feature"], lo, hi) for lo, hi in g["intervals"])
    return cond


def _accuracy_rows(res) -> list[str]:
    by: dict = {}
    for row in res.table:
        by.setdefault(row["transition"], {})[row["algorithm"]] = row
    kept = {n: ch["algorithm"] for n, ch in res.chosen.items()}
    for n, ch in res.chosen.items():
        for g in ch["gates"]:
            kept[f"{n}.{g['feature']}"] = g["algorithm"]
    lines = []
    for name, rows in by.items():
        cells = []
        for a, r in rows.items():
            c = f"{100 * r['train_bal_acc']:.1f} / {_pct(r['test_bal_acc'])}"
            cells.append(f"**{c}**" if kept.get(name) == a else c)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def _kept_rows(res) -> list[str]:
    lines = []
    for name, ch in res.chosen.items():
        c = res.counts[name]
        lines.append(f"| {name} | {ch['algorithm']} | {_cut_text(ch)} | {100 * ch['agreement_with_model']:.2f} % | "
                     f"{c['train_pos']}/{c['train_neg']} | {c['test_pos']}/{c['test_neg']} |")
    return lines


def _gate_lines(res) -> list[str]:
    gates = [(n, g) for n, ch in res.chosen.items() for g in ch["gates"]]
    if not gates:
        return []
    lines = ["", "Gates (a box: the paper's feature and these must all agree):", ""]
    for n, g in gates:
        lines.append(f"* {n}: {g['feature']} ({g['algorithm']}, trained on {g['trained_on']}); of the "
                     f"{g['candidates_neg']} negatives the primary cut lets through it rejects "
                     f"{g['candidates_neg_rejected']}.")
    return lines


def _moved_lines(res) -> list[str]:
    if not any("synthetic_only" in m for m in res.moved.values()):
        return []
    lines = ["", "What the real recordings moved (real negatives = events of real walking, standing, ...):",
             "", "| transition | synthetic only | with real data | real negatives | inside (synthetic only → "
             "with real) | real max / p95 |", "|---|---|---|---|---|---|"]
    for name, m in res.moved.items():
        if "synthetic_only" not in m:
            continue
        f = res.chosen[name]["feature"]
        a = " or ".join(interval_text(f, lo, hi) for lo, hi in m["synthetic_only"])
        b = " or ".join(interval_text(f, lo, hi) for lo, hi in m["with_real"])
        mx = f"{m['real_negative_max']:.2f} / {m['real_negative_p95']:.2f}" if "real_negative_max" in m else "–"
        lines.append(f"| {name} | {a} | {b} | {m['real_negatives']} | "
                     f"{m['real_negatives_inside_synthetic_only']} → {m['real_negatives_inside_final']} | {mx} |")
    return lines


def training_report(res, origin: str, vals: dict) -> str:
    """``training_report.md`` without its figure links: accuracies, kept cuts, gates, validation."""
    lines = ["# Training report", "", f"Data: {origin}.", "",
             "Split by recording (synthetic and real separately): "
             + ", ".join(f"{k} {len(v)}" for k, v in res.split.items()) + ".", "",
             "Weighted balanced accuracy per algorithm (train / test recordings); **bold** = kept. "
             "Rows `a.b` are the gate on feature `b` of transition `a`, trained on the events `a`'s cut lets through.",
             "",
             "| classifier | " + " | ".join(a.replace("_", " ") for a in ALGORITHMS) + " |",
             "|---|" + "---|" * len(ALGORITHMS)]
    lines += _accuracy_rows(res)
    lines += ["", "Kept classifier, deployed cut and event counts (train pos/neg, test pos/neg):", "",
              "| transition | algorithm | transition when | agreement with model | train | test |",
              "|---|---|---|---|---|---|"]
    lines += _kept_rows(res) + _gate_lines(res) + _moved_lines(res)
    for kind, val in vals.items():
        lines += ["", f"Whole state machine on the held-back {kind} recordings (threshold back end):", "", "```",
                  score_table(val), "```"]
    return "\n".join(lines) + "\n"


def write_training_report(run, out: str | Path) -> str:
    """Draw the feature figures and write ``training_report.md`` for a
    :class:`~transition_detector.pipeline.TrainRun`; returns the report's text."""
    from .plotting import plot_feature_distribution

    out = Path(out)
    res = run.result
    figures = {name: plot_feature_distribution(name, res.data[name], ch, out / "figures" / f"{name}.png")
               for name, ch in res.chosen.items()}
    report = training_report(res, run.origin, run.validation)
    report += "\nFeature distributions (the events each classifier was trained on, and its cut):\n\n" + "".join(
        f"![{name}](figures/{p.name})\n" for name, p in figures.items())
    atomic_write(out / "training_report.md", report)
    return report


# -- benchmark ------------------------------------------------------------------

def _bench_core_lines(res: dict) -> list[str]:
    L = [f"machine: {res['machine']['cpu']}, {res['machine']['cores']} cores, Python {res['machine']['python']}",
         f"timer floor (perf_counter_ns pair + call): {res['timer_floor_ns']:.0f} ns", "",
         "one decision, one sample (ns)           threshold med/p99     model med/p99        ratio  same",
         ]
    for name, r in res["classifiers"].items():
        a, b = r["threshold"], r["model"]
        L.append(f"  {name:<24} {r['algorithm'][:14]:<14} {a['median_ns']:6.0f} /{a['p99_ns']:6.0f}   "
                 f"{b['median_ns']:8.0f} /{b['p99_ns']:8.0f}   {r['ratio_median']:6.0f}x  "
                 f"{'yes' if r['identical_decisions'] else 'NO'}")
    L += ["", "detector step, update() (us)       median    p99   p99.9     max      n"]
    for backend in ("threshold", "model"):
        parts = ("all", "decision_steps", "transition_steps") + (("all_thread_cpu",) if backend == "threshold" else ())
        for part in parts:
            s = res["step"][backend][part]
            L.append(f"  {backend:<9} {part:<16}   {s['median_ns'] / 1e3:7.2f} {s['p99_ns'] / 1e3:6.2f} "
                     f"{s['p99_9_ns'] / 1e3:7.2f} {s['max_ns'] / 1e3:7.1f} {s['n']:7d}")
    L.append(f"  decision steps, model / threshold median: {res['step']['decision_step_ratio_median']:.0f}x; "
             f"all_thread_cpu = the threshold steps timed with the thread's CPU clock "
             f"(its own cost {res['step']['threshold']['thread_cpu_clock_floor_ns']:.0f} ns)")
    r = res["replay"]
    L += ["", f"replay: {r['samples']} samples ({r['recording_s'] / 60:.1f} min at 1 kHz) in "
              f"{r['seconds_best_of_3']:.3f} s = {r['samples_per_s']:,.0f} samples/s"]
    return L


def _bench_callgrind_lines(cg: dict) -> list[str]:
    if "skipped" in cg:
        return [f"callgrind: skipped ({cg['skipped']})"]
    return [f"callgrind instructions per decision (walk_to_stair_ascent): threshold {cg['decide']['threshold']:,.0f}, "
            f"model {cg['decide']['model']:,.0f} ({cg['decide']['ratio']:.0f}x)",
            f"callgrind instructions per detector step (1 kHz course): threshold {cg['steps']['threshold']:,.0f}, "
            f"model {cg['steps']['model']:,.0f} ({cg['steps']['ratio']:.2f}x); at 1 GHz and 1 instruction per "
            f"cycle: {cg['at_1_ghz_1_ipc_us']['step_threshold']:.1f} us vs "
            f"{cg['at_1_ghz_1_ipc_us']['step_model']:.1f} us per step"]


def _bench_ros_lines(ros: dict) -> list[str]:
    if "skipped" in ros:
        return [f"ROS: skipped ({ros['skipped']})"]
    L = ["", "through ROS (publisher process -> detector node -> this process; 'bare' = three raw "
             "subscriptions doing nothing, the floor)",
         "  variant            rate Hz  s  achieved  drops  det CPU %  proc p99 us  one-hop p50/p99 ms  "
         "transition p50/p99/max ms (n)"]
    for row in ros["runs"]:
        if "error" in row:
            L.append(f"  {row['executor']:<18} {row['rate_hz']:7.0f}  error: {row['error']}")
            continue
        h, tr = row["one_hop_ms"], row["transition_ms"]
        trs = (f"{tr['p50']:.2f}/{tr['p99']:.2f}/{tr['max']:.2f} ({tr['n']})" if tr["n"] else "none")
        drops = "-" if row["drops"] is None else str(row["drops"])
        proc = "-" if row["processing_p99_us"] != row["processing_p99_us"] else f"{row['processing_p99_us']:.1f}"
        L.append(f"  {row['executor']:<18} {row['rate_hz']:7.0f} {row['seconds']:3.0f} {row['achieved_hz']:9.0f} "
                 f"{drops:>6} "
                 f"{row['detector_cpu_pct']:10.1f} {proc:>12}  "
                 f"{h['p50']:.2f}/{h['p99']:.2f}          {trs}")
    return L


def benchmark_table(res: dict) -> str:
    """Every figure of ``transition-detector benchmark`` as plain text."""
    lines = _bench_core_lines(res) + _bench_scaling_lines(res) + _bench_callgrind_lines(res["callgrind"])
    lines += _bench_ros_lines(res["ros"]) + _bench_latency_lines(res.get("latency"))
    return "\n".join(lines)


def _bench_scaling_lines(res: dict) -> list[str]:
    """The ``export_c`` and ``scaling`` sections as plain text."""
    L = []
    c = res.get("export_c", {})
    if "skipped" in c:
        L.append(f"C export: skipped ({c['skipped']})")
    elif c:
        L += ["", f"detector step, C export vs Python, same {c['n']} samples (ns per step): C batch loop "
                  f"{c['c_ns_per_step']:.0f}, Python Detector.update {c['python_ns_per_step']:.0f} "
                  f"({c['python_ns_per_step'] / c['c_ns_per_step']:.0f}x), C per sample via ctypes "
                  f"{c['c_via_ctypes_ns_per_step']:.0f}"]
    sc = res.get("scaling")
    if not sc:
        return L
    L += ["", "cost against sample rate (the scaling course, 39 s):",
          "  rate Hz  samples  step median ns  replay CPU ns/sample  replay CPU s per recorded hour"]
    for r in sc["by_rate"]:
        L.append(f"  {r['rate_hz']:7.0f} {r['samples']:8d} {r['step_median_ns']:15.0f} "
                 f"{r['replay_ns_per_sample']:21.0f} {r['replay_cpu_s_per_recording_hour']:31.1f}")
    L += ["", "cost against recording length (1 kHz, each run in a fresh process):",
          "  kind           length      samples   wall s  CPU s  CPU ns/sample  peak RSS MB (before the run)"]
    for r in sc["by_length"]:
        if "error" in r:
            L.append(f"  {r['kind']:<13} {r['recording_s'] / 60:7.0f} min  error: {r['error']}")
            continue
        L.append(f"  {r['kind']:<13} {r['recording_s'] / 60:7.1f} min {r['samples']:11d} {r['wall_s']:8.1f} "
                 f"{r['cpu_s']:6.1f} {r['cpu_ns_per_sample']:14.0f}  {r['peak_rss_mb']:7.1f} "
                 f"({r['rss_at_start_mb']:.1f})")
    L += _bench_evaluate_file_lines(sc.get("evaluate_file") or [])
    j = sc["evaluate_jobs"]
    many = j[f"jobs_{j['cores']}_s"]
    L.append(f"evaluate --synthetic {j['subjects']} (load average {j['load_average_before']:.1f}): "
             f"--jobs 1 {j['jobs_1_s']:.1f} s, --jobs {j['cores']} "
             f"{many:.1f} s ({j['speedup']:.2f}x), identical results: "
             f"{'yes' if j['identical'] else 'NO'}")
    return L


def _bench_evaluate_file_lines(rows: list) -> list[str]:
    """``scaling.evaluate_file`` (:func:`transition_detector.benchmark.bench_evaluate_files`) as plain text:
    per generated file, ``evaluate FILE`` streamed and read whole, and whether both gave the same JSON."""
    if not rows:
        return []
    L = ["", "evaluate FILE, streamed (no --plot) and read whole (1 kHz, each run in a fresh process):",
         f"  {'kind':<5} {'length':>9} {'samples':>11} {'file MB':>8}   streamed wall s  CPU s  peak RSS MB (before)"
         "   whole wall s  CPU s  peak RSS MB (before)  same JSON"]
    for r in rows:
        cells = []
        for how, width in (("streamed", 15), ("whole", 12)):
            x = r.get(how) or {"error": "not run"}
            if "error" in x:
                last = (x["error"].strip().splitlines() or ["?"])[-1]
                cells.append(f"{'error: ' + last:<{width + 29}}")
                continue
            rss = f"{x['peak_rss_mb']:.1f} ({x['rss_at_start_mb']:.1f})"
            cells.append(f"{x['wall_s']:{width}.1f}{x['cpu_s']:7.1f}  {rss:<20}")
        same = {True: "yes", False: "NO"}.get(r.get("identical_json"), "-")
        if "error" not in (r.get("streamed") or {"error": 1}) and not r["streamed"].get("streamed"):
            same += " (the streamed run read it whole)"
        L.append(f"  {r['kind']:<5} {r['recording_s'] / 60:5.1f} min {r['rows']:11d} {r['file_mb']:8.1f}   "
                 f"{cells[0]}   {cells[1]}  {same}")
    return L


def _bench_latency_lines(lat: dict | None) -> list[str]:
    """The latency section of the benchmark table (empty when it did not run)."""
    if not lat or not lat.get("latency"):
        return []
    return ["", "latency, sample stamp -> /locomotion/transition received by another process (detector publishing "
            "on every sample; bridge and recorder running):"] + ["  " + line for line in latency_lines(lat)]


def latency_lines(res: dict) -> list[str]:
    """The figures of ``python -m transition_detector.rostools.bench_latency`` as plain text: per rate the
    latency, the one hop and the floor loop; the node's step with and without a transition; housekeeping."""
    nan = float("nan")
    out = [f"{'rate':>6} {'samples':>8} {'p50 ms':>7} {'p99 ms':>7} {'max ms':>7} {'>2 ms %':>8}   "
           f"{'hop p50':>7} {'hop p99':>7} {'hop >2 ms %':>11}   "
           f"{'floor p50':>9} {'floor p99':>9} {'floor max':>9} {'floor >2 ms %':>13}"]
    for r in res.get("latency", []):
        la, fl, hop = r.get("latency", {}), r.get("floor", {}), r.get("one_hop", {})
        if not la.get("n"):
            out.append(f"{r.get('rate_hz', nan):6.0f}  no samples received: {r.get('log_tail', '')[-500:]}")
            continue
        out.append(f"{r['rate_hz']:6.0f} {la['n']:8d} {la['p50_ms']:7.3f} {la['p99_ms']:7.3f} {la['max_ms']:7.2f} "
                   f"{la['over_2ms_pct']:8.3f}   {hop.get('p50_ms', nan):7.3f} {hop.get('p99_ms', nan):7.3f} "
                   f"{hop.get('over_2ms_pct', nan):11.3f}   {fl['p50_ms']:9.3f} {fl['p99_ms']:9.3f} "
                   f"{fl['max_ms']:9.2f} {fl['over_2ms_pct']:13.3f}")
    if res.get("latency"):
        out.append(f"floor: {res['latency'][0]['floor_kind']}, 1 kHz, run beside each rate")
    st = res.get("step") or {}
    for k, v in st.items():  # the variants, in the order measured
        if isinstance(v, dict) and "transition_step_median_us" in v:
            out.append(f"step emitting a transition, {k}: median {v['transition_step_median_us']:.1f} µs "
                       f"(p90 {v['transition_step_p90_us']:.1f}, n {v['transition_steps']}); "
                       f"a step without: {v['plain_step_median_us']:.1f} µs")
    h = st.get("housekeeping")
    if h:
        out.append(f"housekeeping: check {h['check_median_us']:.1f} µs ({h['checks_per_s']:.0f}/s), executor pass "
                   f"{h['executor_pass_median_us']:.1f} µs (1/s): {h['cpu_pct_of_a_core']:.2f} % of a core")
    return out
