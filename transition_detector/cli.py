"""``transition-detector`` command line: demo, simulate, train, evaluate, crossval, robustness, benchmark,
bag-info, echo.

Dispatch only: parse the arguments, call the pipeline (:mod:`transition_detector.pipeline`,
:func:`transition_detector.robustness.run_robustness`, :mod:`transition_detector.benchmark`), print what
:mod:`transition_detector.reporting` makes of its result, and turn errors into exit codes.  The ROS side
(``rostools.demo``, ``rostools.bench_ros``, ``rostools.echo``) is imported only by the commands that need ROS.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Sequence

from .classifiers import BACKENDS
from .errors import TransitionDetectorError

__all__ = ["main"]

#: the demo's default output folders: through ROS (``make demo`` clears it first) and ``--offline``
DEMO_OUT, OFFLINE_OUT = "out/demo", "out/demo_offline"


def _seed(text: str) -> int:
    """A seed: an integer >= 0 (numpy refuses negative seeds)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{v}: a seed must be >= 0")
    return v


def _finite(text: str) -> float:
    """A finite number (NaN and infinity refused)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r}: a finite number is needed")
    return v


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", help="thresholds YAML (default: the packaged config/thresholds.yaml)")
    p.add_argument("--backend", choices=BACKENDS, default="threshold",
                   help="classifier back end (default: threshold)")


def _add_demo(sub) -> None:
    d = sub.add_parser("demo", help="the simulated eWalk through the ROS nodes (or --offline), scored")
    d.add_argument("--offline", action="store_true", help="no ROS: replay the simulated course through the core")
    d.add_argument("--speed", type=_finite, default=1.0, help="ROS demo: simulation speed, x real time (default 1)")
    d.add_argument("--course", help="course, e.g. 'stand:2,sit:3,walk:6,stairs_up:8' (default: the demo course)")
    d.add_argument("--rate", type=_finite, default=None,
                   help="sample rate in Hz (default 200 through ROS, 1000 offline)")
    d.add_argument("--seed", type=_seed, default=7)
    d.add_argument("--out", default=None, help=f"folder for the recording, plot and JSON (default {DEMO_OUT}; "
                   f"--offline: {OFFLINE_OUT}, its files named demo_offline*, so neither overwrites the other)")
    _add_config_args(d)


def _add_inspect(sub) -> None:
    b = sub.add_parser("bag-info", help="what a bag holds: topics, types, counts, rates, duration, stamp gaps")
    b.add_argument("bag", help="rosbag2 folder, the recorder's folder of parts, or one .mcap file")
    e = sub.add_parser("echo", help="print a live topic, one line per message, in the package's units "
                       "(loopback DDS, ROS_DOMAIN_ID as set or 57)")
    e.add_argument("topic", help="e.g. /ewalk/joint_states, /ewalk/insole/left, /locomotion/mode, "
                   "/locomotion/transition, /diagnostics")
    e.add_argument("--count", type=int, metavar="N", help="stop after N messages (exit 1 if --timeout ends first)")
    e.add_argument("--timeout", type=_finite, metavar="S", help="stop after S seconds (exit 1 if nothing arrived)")


def _add_simulate(sub) -> None:
    s = sub.add_parser("simulate", help="write a synthetic labelled recording CSV")
    s.add_argument("output", help="CSV path to write")
    s.add_argument("--course", help="course string (default: the demo course)")
    s.add_argument("--rate", type=_finite, default=200.0, help="sample rate in Hz (default 200)")
    s.add_argument("--seed", type=_seed, default=0, help="seed of the subject and the course")
    s.add_argument("--random-course", action="store_true", help="a random course with every transition")


def _add_train(sub) -> None:
    t = sub.add_parser("train", help="fit the six classifiers and write thresholds YAML + models")
    t.add_argument("inputs", nargs="*", help="labelled real recordings (CSV, bags, Camargo trials or folders), "
                   "trained together with the synthetic population")
    t.add_argument("--synthetic", type=int, default=50, metavar="N",
                   help="virtual subjects added to the inputs (default 50; 0 = inputs only)")
    t.add_argument("--seed", type=_seed, default=0, help="population and split seed (default 0)")
    t.add_argument("--repeats", type=int, default=2, help="times each transition appears per synthetic subject")
    t.add_argument("--real-weight", type=float, default=1.0, metavar="W",
                   help="total weight of the real recordings' events relative to the synthetic ones of the "
                        "same class (default 1)")
    t.add_argument("--augment-shifts", default="", metavar="S,S,...",
                   help="also train on copies of the synthetic recordings with every foot contact moved by these "
                        "seconds (insole timing error, e.g. -0.05,0.05; default none)")
    t.add_argument("--out", required=True, help="output folder (required: the packaged config/ is never "
                   "overwritten unasked; `make thresholds` passes --out config)")
    t.add_argument("--config", help="YAML whose detector: section to keep (default: the packaged one)")
    t.add_argument("--quiet", action="store_true")


def _add_evaluate(sub) -> None:
    e = sub.add_parser("evaluate", help="replay recordings sample by sample and score the transitions")
    e.add_argument("inputs", nargs="*", help="CSV files, rosbag2 folders, Camargo .mat trials or folders")
    e.add_argument("--synthetic", type=int, metavar="N", help="evaluate on N fresh virtual subjects instead")
    e.add_argument("--seed", type=_seed, default=1000, help="seed of the synthetic subjects (default 1000)")
    e.add_argument("--rate", type=_finite, help="sample rate of synthetic subjects (default: each its own)")
    e.add_argument("--rom-range", nargs=2, type=_finite, metavar=("LO", "HI"),
                   help="synthetic subjects' range-of-motion scale (misalignment), e.g. 0.5 0.8")
    e.add_argument("--warmup", type=int, default=0, metavar="STEPS",
                   help="synthetic courses start with this many level-walking steps (what adaptation learns from)")
    e.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a detector: parameter, e.g. --set adapt_min_strides=0 (repeatable)")
    e.add_argument("--window", nargs=2, type=_finite, metavar=("BEFORE", "AFTER"), default=None,
                   help="tolerance around each labelled change, s (default 1.0 1.5)")
    e.add_argument("--json", metavar="PATH", help="write the scores as JSON ('-' for stdout); per bag, what it "
                   "held that could not be used, by reason: per_recording[].unused")
    e.add_argument("--plot", metavar="PNG", help="draw angles, loads, events and modes; reads each recording "
                   "whole (without --plot a CSV or bag is streamed row by row in bounded memory, same scores)")
    e.add_argument("--compare-backends", action="store_true",
                   help="also run the other back end and check every event is identical")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    e.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="worker processes for several recordings (default 0 = every core; 1 = this process)")
    _add_config_args(e)


def _add_crossval(sub) -> None:
    c = sub.add_parser("crossval", help="leave one real recording out: train without it, score it")
    c.add_argument("inputs", nargs="+", help="labelled real recordings (CSV, bags, Camargo trials or folders)")
    c.add_argument("--synthetic", type=int, default=50, metavar="N", help="virtual subjects in every fold (50)")
    c.add_argument("--seed", type=_seed, default=0)
    c.add_argument("--shifts", default="-0.05,0,0.05", metavar="S,S,...",
                   help="score the held-out recording with its contacts moved by these seconds (default -0.05,0,0.05)")
    c.add_argument("--json", metavar="PATH", help="write every fold as JSON")
    c.add_argument("--quiet", action="store_true")
    c.add_argument("--config", help="YAML whose detector: section to keep (default: the packaged one)")


def _add_robustness(sub) -> None:
    r = sub.add_parser("robustness", help="false transitions against contact-timing error, and sensor faults")
    r.add_argument("inputs", nargs="*", help="recordings: Camargo trials (ik/*.mat or their folder), labelled CSV "
                   "files or bags (files or folders); default: ../shared/data/camargo_gt21 when present")
    r.add_argument("--synthetic", type=int, default=10, metavar="N", help="held-out virtual subjects (default 10)")
    r.add_argument("--seed", type=_seed, default=1000, help="seed of the synthetic subjects and perturbations")
    r.add_argument("--out", default="out/robustness", help="folder for timing_curve.md/.png, faults.md, JSON")
    r.add_argument("--quick", action="store_true", help="shifts of 0 and +-50 ms only, no jitter runs")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_config_args(r)


def _add_benchmark(sub) -> None:
    b = sub.add_parser("benchmark", help="speed: threshold vs model per classifier, per step, replay, through ROS")
    b.add_argument("--quick", action="store_true", help="short runs (seconds, not minutes), no callgrind")
    b.add_argument("--json", metavar="PATH", help="write every figure as JSON ('-' for stdout)")
    b.add_argument("--plot", metavar="PNG", help="per-classifier figure, both back ends, log scale")
    b.add_argument("--no-ros", action="store_true", help="skip the through-ROS runs")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="transition-detector",
        description="Locomotion-mode transition detection for a hip exoskeleton (sit/walk/stairs).",
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    _add_demo(sub)
    _add_simulate(sub)
    _add_train(sub)
    _add_evaluate(sub)
    _add_crossval(sub)
    _add_robustness(sub)
    _add_benchmark(sub)
    _add_inspect(sub)
    x = sub.add_parser("export-c", add_help=False,
                       help="write the detector as one C99 source and header (export-c --help for its options)")
    x.add_argument("rest", nargs=argparse.REMAINDER)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["export-c"]:  # its own options (export_c.main parses them)
        from .export_c import main as export_main

        return export_main(argv[1:])
    args = _parser().parse_args(argv)
    try:
        return {"demo": _demo, "simulate": _simulate, "train": _train, "evaluate": _evaluate,
                "benchmark": _benchmark, "robustness": _robustness, "crossval": _crossval,
                "export-c": _export_c, "bag-info": _bag_info, "echo": _echo}[args.cmd](args)
    except TransitionDetectorError as err:
        print(f"transition-detector {args.cmd}: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # a file or folder the user named: one line, not a traceback
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        print(f"transition-detector {args.cmd}: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


# -- commands: each calls a pipeline, prints what reporting makes of it ---------------

def _export_c(args) -> int:
    from .export_c import main as export_main

    return export_main(args.rest)


def _overrides(items: Sequence[str]) -> dict[str, float]:
    """``KEY=VALUE`` pairs for ``detector:`` parameters (checked by the config)."""
    out = {}
    for it in items:
        key, sep, val = it.partition("=")
        if not sep:
            raise TransitionDetectorError(f"--set {it!r}: expected KEY=VALUE")
        try:
            out[key.strip()] = float(val)
        except ValueError:
            raise TransitionDetectorError(f"--set {it!r}: {val!r} is not a number") from None
    return out


def _benchmark(args) -> int:
    from .benchmark import run_benchmark, write_json
    from .plotting import plot_benchmark
    from .reporting import benchmark_table

    progress = lambda m: print(m, file=sys.stderr)  # noqa: E731
    res = run_benchmark(quick=args.quick, progress=progress)
    if args.no_ros:
        res["ros"] = {"skipped": "--no-ros"}
    else:
        from .rostools.bench_ros import ros_section  # the ROS side, only when asked for

        res["ros"] = ros_section(args.quick, progress=progress)
        if not args.quick:  # stamp -> transition on every sample at 1 and 2 kHz, beside the machine's floor
            from .rostools.bench_latency import run as latency_runs

            res["latency"] = latency_runs(progress=progress)
    print(benchmark_table(res))
    if args.json:
        write_json(res, args.json)
    if args.plot:
        print(f"plot {plot_benchmark(res, args.plot)}")
    return 0


def _crossval(args) -> int:
    from .evaluation import write_json_atomic
    from .pipeline import crossval
    from .reporting import crossval_table

    folds = crossval(args.inputs, synthetic=args.synthetic, seed=args.seed, shifts=args.shifts, config=args.config,
                     quiet=args.quiet)
    print(crossval_table(folds))
    if args.json:
        write_json_atomic({"folds": folds, "synthetic": args.synthetic, "seed": args.seed}, args.json,
                          make_parents=False)
        print(f"wrote {args.json}")
    return 0


def _robustness(args) -> int:
    from .config import load_config
    from .detector import Detector
    from .robustness import run_robustness
    from .sources import Progress, expand_inputs

    if args.synthetic < 0 or args.seed < 0:
        raise TransitionDetectorError("robustness: --synthetic and --seed must be >= 0")
    cfg = load_config(args.config)
    Detector(cfg, backend=args.backend)  # fail here, with the config's own error, not inside the harness
    paths = None
    others: list = []
    if args.inputs:  # only what is named: Camargo trials by the Camargo reader, the rest as recordings
        found = expand_inputs(args.inputs)
        paths = [p for p in found if p.suffix == ".mat"]
        others = [p for p in found if p.suffix != ".mat"]
    kw = {"shifts_s": (-0.05, 0.0, 0.05), "jitter_s": (0.0,), "jitter_only_s": ()} if args.quick else {}
    try:
        res = run_robustness(camargo_paths=paths, synthetic_n=args.synthetic, seed=args.seed, out_dir=args.out,
                             make_detector=lambda: Detector(cfg, backend=args.backend), recording_paths=others,
                             progress=Progress(1, "robustness", enabled=not args.quiet), **kw)
    except ValueError as err:
        raise TransitionDetectorError(f"robustness: {err}") from None
    print(res["timing_table"])
    print()
    print(res["fault_table"])
    print("wrote " + ", ".join(str(f) for f in res["files"].values()) + f" ({res['seconds']['total']:.0f} s)")
    return 0


def _simulate(args) -> int:
    from .pipeline import simulate_to_csv

    rec, subj = simulate_to_csv(args.output, course=args.course, rate=args.rate, seed=args.seed,
                                random_course=args.random_course)
    print(f"wrote {args.output}: {len(rec)} samples, {rec.duration_s:.1f} s at {subj.rate_hz:g} Hz, "
          f"{len(rec.changes())} labelled transitions")
    return 0


def _demo(args) -> int:
    from .synth import DEMO_COURSE

    if not args.offline:
        if not 0.05 <= args.speed <= 50:
            raise TransitionDetectorError(f"--speed: {args.speed}; allowed 0.05..50")
        from .rostools.demo import run  # the ROS side, only for the ROS demo

        return run(args.course or DEMO_COURSE, args.rate or 200.0, args.seed, Path(args.out or DEMO_OUT), args.backend,
                   args.config, speed=args.speed)
    return _offline_demo(args)


def _offline_demo(args) -> int:
    from .evaluation import write_json_atomic
    from .pipeline import offline_demo
    from .plotting import plot_replay
    from .recording import write_csv
    from .reporting import demo_detection_line, score_table

    rate = args.rate or 1000.0
    out = Path(args.out or OFFLINE_OUT)
    demo = offline_demo(args.course, rate, args.seed, args.backend, args.config, on_start=lambda rec: print(
        f"simulated eWalk: {rec.duration_s:.1f} s at {rate:g} Hz, {len(rec.changes())} labelled transitions; "
        f"detector back end {args.backend}"))
    rec, rep = demo.recording, demo.replay
    changes = rec.changes()
    for tr in rep.transitions:
        print(demo_detection_line(tr, changes))
    print(score_table(demo.score))
    csv, scores, png = (out / f"demo_offline{x}" for x in (".csv", "_scores.json", ".png"))
    write_csv(rec, csv)
    write_json_atomic(demo.score.to_dict(), scores)
    plot_replay(rec, rep, png, title="demo course, simulated eWalk (offline)",
                sit_boundary_deg=demo.sit_boundary_deg)
    print(f"Outputs (offline: no ROS, no bag) in {out}/:\n  recording  {csv}   (transition-detector evaluate {csv})"
          f"\n  scores     {scores}\n  plot       {png}")
    return 0


def _bag_info(args) -> int:
    from .baginfo import bag_info, format_bag_info

    info = bag_info(args.bag)
    print(format_bag_info(info))
    if info.problems:
        print(f"transition-detector bag-info: error: {args.bag} is damaged: {info.problems[0]}"
              + (f" (and {len(info.problems) - 1} more, listed above)" if len(info.problems) > 1 else ""),
              file=sys.stderr)
        return 2
    return 0


def _echo(args) -> int:
    from .rostools.echo import run  # the ROS side, only for this command

    return run(args.topic, count=args.count, timeout_s=args.timeout)


def _train(args) -> int:
    from .pipeline import train_to_folder
    from .reporting import write_training_report

    run = train_to_folder(args.inputs, args.out, synthetic=args.synthetic, seed=args.seed, repeats=args.repeats,
                          real_weight=args.real_weight, augment_shifts=args.augment_shifts, config=args.config,
                          quiet=args.quiet, command="transition-detector train " + " ".join(_argv_tail()))
    report = write_training_report(run, run.out)
    if not args.quiet:
        print(report)
    out = run.out
    print(f"wrote {out / 'thresholds.yaml'}, {out / 'models'}/, {out / 'training_report.md'} "
          f"({run.seconds:.1f} s)")
    return 0


def _argv_tail() -> list[str]:
    argv = sys.argv[1:]
    return argv[1:] if argv and argv[0] == "train" else argv


def _evaluate(args) -> int:
    from .pipeline import evaluate, evaluation_items
    from .plotting import ReplayPlots
    from .reporting import print_evaluation

    items, n, source = evaluation_items(args.inputs, synthetic=args.synthetic, seed=args.seed, rate=args.rate,
                                        rom_range=args.rom_range, warmup=args.warmup)
    plots = ReplayPlots(args.plot, backend=args.backend) if args.plot else None
    run = evaluate(items, n, source, backend=args.backend, config=args.config, overrides=_overrides(args.set),
                   window=args.window, compare_backends=args.compare_backends, plotter=plots, quiet=args.quiet,
                   jobs=args.jobs)
    return print_evaluation(run, args.json, plots.paths if plots else [])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
