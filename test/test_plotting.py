"""The replay picture: its title says the back end and the scores; its labels stay off the traces."""
import pytest

pytest.importorskip("matplotlib")

from transition_detector import Detector  # noqa: E402
from transition_detector.evaluation import replay, score  # noqa: E402
from transition_detector.plotting import ReplayPlots  # noqa: E402
from transition_detector.synth import Subject, simulate  # noqa: E402


def test_the_title_has_the_back_end_and_the_recordings_scores(tmp_path):
    rec = simulate("stand:2,walk:6,stairs_up:6,walk:6", Subject(name="t", rate_hz=200.0), seed=3)
    rep = replay(rec, Detector.from_yaml(), keep_events=True)
    s = score(rec, rep.transitions, rep.mode)
    found = sum(p.detected for p in s.per.values())
    labelled = sum(p.labelled for p in s.per.values())
    plots = ReplayPlots(tmp_path / "r.png", backend="model")
    title = plots.title(rec, rep, s)
    assert title.startswith(f"{rec.name}: model back end: ")
    assert f"{found}/{labelled} transitions detected, {s.total_false} false" in title
    plots(rec, rep, 1, score=s)
    assert plots.paths == [tmp_path / "r.png"] and plots.paths[0].stat().st_size > 10_000


def test_an_unlabelled_recording_says_so():
    from dataclasses import replace

    rec = replace(simulate("stand:2,walk:4", Subject(name="u", rate_hz=100.0), seed=1), mode=None)
    rep = replay(rec, Detector.from_yaml())
    assert ReplayPlots("x.png").title(rec, rep) == f"{rec.name}: threshold back end, {len(rep.transitions)} transitions (no labels)"
