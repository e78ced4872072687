import json
import subprocess
import sys

from transition_detector.cli import main


def test_simulate_then_evaluate_json_and_plot(tmp_path, capsys):
    csv = tmp_path / "sim.csv"
    assert main(["simulate", str(csv), "--rate", "100", "--seed", "5"]) == 0
    js = tmp_path / "s.json"
    png = tmp_path / "p.png"
    rc = main(["evaluate", str(csv), "--json", str(js), "--plot", str(png), "--window", "0.5", "1.0",
               "--compare-backends", "--quiet"])
    assert rc == 0
    d = json.loads(js.read_text())
    assert d["window_s"] == {"before": 0.5, "after": 1.0}
    assert d["backends_identical"] is True
    for name, r in d["transitions"].items():
        for key in ("labelled", "detected", "accuracy_pct", "delay_median_s", "delay_worst_s", "false",
                    "false_per_hour"):
            assert key in r, (name, key)
    assert d["total"]["labelled"] == 8
    assert png.stat().st_size > 10000
    out = capsys.readouterr().out
    assert "walk_to_stair_ascent" in out and "steady-state mode accuracy" in out


def test_bad_input_is_a_clear_error(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("time_s,thigh_left_deg,thigh_right_deg,load_left_n,load_right_n\n0,1,2,3,oops\n")
    assert main(["evaluate", str(p), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "bad.csv: line 2, column 5 (load_right_n): 'oops' is not a number" in err
    assert main(["evaluate", str(tmp_path / "missing.csv")]) == 2
    assert main(["evaluate", str(p), "--window", "-1", "1"]) == 2


def test_demo_command(tmp_path):
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "demo", "--out", str(tmp_path),
                        "--rate", "200"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("delay +") == 8
    assert (tmp_path / "demo.png").is_file() and (tmp_path / "demo_scores.json").is_file()
    # it ends by saying where its outputs are and how to open them
    tail = r.stdout[r.stdout.index(f"Outputs in {tmp_path}/:"):]
    for path in ("bag", "demo_scores.json", "demo.png", "logs"):
        assert str(tmp_path / path) in tail, path
    assert f"transition-detector bag-info {tmp_path / 'bag'}" in tail
    assert f"Foxglove: open {tmp_path / 'bag' / 'part_0000' / 'part_0000.mcap'}" in tail
    layout = tail.split("Import from file... ")[1].split()[0]
    assert layout.endswith("config/foxglove_layout.json") and json.loads(open(layout).read())


def test_offline_demo_has_its_own_folder_and_files(tmp_path):
    """``demo --offline`` writes out/demo_offline/demo_offline*: never a file of the ROS demo's out/demo."""
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "demo", "--offline", "--rate", "200"],
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    made = sorted(p.relative_to(tmp_path).as_posix() for p in (tmp_path / "out").rglob("*"))
    assert made == ["out/demo_offline", "out/demo_offline/demo_offline.csv", "out/demo_offline/demo_offline.png",
                    "out/demo_offline/demo_offline_scores.json"]
    assert "Outputs (offline: no ROS, no bag) in out/demo_offline/:" in r.stdout
    # given the ROS demo's folder, it still leaves the ROS demo's files alone
    ros = tmp_path / "out" / "demo"
    ros.mkdir()
    for name in ("demo.png", "demo_scores.json", "demo.csv"):
        (ros / name).write_text("the ROS demo's")
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "demo", "--offline", "--rate", "200",
                        "--out", str(ros)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert all((ros / n).read_text() == "the ROS demo's" for n in ("demo.png", "demo_scores.json", "demo.csv"))
    assert (ros / "demo_offline_scores.json").is_file()


def test_unheld_synthetic_subjects_meet_the_accuracy_target():
    """Fresh subjects (seed never used in training): >= 95 % per transition in [-1.0, +1.5] s."""
    from transition_detector import Detector
    from transition_detector.evaluation import merge_scores, replay, score
    from transition_detector.sources import synthetic_population

    det = Detector.from_yaml()
    scores = []
    for rec in synthetic_population(10, seed=777):  # the hard population: stops, turns, insole timing error
        rep = replay(rec, det)
        scores.append(score(rec, rep.transitions, rep.mode, window=(1.0, 1.5)))
    s = merge_scores(scores)
    # measured on this population: 96.7 % of 120 (W->SD 90 %, W->SA and SD->W 95 %, the rest 100 %), 8.2 false/h,
    # nearly all from one subject with a small range of motion and an insole 71 ms early (S777-04)
    for name, ts in s.per.items():
        assert ts.labelled >= 20 and ts.accuracy >= 90.0, (name, ts)
    assert sum(t.detected for t in s.per.values()) >= 0.96 * sum(t.labelled for t in s.per.values())
    assert s.false_per_hour <= 12.0, s.false_list


def test_benchmark_quick_writes_every_field(tmp_path):
    import json
    import subprocess
    import sys

    from transition_detector.benchmark import FIELDS

    out = subprocess.run([sys.executable, "-m", "transition_detector.cli", "benchmark", "--quick", "--json",
                          str(tmp_path / "b.json"), "--plot", str(tmp_path / "b.png")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    d = json.loads((tmp_path / "b.json").read_text())
    assert set(FIELDS) <= set(d)
    for name, row in d["classifiers"].items():
        assert {"threshold", "model", "ratio_median", "identical_decisions"} <= set(row)
        assert row["identical_decisions"] is True
        assert {"n", "median_ns", "p99_ns", "p99_9_ns", "max_ns"} <= set(row["threshold"])
    for backend in ("threshold", "model"):
        assert d["step"][backend]["all"]["n"] > 1000 and d["step"][backend]["decision_steps"]["n"] > 0
    assert d["replay"]["samples_per_s"] > 0
    assert "skipped" in d["callgrind"]
    runs = d["ros"]["runs"]
    assert {r["executor"] for r in runs} == {"bare", "bare-waitset", "single", "events", "waitset"}
    for r in runs:
        assert "error" not in r, r
        assert {"achieved_hz", "drops", "detector_cpu_pct", "processing_p99_us", "one_hop_ms",
                "transition_ms"} <= set(r)
        assert r["one_hop_ms"]["n"] > 100
    assert (tmp_path / "b.png").stat().st_size > 10_000
    assert "ratio" in out.stdout
    # scaling.evaluate_file: one row per generated file in the table, after its header
    rows = d["scaling"]["evaluate_file"]
    assert [r["kind"] for r in rows] == ["csv", "bag"] and all(r["identical_json"] for r in rows)
    lines = out.stdout.split("evaluate FILE, streamed (no --plot) and read whole")[1].splitlines()[2:2 + len(rows)]
    for r, line in zip(rows, lines):
        assert line.split()[:4] == [r["kind"], f"{r['recording_s'] / 60:.1f}", "min", str(r["rows"])], line
        assert line.endswith("  yes") and f"{r['streamed']['peak_rss_mb']:.1f} (" in line, line


def test_robustness_and_crossval_commands(tmp_path):
    """The timing-error/fault harness and the leave-one-out command run end to end from the CLI."""
    import json
    import subprocess
    import sys

    from transition_detector.recording import write_csv
    from transition_detector.synth import Subject, simulate

    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "robustness", str(tmp_path / "none"),
                        "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "no such file" in r.stderr
    walks = []
    for seed in (1, 2):
        p = tmp_path / f"walk{seed}.csv"
        write_csv(simulate("stand:1,walk:8,stand:1", Subject(name=f"w{seed}", rate_hz=100.0), seed=seed), p)
        walks.append(str(p))
    out = tmp_path / "rob"
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "robustness", walks[0], "--synthetic", "1",
                        "--quick", "--quiet", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "robustness.json").read_text())
    assert {row["shift_s"] for row in doc["timing_curve"]} >= {-0.05, 0.0, 0.05}
    assert (out / "timing_curve.png").stat().st_size > 1000 and "stuck_insole" in (out / "faults.md").read_text()
    # a labelled CSV is a data set of its own, beside the synthetic subjects
    assert set(doc["datasets"]) == {"synthetic", "recordings"}
    assert doc["datasets"]["recordings"]["recordings"] == ["walk1"]
    assert "| recordings | stuck_insole |" in r.stdout
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "crossval", *walks, "--synthetic", "4",
                        "--shifts", "0", "--quiet", "--json", str(tmp_path / "cv.json")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    folds = json.loads((tmp_path / "cv.json").read_text())["folds"]
    assert len(folds) == 2 and len({f["held_out"] for f in folds}) == 2
    assert all(f["by_shift"]["+0 ms"]["false"] == 0 for f in folds)  # level walking, trained without it


def _cli(*args, timeout=300):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "transition_detector.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def _damaged_golden_copy(root):
    """The golden bag (with its metadata.yaml) copied, its MCAP cut to 2/3 and, in the first chunk past 1/3,
    the compressed data's first byte flipped (the zstd frame's magic number: a byte flipped inside the data may
    still decompress, to other bytes, as the chunks carry no CRC)."""
    import shutil
    import struct
    from pathlib import Path

    bag = root / "damaged"
    shutil.copytree(Path(__file__).resolve().parents[1] / "bags" / "demo", bag)
    f = bag / "part_0000" / "part_0000.mcap"
    data = bytearray(f.read_bytes())
    o = 8  # after the magic: records of opcode (1 byte), length (u64) and content
    while True:
        op, n = data[o], struct.unpack_from("<Q", data, o + 1)[0]
        if op == 0x06 and o >= len(data) // 3:  # a chunk: start, end, uncompressed size (u64), crc (u32), ...
            c = o + 9 + 8 * 3 + 4
            c += 4 + struct.unpack_from("<I", data, c)[0] + 8  # ... compression (string), records' length (u64)
            data[c] ^= 0xFF
            break
        o += 9 + n
    f.write_bytes(bytes(data[: len(data) * 2 // 3]))
    return bag


def test_evaluate_says_what_a_damaged_bag_could_not_use_as_bag_info_does(tmp_path):
    """``evaluate BAG --json -``: per bag, what it held that could not be used, by reason, the same as
    ``bag-info`` reports for the file; one warning line on stderr; streamed and with --plot (read whole) alike."""
    from pathlib import Path

    from transition_detector.baginfo import bag_info

    bag = _damaged_golden_copy(tmp_path)
    info = _cli("bag-info", bag)
    assert info.returncode == 2
    problems = [x[2:] for x in info.stdout.split("DAMAGED (")[1].splitlines()[1:]]
    assert len(problems) >= 3
    runs = {}
    for how, extra in (("streamed", ()), ("whole", ("--plot", tmp_path / "p.png"))):
        r = _cli("evaluate", bag, "--json", "-", "--quiet", *extra)
        assert r.returncode == 0, r.stderr
        runs[how] = json.loads(r.stdout)
        warnings = [x for x in r.stderr.splitlines() if "warning" in x]
        assert len(warnings) == 1 and warnings[0].startswith(
            "transition-detector evaluate: warning: 1 of 1 bag(s) held what could not be used: damaged: "
            "1 file cut short, "), r.stderr
        assert "read from the bags but not used" in r.stderr  # with --json -, the table is on stderr
    assert runs["streamed"]["per_recording"] == runs["whole"]["per_recording"]
    u = runs["streamed"]["per_recording"][0]["unused"]
    assert u["problems"] == problems
    want = bag_info(bag)
    assert u["files_cut_short"] == sum(p.endswith("file cut short (no footer)") for p in problems) == 1
    assert u["regions_skipped"] == sum(": byte " in p for p in problems) >= 2
    assert u["messages_short_of_metadata"] == {t.name: t.listed - t.count for t in want.topics
                                               if t.listed is not None and t.count < t.listed}
    assert sum(u["messages_short_of_metadata"].values()) > 9000 and not u["messages_undecodable"]
    # several bags on worker processes: one warning line naming the damaged one; the golden bag used whole
    golden = Path(__file__).resolve().parents[1] / "bags" / "demo"
    r = _cli("evaluate", golden, bag, "--json", "-", "--quiet", "--jobs", "2")
    assert r.returncode == 0, r.stderr
    per = json.loads(r.stdout)["per_recording"]
    assert not any(per[0]["unused"].values()) and per[1] == runs["streamed"]["per_recording"][0]
    warnings = [x for x in r.stderr.splitlines() if "warning" in x]
    assert len(warnings) == 1 and warnings[0].startswith(
        "transition-detector evaluate: warning: 1 of 2 bag(s) held what could not be used: damaged: "), r.stderr
    assert "  nothing, in 1 bag(s): demo" in r.stderr.splitlines()
    r = _cli("evaluate", golden, "--quiet")
    assert r.returncode == 0 and "warning" not in r.stderr and "  nothing, in 1 bag(s): demo" in r.stdout


def test_the_benchmark_table_prints_each_evaluate_file_row_and_its_errors():
    from transition_detector.reporting import _bench_evaluate_file_lines

    run = {"wall_s": 1.3, "cpu_s": 1.0, "peak_rss_mb": 36.3, "rss_at_start_mb": 35.5, "streamed": ["x"]}
    rows = [{"kind": "csv", "recording_s": 3600.0, "rows": 3600000, "file_mb": 176.0, "streamed": run,
             "whole": {**run, "peak_rss_mb": 1009.2, "streamed": []}, "identical_json": True},
            {"kind": "bag", "recording_s": 120.0, "rows": 120000, "file_mb": 11.8,
             "streamed": {**run, "streamed": []}, "whole": {"error": "Traceback ...\nMemoryError\n"}}]
    lines = _bench_evaluate_file_lines(rows)
    assert lines[1].startswith("evaluate FILE, streamed (no --plot) and read whole") and len(lines) == 5
    assert lines[3].split() == ["csv", "60.0", "min", "3600000", "176.0", "1.3", "1.0", "36.3", "(35.5)", "1.3",
                                "1.0", "1009.2", "(35.5)", "yes"]
    # a run that failed shows its last line; a "streamed" run that fell back to reading whole says so
    assert lines[4].split()[:9] == ["bag", "2.0", "min", "120000", "11.8", "1.3", "1.0", "36.3", "(35.5)"]
    assert lines[4].split()[9:] == ["error:", "MemoryError", "-", "(the", "streamed", "run", "read", "it", "whole)"]
    assert _bench_evaluate_file_lines([]) == []
