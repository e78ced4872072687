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
    ("0.0,1,nan,3,4,walk\n", r"line 2, column 3 \(thigh_right_deg\): 'nan' is not finite"),
    ("", r"no data rows"),
])
def test_malformed_files_name_line_and_column(tmp_path, body, match):
    p = tmp_path / "bad.csv"
    p.write_text(HEADER + body)
    with pytest.raises(RecordingError, match=match) as e:
        read_csv(p)
    assert "bad.csv" in str(e.value)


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
