from dataclasses import replace

import numpy as np
import pytest

from transition_detector import RecordingError, read_csv, write_csv

HEADER = "time_s,thigh_left_deg,thigh_right_deg,load_left_n,load_right_n,mode\n"


def test_roundtrip(tmp_path, demo_recording):
    p = write_csv(demo_recording, tmp_path / "r.csv")
    back = read_csv(p)
    assert len(back) == len(demo_recording)
    np.testing.assert_allclose(back.thigh_left_deg, demo_recording.thigh_left_deg, atol=1e-4)
    assert (back.mode == demo_recording.mode).all()
    assert back.changes() == [c._replace(t_s=round(c.t_s, 6)) for c in demo_recording.changes()]
    assert not list(tmp_path.glob("*.part"))


def test_extra_columns_and_no_mode(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("# comment\nextra,time_s,thigh_left_deg,thigh_right_deg,load_left_n,load_right_n\n"
                 "a,0.0,1,2,3,4\nb,0.01,1,2,3,4\n")
    r = read_csv(p)
    assert r.mode is None and len(r) == 2 and r.load_right_n[1] == 4


@pytest.mark.parametrize("body,match", [
    ("0.0,1,2,3,4,walk\n0.01,1,x,3,4,walk\n", r"line 3, column 3 \(thigh_right_deg\): 'x' is not a number"),
    ("0.0,1,2,3,4,walk\n0.0,1,2,3,4,walk\n", r"line 3, column 1 \(time_s\): 0.0 does not increase"),
    ("0.0,1,2,3,4,running\n", r"line 2, column 6 \(mode\): 'running'; allowed: sit walk stair_ascent stair_descent"),
    ("0.0,1,2,3\n", r"line 2: 4 fields, header has 6"),
    ("0.0,1,inf,3,4,walk\n", r"line 2, column 3 \(thigh_right_deg\): 'inf' is not finite"),
    ("nan,1,2,3,4,walk\n", r"line 2, column 1 \(time_s\): 'nan' is not finite"),
    ("", r"no data rows"),
])
def test_malformed_files_name_line_and_column(tmp_path, body, match):
    p = tmp_path / "bad.csv"
    p.write_text(HEADER + body)
    with pytest.raises(RecordingError, match=match) as e:
        read_csv(p)
    assert "bad.csv" in str(e.value)


def test_a_missing_sensor_reading_is_a_dropped_sample_not_a_refused_file(tmp_path, demo_recording):
    """A dropout written as empty or ``nan`` cells (as ``write_csv`` writes a NaN): the file is read, the
    detector drops those samples (counted as not finite) and the replay goes on."""
    from transition_detector import Detector
    from transition_detector.evaluation import replay

    rec = demo_recording
    th = rec.thigh_left_deg.copy()
    th[2000:2010] = np.nan
    write_csv(replace(rec, thigh_left_deg=th), tmp_path / "d.csv")
    lines = (tmp_path / "d.csv").read_text().splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("time_s"))
    row = lines[head + 3001].split(",")
    row[3] = ""
    lines[head + 3001] = ",".join(row)
    (tmp_path / "d.csv").write_text("\n".join(lines) + "\n")
    back = read_csv(tmp_path / "d.csv")
    assert np.isnan(back.thigh_left_deg[2000:2010]).all() and np.isnan(back.load_left_n[3000])
    det = Detector.from_yaml()
    got = [t.name for t in replay(back, det).transitions]
    assert got == [t.name for t in replay(rec, Detector.from_yaml()).transitions]
    assert det.rejected["not_finite"] == 11


def test_missing_column(tmp_path):
    p = tmp_path / "h.csv"
    p.write_text("time_s,thigh_left_deg\n0,1\n")
    with pytest.raises(RecordingError, match=r"line 1: header lacks column 'thigh_right_deg'"):
        read_csv(p)


def test_interrupted_write_leaves_nothing(tmp_path, demo_recording, monkeypatch):
    import transition_detector._atomic as atomic

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(atomic.os, "replace", boom)
    with pytest.raises(OSError):
        write_csv(demo_recording, tmp_path / "r.csv")
    assert list(tmp_path.iterdir()) == []
