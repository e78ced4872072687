"""The pictures half of reporting (the text half is :mod:`transition_detector.reporting`): a replay like
the paper's IMU-results figure, the training data of each classifier, the benchmark's decision times."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .modes import EventKind, Mode

__all__ = ["plot_replay", "ReplayPlots", "save_figure", "plot_feature_distribution", "plot_benchmark"]

_MODE_TICKS = [m.value for m in Mode]
_MODE_NAMES = [m.label.replace("_", " ") for m in Mode]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Mode abbreviations of the transition labels (W, S, SA, SD).
_SHORT = {Mode.WALK: "W", Mode.SIT: "S", Mode.STAIR_ASCENT: "SA", Mode.STAIR_DESCENT: "SD"}


def plot_replay(rec, rep, path: str | Path, title: str | None = None, sit_boundary_deg: float | None = None) -> Path:
    """Thigh angles with gait events, foot loads, and true vs detected mode."""
    plt = _plt()
    t = rec.t_s
    fig, ax = plt.subplots(3, 1, figsize=(15.5, 8), sharex=True, gridspec_kw={"height_ratios": [3, 1.4, 1.6]})
    ax[0].plot(t, rec.thigh_left_deg, lw=0.9, color="tab:blue", label="left thigh")
    ax[0].plot(t, rec.thigh_right_deg, lw=0.9, color="tab:orange", label="right thigh")
    if sit_boundary_deg is not None:
        ax[0].axhline(sit_boundary_deg, color="0.6", lw=0.8, ls=":", label="sit boundary")
    marks = {int(EventKind.MHF): ("v", "MHF: max hip flexion (ICF-1)"),
             int(EventKind.HS): ("o", "HS: heel strike (ICF-2)"),
             int(EventKind.CROSS): ("s", "sit crossing (ICF-3)")}
    for kind, (marker, label) in marks.items():
        ev = [(te, leg) for te, leg, k, _ in rep.events if k == kind]
        if not ev:
            continue
        te = np.array([e[0] for e in ev])
        th = np.interp(te, t, rec.thigh_left_deg)
        th_r = np.interp(te, t, rec.thigh_right_deg)
        y = np.where(np.array([e[1] == "left" for e in ev]), th, th_r)
        ax[0].scatter(te, y, marker=marker, s=14, color="k", zorder=3, label=label)
    for tr in rep.transitions:
        for a in ax:
            a.axvline(tr.t_s, color="tab:red", lw=0.8, alpha=0.6)
        # above the plot area, so no label covers a trace
        ax[0].annotate(f"{_SHORT[tr.source]}\u2192{_SHORT[tr.target]}", (tr.t_s, 1.0),
                       xycoords=("data", "axes fraction"), xytext=(0, 2), textcoords="offset points",
                       va="bottom", ha="center", fontsize=7, color="tab:red")
    ax[0].set_ylabel("thigh angle (deg)\nflexion +")
    # legends right of the plot areas: none covers a trace
    ax[0].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, borderaxespad=0.0)
    ax[1].plot(t, rec.load_left_n, lw=0.8, color="tab:blue", label="left foot")
    ax[1].plot(t, rec.load_right_n, lw=0.8, color="tab:orange", label="right foot")
    ax[1].set_ylabel("load (N)")
    ax[1].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, borderaxespad=0.0)
    if rec.mode is not None:
        ax[2].step(t, rec.mode, where="post", color="0.3", lw=2.5, alpha=0.5, label="ground truth")
    ax[2].step(t, rep.mode, where="post", color="tab:red", lw=1.2, label="detected")
    if rep.stale.any():
        ax[2].fill_between(t, -0.4, 3.4, where=rep.stale, color="0.85", step="post", label="stale")
    ax[2].set_yticks(_MODE_TICKS, _MODE_NAMES)
    ax[2].set_ylim(-0.4, 3.4)
    ax[2].set_xlabel("time (s)")
    ax[2].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, borderaxespad=0.0)
    fig.suptitle(title or rec.name)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


class ReplayPlots:
    """:func:`plot_replay` for each replay of an evaluation, up to ``limit`` pictures; with more than one
    recording, each picture is named ``<stem>-<recording><suffix>``."""

    def __init__(self, path: str | Path, limit: int = 20, backend: str = "threshold") -> None:
        self.path = Path(path)
        self.limit = limit
        self.backend = backend
        self.paths: list[Path] = []

    def title(self, rec, rep, s=None) -> str:
        """The recording, the back end and, if it is labelled and ``s`` (its
        :class:`~transition_detector.evaluation.Score`) is given, its scores."""
        head = f"{rec.name}: {self.backend} back end"
        if rec.mode is None or s is None:
            return f"{head}, {len(rep.transitions)} transitions" + (" (no labels)" if rec.mode is None else "")
        found = sum(p.detected for p in s.per.values())
        labelled = sum(p.labelled for p in s.per.values())
        steady = f", steady-state mode {100.0 * s.steady_correct / s.steady_samples:.1f} %" if s.steady_samples else ""
        return f"{head}: {found}/{labelled} transitions detected, {s.total_false} false{steady}"

    def wants_more(self) -> bool:
        return len(self.paths) < self.limit

    def __call__(self, rec, rep, n: int, sit_boundary_deg: float | None = None, score=None) -> None:
        if not self.wants_more():
            return
        p = self.path
        if n > 1:
            p = p.with_name(f"{p.stem}-{rec.name}{p.suffix or '.png'}")
        title = self.title(rec, rep, score)
        self.paths.append(plot_replay(rec, rep, p, title=title, sit_boundary_deg=sit_boundary_deg))


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Write ``fig`` through a temporary file renamed into place (no half-written PNG), then close it."""
    import matplotlib.pyplot as plt

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.part.png")
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    tmp.replace(p)
    return p


def plot_feature_distribution(name: str, d: dict, chosen: dict, path: str | Path) -> Path:
    """One transition's training data: the paper's feature for the events that
    stay (synthetic and real) and the events that change mode, with the
    deployed cut; beside it, for a gated transition, the box."""
    from .modes import FEATURE_UNITS

    plt = _plt()
    gates = chosen.get("gates") or []
    fig, axes = plt.subplots(1, 1 + len(gates), figsize=(6.5 + 5.5 * len(gates), 4.2), squeeze=False)
    ax = axes[0][0]
    x, y, real = d["x"], d["y"], d["real"]
    ok = np.isfinite(x)
    f = chosen["feature"]
    unit = FEATURE_UNITS.get(f, "")
    lo, hi = np.percentile(x[ok], [0.5, 99.5]) if ok.any() else (0.0, 1.0)
    pos = ok & (y == 1)
    if pos.any():
        lo, hi = min(lo, float(np.min(x[pos]))), max(hi, float(np.max(x[pos])))
    bins = np.linspace(lo - 1, hi + 1, 60)  # (the few events beyond it are left out, not piled at the edge)
    groups = [((y == 0) & ~real & ok, "stays (synthetic)", "0.55"), ((y == 0) & real & ok, "stays (real)", "tab:green"),
              ((y == 1) & ok, "changes mode here", "tab:red")]
    for m, label, color in groups:
        if m.any():
            ax.hist(x[m], bins=bins, density=True, alpha=0.55, color=color,
                    label=f"{label} (n={int(m.sum())})")
    for a, b in chosen["intervals"]:
        for v in (a, b):
            if np.isfinite(v):
                ax.axvline(v, color="k", lw=1.2, ls="--")
    cut = " or ".join(_iv_text(f, a, b) for a, b in chosen["intervals"])
    ax.set_title(f"{name.replace('_', ' ')}: transition when {cut}", fontsize=9)
    ax.set_xlabel(f"{f} ({unit})")
    ax.set_ylabel("density")
    ax.legend(fontsize=7, loc="upper right")
    for k, g in enumerate(gates, start=1):
        ax = axes[0][k]
        gx = d["gates"][g["feature"]]
        for m, label, color in groups:
            m = m & np.isfinite(gx)
            if m.any():
                ax.scatter(x[m], gx[m], s=5, alpha=0.5, color=color, label=label)
        for a, b in chosen["intervals"]:
            for v in (a, b):
                if np.isfinite(v):
                    ax.axvline(v, color="k", lw=1.2, ls="--")
        for a, b in g["intervals"]:
            for v in (a, b):
                if np.isfinite(v):
                    ax.axhline(v, color="k", lw=1.2, ls=":")
        gu = FEATURE_UNITS.get(g["feature"], "")
        ax.set_xlabel(f"{f} ({unit})")
        ax.set_ylabel(f"{g['feature']} ({gu})")
        ax.set_title(f"box: and {' or '.join(_iv_text(g['feature'], a, b) for a, b in g['intervals'])}", fontsize=9)
        ax.legend(fontsize=7, loc="best", markerscale=3)
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)


def _iv_text(f: str, a: float, b: float) -> str:
    if not np.isfinite(b):
        return f"{f} > {a:.1f}"
    if not np.isfinite(a):
        return f"{f} <= {b:.1f}"
    return f"{a:.1f} < {f} <= {b:.1f}"


def plot_benchmark(res: dict, path: str | Path) -> Path:
    """Per classifier, one decision's time with both back ends (log scale), from ``run_benchmark``'s result."""
    plt = _plt()
    names = list(res["classifiers"])
    fig, ax = plt.subplots(figsize=(9, 4.2))
    x = np.arange(len(names))
    for k, (backend, color) in enumerate((("threshold", "tab:green"), ("model", "tab:red"))):
        med = [res["classifiers"][n][backend]["median_ns"] / 1e3 for n in names]
        p99 = [res["classifiers"][n][backend]["p99_ns"] / 1e3 for n in names]
        ax.bar(x + (k - 0.5) * 0.38, med, 0.38, color=color, label=f"{backend}: bar = median, whisker = p99")
        ax.errorbar(x + (k - 0.5) * 0.38, med, yerr=[np.zeros(len(med)), np.subtract(p99, med)], fmt="none",
                    ecolor="k", capsize=3, lw=0.8)
    ax.set_yscale("log")
    ax.set_xticks(x, [n.replace("_to_", "\n-> ") for n in names], fontsize=8)
    ax.set_ylabel("time per decision, us (log)")
    ax.set_title("one classifier decision on one sample: threshold vs trained scikit-learn model")
    for i, n in enumerate(names):
        row = res["classifiers"][n]
        ax.text(i, row["model"]["p99_ns"] / 1e3 * 1.3, f"{row['ratio_median']:.0f}x", ha="center", fontsize=8)
    top = max(res["classifiers"][n]["model"]["p99_ns"] for n in names) / 1e3
    ax.set_ylim(0.05, top * 5)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(0.0, 0.55))
    fig.tight_layout()
    return save_figure(fig, path, dpi=120)
