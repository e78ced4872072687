"""``transition-detector benchmark``: every speed figure in one run, side by side.

Shared machines are noisy: the figures that count are the ratios measured in
the same run.  Sections (each a key of the JSON):

* ``classifiers``  - one decision per call, threshold vs scikit-learn model,
  for each of the six classifiers, the way the detector calls them;
* ``step``         - ``Detector.update()`` per sample (events, features and
  decision), every step and the decision steps apart, per back end;
* ``callgrind``    - instructions per step under valgrind's callgrind
  (difference of two run lengths, so start-up cancels), per back end;
* ``replay``       - samples per second through ``update()``, no file parsing;
* ``export_c``     - the detector exported to C (:mod:`transition_detector.export_c`): ns per step of the
  C batch loop, of ``Detector.update`` on the same samples, and of C called per sample through ctypes;
* ``scaling``      - cost against sample rate (200 Hz - 2 kHz: one step, replay), against recording length
  (streamed replay and streamed ``evaluate``, 10 min - 10 h, each in a fresh process: time and peak RSS;
  the whole-recording replay beside it; ``evaluate FILE`` on a long CSV, streamed and read whole), and
  ``evaluate`` on one process against every core;
* ``ros``          - a separate publisher process at 1, 2 and 5 kHz into the
  detector node, latency to a third process, drops, CPU, per executor.

Per-call times include the ``perf_counter_ns`` pair around the call; its own
cost is measured (``timer_floor_ns``) and shown, not subtracted.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .config import load_config
from .detector import Detector
from .modes import TRANSITIONS

__all__ = ["run_benchmark", "FIELDS"]

#: top-level JSON fields (a test checks them)
FIELDS = ("machine", "command", "quick", "timer_floor_ns", "classifiers", "step", "callgrind", "replay", "export_c",
          "scaling", "ros")
#: the course of the scaling runs (39 s, six labelled changes), repeated for longer streams
SCALING_COURSE = "stand:2,sit:4,walk:6,stairs_up:8,walk:6,ramp_up:6,ramp_down:6,walk_fast:6,stairs_down:8,walk:4"


def _stats_ns(x: np.ndarray) -> dict:
    return {"n": int(len(x)), "median_ns": float(np.median(x)), "p99_ns": float(np.percentile(x, 99)),
            "p99_9_ns": float(np.percentile(x, 99.9)), "max_ns": float(np.max(x))}


def _machine() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform(), "numpy": np.__version__}


def _timer_floor(n: int = 20000) -> float:
    pc = time.perf_counter_ns
    f = (lambda x: x)
    out = np.empty(n)
    for i in range(n):
        t0 = pc()
        f(1.0)
        out[i] = pc() - t0
    return float(np.median(out))


def bench_classifiers(config, calls: int, warmup: int = 1000) -> dict:
    from .classifiers import model_decider, threshold_decider

    pc = time.perf_counter_ns
    res = {}
    for spec in TRANSITIONS:
        cfg = config.classifiers[spec.name]
        rng = np.random.default_rng(0)
        lo, hi = (-20.0, 60.0) if spec.feature != "icf3" else (-200.0, 200.0)
        xs = rng.uniform(lo, hi, calls).tolist()
        row = {"feature": spec.feature, "algorithm": cfg.algorithm}
        decisions = {}
        for backend, decide in (("threshold", threshold_decider(cfg.intervals)), ("model", model_decider(cfg))):
            for x in xs[:warmup]:
                decide(x)
            t = np.empty(calls)
            d = []
            for i, x in enumerate(xs):
                t0 = pc()
                r = decide(x)
                t[i] = pc() - t0
                d.append(r)
            row[backend] = _stats_ns(t)
            decisions[backend] = d
        row["ratio_median"] = row["model"]["median_ns"] / row["threshold"]["median_ns"]
        row["identical_decisions"] = decisions["threshold"] == decisions["model"]
        res[spec.name] = row
    return res


def _long_recording(minutes: float, rate_hz: float):
    from .synth import Subject, simulate

    course = "stand:2,sit:4,walk:6,stairs_up:8,walk:6,ramp_up:6,ramp_down:6,walk_fast:6,stairs_down:8,walk:4"
    recs = []
    total = 0.0
    seed = 0
    while total < minutes * 60:
        r = simulate(course, Subject(name="bench", rate_hz=rate_hz), seed=seed)
        recs.append(r)
        total += r.duration_s + 1.0 / rate_hz
        seed += 1
    # one continuous stream: shift each piece after the previous one
    ts, cols = [], [[], [], [], []]
    off = 0.0
    for r in recs:
        ts.append(r.t_s - r.t_s[0] + off)
        off = ts[-1][-1] + 1.0 / rate_hz
        for c, a in zip(cols, (r.thigh_left_deg, r.thigh_right_deg, r.load_left_n, r.load_right_n)):
            c.append(a)
    return np.concatenate(ts), [np.concatenate(c) for c in cols]


def bench_steps(config, t, cols, max_steps: int) -> dict:
    pc = time.perf_counter_ns
    n = min(len(t), max_steps)
    rows = list(zip(t[:n].tolist(), *(c[:n].tolist() for c in cols)))
    out = {}
    for backend in ("threshold", "model"):
        det = Detector(config, backend=backend)
        upd = det.update
        for r in rows[:2000]:
            upd(*r)
        det.reset()
        times = np.empty(n)
        dec = np.zeros(n, dtype=bool)
        trs = np.zeros(n, dtype=bool)
        last = 0
        for i, r in enumerate(rows):
            t0 = pc()
            tr = upd(*r)
            times[i] = pc() - t0
            if det.decisions != last:
                dec[i] = True
                last = det.decisions
                trs[i] = tr is not None
        out[backend] = {"all": _stats_ns(times), "decision_steps": _stats_ns(times[dec]) if dec.any() else None,
                        "transition_steps": _stats_ns(times[trs]) if trs.any() else None,
                        "transitions": det.transitions}
        if backend == "threshold":
            # the same steps timed with this thread's CPU clock: preemption by other
            # processes on a shared machine does not count (the clock itself costs more)
            det.reset()
            tt = time.thread_time_ns
            cpu = np.empty(n)
            for i, r in enumerate(rows):
                t0 = tt()
                upd(*r)
                cpu[i] = tt() - t0
            floor = np.empty(20000)
            for i in range(20000):
                t0 = tt()
                floor[i] = tt() - t0
            out[backend]["all_thread_cpu"] = _stats_ns(cpu)
            out[backend]["thread_cpu_clock_floor_ns"] = float(np.median(floor))
    out["decision_step_ratio_median"] = (out["model"]["decision_steps"]["median_ns"]
                                         / out["threshold"]["decision_steps"]["median_ns"])
    return out


def bench_replay(config, t, cols) -> dict:
    det = Detector(config)
    rows = list(zip(t.tolist(), *(c.tolist() for c in cols)))
    upd = det.update
    best = None
    for _ in range(3):
        det.reset()
        t0 = time.perf_counter()
        for r in rows:
            upd(*r)
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    return {"samples": len(rows), "seconds_best_of_3": best, "samples_per_s": len(rows) / best,
            "recording_s": float(t[-1] - t[0])}


def bench_callgrind(t, cols, steps=(2000, 42000), calls=None) -> dict:
    """Instructions under callgrind, by the difference of two run lengths (start-up
    cancels), with ``PYTHONHASHSEED=0`` so both runs execute the same code."""
    vg = shutil.which("valgrind")
    if not vg:
        return {"skipped": "valgrind not installed"}
    # enough extra work in the longer run that it dwarfs the run-to-run noise of start-up
    calls = calls or {"threshold": (10000, 210000), "model": (200, 1200)}
    res: dict = {"method": f"(instructions of the longer run - the shorter) / extra steps or calls; "
                           f"steps {steps[0]} vs {steps[1]}, decisions {calls}"}
    env = dict(os.environ, PYTHONHASHSEED="0")
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "rec.npy"
        np.save(data, np.vstack([t[: steps[1]]] + [c[: steps[1]] for c in cols]))
        for what in ("steps", "decide"):
            for backend in ("threshold", "model"):
                n1, n2 = steps if what == "steps" else calls[backend]
                counts = []
                for n in (n1, n2):
                    out = Path(tmp) / f"cg.{what}.{backend}.{n}"
                    p = subprocess.run([vg, "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable,
                                        "-m", "transition_detector._callgrind_target", what, backend, str(n),
                                        str(data)],
                                       capture_output=True, text=True, timeout=3600, env=env)
                    if p.returncode != 0:
                        return {"skipped": f"callgrind failed: {p.stderr[-300:]}"}
                    counts.append(_callgrind_total(out))
                res.setdefault(what, {})[backend] = (counts[1] - counts[0]) / (n2 - n1)
    res["steps"]["ratio"] = res["steps"]["model"] / res["steps"]["threshold"]
    res["decide"]["ratio"] = res["decide"]["model"] / res["decide"]["threshold"]
    res["at_1_ghz_1_ipc_us"] = {f"step_{b}": res["steps"][b] / 1000.0 for b in ("threshold", "model")}
    res["at_1_ghz_1_ipc_us"].update({f"decision_{b}": res["decide"][b] / 1000.0 for b in ("threshold", "model")})
    return res


def _callgrind_total(path: Path) -> int:
    for line in path.read_text().splitlines():
        if line.startswith("totals:") or line.startswith("summary:"):
            return int(line.split()[1])
    raise RuntimeError(f"{path}: no totals line")


def bench_export_c(n: int) -> dict:
    """:func:`transition_detector.export_c.bench`: the C detector's ns per step beside Python's, same samples."""
    if not shutil.which("gcc"):
        return {"skipped": "gcc not installed"}
    from .export_c import bench

    return bench(n)


def _block(rate_hz: float):
    """The scaling course at ``rate_hz``: (duration of one block in s, rows with labels, the recording)."""
    from .synth import Subject, simulate

    rec = simulate(SCALING_COURSE, Subject(name="scaling", rate_hz=rate_hz), seed=0)
    rows = list(zip(rec.t_s.tolist(), rec.thigh_left_deg.tolist(), rec.thigh_right_deg.tolist(),
                    rec.load_left_n.tolist(), rec.load_right_n.tolist(), [int(m) for m in rec.mode]))
    return float(rec.t_s[-1] - rec.t_s[0]) + 1.0 / rate_hz, rows, rec


def synthetic_stream(seconds: float, rate_hz: float = 1000.0, block=None):
    """A labelled stream ``seconds`` long, made on the fly (the scaling course again and again, each time
    later; ``block`` = :func:`_block`'s result, made here if None): constant memory whatever its length."""
    dur, rows, _ = block or _block(rate_hz)
    n = int(round(seconds * rate_hz))
    k = 0
    while n > 0:
        off = k * dur
        for r in rows[:n]:
            yield (r[0] + off, r[1], r[2], r[3], r[4], r[5])
        n -= len(rows)
        k += 1


def bench_by_rate(config, rates=(200.0, 500.0, 1000.0, 2000.0), steps: int = 20000, repeats: int = 3) -> list:
    """Per rate: one step's median (ns, wall clock) and the replay of the whole course (CPU time, best of
    ``repeats``)."""
    pc = time.perf_counter_ns
    out = []
    for rate in rates:
        dur, rows, _ = _block(rate)
        det = Detector(config)
        upd = det.update
        m = min(steps, len(rows))
        times = np.empty(m)
        for i, r in enumerate(rows[:m]):
            t0 = pc()
            upd(r[0], r[1], r[2], r[3], r[4])
            times[i] = pc() - t0
        best = math.inf
        for _ in range(repeats):  # CPU time of this process: another process holding the core does not count
            det.reset()
            t0 = time.process_time()
            for r in rows:
                upd(r[0], r[1], r[2], r[3], r[4])
            best = min(best, time.process_time() - t0)
        out.append({"rate_hz": rate, "samples": len(rows), "recording_s": dur,
                    "step_median_ns": float(np.median(times)),
                    "replay_cpu_s": best, "replay_ns_per_sample": best / len(rows) * 1e9,
                    "replay_cpu_s_per_recording_hour": best / dur * 3600.0})
    return out


def _peak_rss_mb() -> float:
    """This process's peak resident set (``VmHWM``; ``ru_maxrss`` would include the parent's, inherited
    through fork and exec), MB."""
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _stream_child(kind: str, seconds: float) -> dict:
    """In a fresh process: replay (``replay``), replay and score (``evaluate``) a synthetic stream, or replay
    and score it as one materialised recording (``materialised``); time and peak RSS."""
    from .evaluation import evaluate_stream, replay, replay_stream, score
    from .recording import Recording

    config = load_config()
    det = Detector(config)
    block = _block(1000.0)
    rss0 = _peak_rss_mb()
    t0, c0 = time.perf_counter(), time.process_time()
    res: dict = {"kind": kind, "recording_s": seconds}
    if kind == "replay":
        n = trs = 0
        for _, tr, _ in replay_stream(synthetic_stream(seconds, block=block), det):
            n += 1
            trs += tr is not None
        res.update(samples=n, transitions=trs)
    elif kind == "evaluate":
        sc, n = evaluate_stream(synthetic_stream(seconds, block=block), det)
        res.update(samples=n, labelled=sum(t.labelled for t in sc.per.values()),
                   detected=sum(t.detected for t in sc.per.values()), false=sc.total_false)
    else:
        cols = list(zip(*synthetic_stream(seconds, block=block)))
        rec = Recording(np.asarray(cols[0]), *(np.asarray(c) for c in cols[1:5]),
                        mode=np.asarray(cols[5], dtype=np.int8), name="materialised")
        del cols
        rep = replay(rec, det)
        sc = score(rec, rep.transitions, rep.mode)
        res.update(samples=len(rec), labelled=sum(t.labelled for t in sc.per.values()),
                   detected=sum(t.detected for t in sc.per.values()), false=sc.total_false)
    res.update(wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0, rss_at_start_mb=rss0,
               peak_rss_mb=_peak_rss_mb())
    res["ns_per_sample"] = res["wall_s"] / max(res["samples"], 1) * 1e9
    res["cpu_ns_per_sample"] = res["cpu_s"] / max(res["samples"], 1) * 1e9
    return res


def bench_by_length(lengths_s, materialised_s, progress=print) -> list:
    """Each (kind, length) in a fresh process (``python -m transition_detector.benchmark stream KIND S``)."""
    out = []
    runs = [(k, s) for s in lengths_s for k in ("replay", "evaluate")] + [("materialised", s) for s in materialised_s]
    for kind, secs in runs:
        progress(f"  {kind} of a {secs / 60:g} min stream ...")
        p = subprocess.run([sys.executable, "-m", "transition_detector.benchmark", "stream", kind, str(secs)],
                           capture_output=True, text=True, timeout=3600)
        if p.returncode != 0:
            out.append({"kind": kind, "recording_s": secs, "error": p.stderr[-300:]})
            continue
        out.append(json.loads(p.stdout))
    return out


def write_long_csv(path: str | Path, seconds: float, rate_hz: float = 1000.0) -> int:
    """:func:`synthetic_stream` written row by row as a recording CSV (``write_csv``'s format, constant
    memory); returns the number of rows."""
    from .modes import Mode
    from .recording import COLUMNS, MODE_COLUMN

    labels = [m.label for m in Mode]
    n = 0
    with open(path, "w", newline="") as fh:
        fh.write(",".join(COLUMNS + (MODE_COLUMN,)) + "\n")
        for t, a, b, c, d, m in synthetic_stream(seconds, rate_hz):
            fh.write(f"{t:.6f},{a:.4f},{b:.4f},{c:.4f},{d:.4f},{labels[m]}\n")
            n += 1
    return n


def write_long_bag(root: str | Path, seconds: float, rate_hz: float = 1000.0) -> int:
    """:func:`synthetic_stream` written as the recorder writes a bag (:class:`~transition_detector.bagio.BagWriter`:
    joint state, both insoles, the ground truth when it changes; received 0.2 ms after the stamp, a chunk
    a second); returns the number of samples."""
    from rosbags.typesys import Stores, get_typestore

    from msg_bridge.contract import JOINT_NAMES, JOINT_TOPIC, LOAD_TOPICS, RAD_PER_DEG, TRUTH_TOPIC

    from .bagio import BagWriter
    from .modes import Mode

    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    names = ("builtin_interfaces/msg/Time", "std_msgs/msg/Header", "geometry_msgs/msg/Vector3",
             "geometry_msgs/msg/Wrench")
    Time, Header, V3, Wrench = (T[k] for k in names)
    zero = V3(x=0.0, y=0.0, z=0.0)
    topics = {JOINT_TOPIC: ("sensor_msgs/msg/JointState", None), TRUTH_TOPIC: ("std_msgs/msg/String", None),
              **{t: ("geometry_msgs/msg/WrenchStamped", None) for t in LOAD_TOPICS}}
    Path(root).mkdir(parents=True)
    bw = BagWriter(Path(root), topics)
    n, prev = 0, None
    for t, a, b, c, d, m in synthetic_stream(seconds, rate_hz):
        ns = 1_000_000_000_000 + int(round(t * 1e9))
        if m != prev:
            bw.write(TRUTH_TOPIC, store.serialize_cdr(T["std_msgs/msg/String"](data=Mode(m).label),
                                                      "std_msgs/msg/String"), ns)
            prev = m
        h = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="")
        for topic, load in zip(LOAD_TOPICS, (c, d)):
            force = V3(x=0.0, y=0.0, z=load)
            w = T["geometry_msgs/msg/WrenchStamped"](header=h, wrench=Wrench(force=force, torque=zero))
            bw.write(topic, store.serialize_cdr(w, "geometry_msgs/msg/WrenchStamped"), ns + 100_000)
        js = T["sensor_msgs/msg/JointState"](header=h, name=list(JOINT_NAMES),
                                             position=np.array([a * RAD_PER_DEG, b * RAD_PER_DEG]),
                                             velocity=np.zeros(2), effort=np.zeros(0))
        bw.write(JOINT_TOPIC, store.serialize_cdr(js, "sensor_msgs/msg/JointState"), ns + 200_000)
        n += 1
        if n % int(rate_hz) == 0:
            bw.flush()
    bw.close()
    return n


def _file_child(how: str, path: str) -> dict:
    """In a fresh process: ``evaluate PATH`` (:func:`~transition_detector.pipeline.evaluate`) streamed or read
    whole; time, peak RSS and a digest of the JSON it gives."""
    import hashlib

    from . import bagio, recording  # noqa: F401 - imported before the start figure, as the run needs them
    from .pipeline import evaluate, evaluation_items

    Detector.from_yaml()
    items, n, src = evaluation_items([path])
    rss0 = _peak_rss_mb()
    t0, c0 = time.perf_counter(), time.process_time()
    run = evaluate(items, n, src, jobs=1, stream=how == "streamed")
    res = {"how": how, "streamed": run.streamed, "wall_s": time.perf_counter() - t0,
           "cpu_s": time.process_time() - c0, "rss_at_start_mb": rss0, "peak_rss_mb": _peak_rss_mb()}
    d = run.to_dict()
    res.update(samples=d["per_recording"][0]["samples"], labelled=d["total"]["labelled"],
               detected=d["total"]["detected"], false=d["total"]["false"],
               json_sha256=hashlib.sha256(json.dumps(d).encode()).hexdigest())
    return res


def bench_evaluate_files(lengths_s=(3600.0, 14400.0), rate_hz: float = 1000.0, progress=print,
                         kind: str = "csv") -> list:
    """``evaluate FILE`` on a generated CSV (``kind="csv"``) or bag (``"bag"``) of each length (written to a
    temporary folder, then deleted), streamed and read whole, each in a fresh process
    (``python -m transition_detector.benchmark file streamed|whole PATH``): time, peak RSS (``VmHWM``),
    and whether both gave the very same JSON."""
    out = []
    for secs in lengths_s:
        with tempfile.TemporaryDirectory(prefix="td-bench-") as tmp:
            path = Path(tmp) / (f"long_{secs:g}s.csv" if kind == "csv" else f"long_{secs:g}s")
            progress(f"  writing a {secs / 60:g} min {kind} at {rate_hz:g} Hz ...")
            rows = (write_long_csv if kind == "csv" else write_long_bag)(path, secs, rate_hz)
            size = sum(f.stat().st_size for f in ([path] if kind == "csv" else path.rglob("*.mcap")))
            row = {"kind": kind, "recording_s": secs, "rate_hz": rate_hz, "rows": rows, "file_mb": size / 2**20}
            for how in ("streamed", "whole"):
                progress(f"  evaluate {path.name} ({how}) ...")
                p = subprocess.run([sys.executable, "-m", "transition_detector.benchmark", "file", how, str(path)],
                                   capture_output=True, text=True, timeout=7200)
                row[how] = json.loads(p.stdout) if p.returncode == 0 else {"error": p.stderr[-300:]}
        s, w = row["streamed"], row["whole"]
        if "error" not in s and "error" not in w:
            row["identical_json"] = s["json_sha256"] == w["json_sha256"]
            row["rss_ratio_whole_to_streamed"] = w["peak_rss_mb"] / s["peak_rss_mb"]
        out.append(row)
    return out


def bench_evaluate_jobs(subjects: int) -> dict:
    """``evaluate --synthetic N`` on one process and on every core: wall time, identical results."""
    from .pipeline import evaluate, evaluation_items

    items, n, src = evaluation_items([], synthetic=subjects, seed=1000)
    res = {"subjects": subjects, "cores": os.cpu_count(), "load_average_before": os.getloadavg()[0]}
    dicts = {}
    for jobs in (1, os.cpu_count() or 1):
        t0 = time.perf_counter()
        run = evaluate(items, n, src, jobs=jobs)
        res[f"jobs_{jobs}_s"] = time.perf_counter() - t0
        dicts[jobs] = run.to_dict()
    res["identical"] = len({json.dumps(d, sort_keys=True) for d in dicts.values()}) == 1
    res["speedup"] = res["jobs_1_s"] / res[f"jobs_{os.cpu_count() or 1}_s"]
    return res


def bench_scaling(config, quick: bool, progress=print) -> dict:
    progress("scaling: cost against sample rate ...")
    out = {"by_rate": bench_by_rate(config, steps=5000 if quick else 20000, repeats=1 if quick else 3)}
    progress("scaling: cost against recording length ...")
    lengths = (30.0, 120.0) if quick else (600.0, 3600.0, 36000.0)
    out["by_length"] = bench_by_length(lengths, (120.0,) if quick else (600.0, 3600.0), progress)
    progress("scaling: evaluate FILE on a long CSV, streamed and read whole ...")
    # 1 h of CSV and 2 min of bag here (~2 min in all, 1 GB read whole); docs/BENCHMARKS.md's 4 h CSV and
    # 10 min bag are bench_evaluate_files((3600.0, 14400.0)) and bench_evaluate_files((600.0,), kind="bag")
    out["evaluate_file"] = (bench_evaluate_files((120.0,) if quick else (3600.0,), progress=progress)
                            + bench_evaluate_files((30.0,) if quick else (120.0,), progress=progress, kind="bag"))
    progress("scaling: evaluate on one process and on every core ...")
    out["evaluate_jobs"] = bench_evaluate_jobs(4 if quick else 12)
    return out


def run_benchmark(quick: bool = False, progress=print) -> dict:
    """Every figure without ROS; the ``ros`` section is the ROS side's
    (``transition_detector.rostools.bench_ros.bench_ros``), which the command line adds."""
    config = load_config()
    res: dict = {"machine": _machine(), "command": "transition-detector benchmark" + (" --quick" if quick else ""),
                 "quick": quick}
    progress("timer floor ...")
    res["timer_floor_ns"] = _timer_floor()
    calls = 2000 if quick else 20000
    progress(f"classifiers: {calls} calls each, both back ends ...")
    res["classifiers"] = bench_classifiers(config, calls, warmup=200 if quick else 1000)
    progress("long recording (1 kHz) ...")
    t, cols = _long_recording(0.5 if quick else 5.0, 1000.0)
    progress(f"detector steps ({len(t)} samples) ...")
    res["step"] = bench_steps(config, t, cols, 20000 if quick else 300000)
    progress("replay throughput ...")
    res["replay"] = bench_replay(config, t, cols)
    if quick:
        res["callgrind"] = {"skipped": "--quick"}
    else:
        progress("callgrind (a few minutes) ...")
        res["callgrind"] = bench_callgrind(t, cols)
    progress("C export: ns per step beside Python's ...")
    res["export_c"] = bench_export_c(20000 if quick else 200000)
    res["scaling"] = bench_scaling(config, quick, progress)
    return res


def write_json(res: dict, path: str) -> None:
    if path == "-":
        json.dump(res, sys.stdout, indent=2)
        print()
        return
    from .evaluation import write_json_atomic

    write_json_atomic(res, path)


if __name__ == "__main__":  # the scaling runs' child: python -m transition_detector.benchmark stream KIND SECONDS
    if sys.argv[1:2] == ["file"] and len(sys.argv) == 4 and sys.argv[2] in ("streamed", "whole"):
        print(json.dumps(_file_child(sys.argv[2], sys.argv[3])))
        sys.exit(0)
    if sys.argv[1:2] != ["stream"] or len(sys.argv) != 4:
        sys.exit("usage: python -m transition_detector.benchmark stream replay|evaluate|materialised SECONDS\n"
                 "       python -m transition_detector.benchmark file streamed|whole PATH")
    print(json.dumps(_stream_child(sys.argv[2], float(sys.argv[3]))))
