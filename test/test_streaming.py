"""Bounded-memory replay and scoring (``evaluation.evaluate_stream``) against the whole-recording path, and
``evaluate`` on a process pool against one process."""
import numpy as np
import pytest

from transition_detector import Detector
from transition_detector.evaluation import evaluate_stream, replay, score
from transition_detector.sources import synthetic_population


def _rows(rec):
    return zip(rec.t_s.tolist(), rec.thigh_left_deg.tolist(), rec.thigh_right_deg.tolist(),
               rec.load_left_n.tolist(), rec.load_right_n.tolist(), (int(m) for m in rec.mode))


@pytest.mark.parametrize("window", [(1.0, 1.5), (0.2, 0.3), (0.0, 0.0)])
def test_streamed_score_equals_the_whole_recording_score(window):
    det = Detector.from_yaml()
    for rec in synthetic_population(3, seed=1000):
        rep = replay(rec, det)
        want = score(rec, rep.transitions, rep.mode, window=window).to_dict()
        got, n = evaluate_stream(_rows(rec), det, window=window, name=rec.name)
        assert n == len(rec)
        got = got.to_dict()
        assert got["total"]["labelled"] > 0
        assert got["steady_state_s"] == pytest.approx(want.pop("steady_state_s"), abs=1e-6)
        got.pop("steady_state_s")
        assert got == want


def test_streamed_score_counts_missed_and_false_transitions_as_the_batch_does():
    det = Detector.from_yaml()
    rec = next(iter(synthetic_population(1, seed=1000)))
    # labels that say sitting from the middle on, which the detector cannot see: misses and false ones appear
    rec.mode = rec.mode.copy()
    rec.mode[len(rec) // 2:] = 0
    got, _ = evaluate_stream(_rows(rec), det, name=rec.name)
    rep = replay(rec, det)
    want = score(rec, rep.transitions, rep.mode).to_dict()
    got = got.to_dict()
    assert want["missed"] and want["false_transitions"]
    assert got["steady_state_s"] == pytest.approx(want.pop("steady_state_s"), abs=1e-6)
    got.pop("steady_state_s")
    assert got == want


def test_the_lazy_synthetic_items_are_the_synthetic_population():
    from transition_detector.pipeline import evaluation_items

    items, n, _ = evaluation_items([], synthetic=3, seed=1000, warmup=2)
    for item, rec in zip(items, synthetic_population(3, 1000, warmup_steps=2)):
        got = item()
        assert got.name == rec.name and len(got) == len(rec)
        np.testing.assert_array_equal(got.thigh_left_deg, rec.thigh_left_deg)
        np.testing.assert_array_equal(got.mode, rec.mode)


def test_evaluate_on_worker_processes_gives_what_one_process_gives(tmp_path):
    from transition_detector.pipeline import evaluate, evaluation_items
    from transition_detector.recording import write_csv

    # synthetic subjects made in the workers, and recordings read from files by them
    items, n, src = evaluation_items([], synthetic=4, seed=1000)
    one = evaluate(items, n, src, jobs=1, compare_backends=True).to_dict()
    two = evaluate(items, n, src, jobs=2, compare_backends=True).to_dict()
    assert one == two and one["total"]["labelled"] > 0 and len(one["per_recording"]) == 4
    assert [r["recording"] for r in two["per_recording"]] == [it.keywords["name"] for it in items]
    for k, item in enumerate(items[:3]):
        write_csv(item(), tmp_path / f"r{k}.csv")
    items, n, src = evaluation_items([str(tmp_path)])
    assert evaluate(items, n, src, jobs=1).to_dict() == evaluate(items, n, src, jobs=3).to_dict()
