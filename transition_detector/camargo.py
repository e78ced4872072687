"""Reader for the Camargo et al. 2021 trials (J. Biomech. 119:110320, CC BY 4.0).

A trial is three MATLAB tables with the same name in ``ik/``, ``fp/`` and
``imu/`` (read with the ``mat-io`` package).  From them:

* thigh angle = ``hip_flexion_{l,r} + pelvis_tilt`` (deg, flexion positive),
  at the IK rate (200 Hz);
* foot contact where no force plate sees the foot, by default from the
  ankle's height (``pelvis_ty - L (cos(thigh) + cos(thigh + knee))``,
  ``L = 0.43 m``, within 3 cm of its ground level) like the paper's
  foot-height contact for its IMU data; or (``kinematic="knee"``) from the
  knee (OpenSim's knee angle is negative in flexion): the swing starts when knee flexion rises
  through 35 deg (toe-off is at ~35-40 deg of flexion) and the foot lands
  50 ms after the knee's terminal-swing extension (the knee reaches its
  extension just before initial contact).  The 50 ms was read off these same
  trials' force plates (median lead of the knee minimum over 36 plate strikes:
  55 ms), so it is calibrated in-sample.  Measured against the plates, the
  knee contact's heel strikes are closer (median |error| 20 ms against
  130 ms) but it gives more false transitions at gait start and stop (see
  docs/RESULTS.md);
* where a force plate sees a foot (each plate interval above 20 N is given to
  the foot whose kinematic contact onset is nearest), that stance's load is the
  plate's vertical force, so those heel strikes are the plates' own;
* elsewhere the load is half the body weight during kinematic contact (body
  weight = median total plate force while loaded).

The whole trial is level-ground walking and standing: the label is ``walk``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import RecordingError
from .modes import Mode
from .recording import Recording

__all__ = ["read_camargo", "read_camargo_imu", "read_imu_table", "imu_figures", "PLATE_COLUMNS", "plate_onsets"]

PLATE_COLUMNS = ("Treadmill_R_vy", "Treadmill_L_vy", "FP1_vy", "FP2_vy", "FP3_vy", "FP4_vy", "FP5_vy", "FP6_vy")
PLATE_ON_N = 20.0


def _load(path: Path):
    try:
        import matio
    except ImportError as err:  # pragma: no cover
        raise RecordingError("reading Camargo .mat tables needs the 'mat-io' package") from err
    try:
        return matio.load_from_mat(str(path))["data"]
    except FileNotFoundError:
        raise RecordingError(f"{path}: missing (a Camargo trial needs ik/, fp/ and imu/ files)") from None
    except Exception as err:
        raise RecordingError(f"{path}: cannot read MATLAB table: {err}") from err


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index pairs of the runs of True."""
    m = np.concatenate([[False], mask, [False]]).astype(int)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _knee_contact(t: np.ndarray, flex: np.ndarray, swing_deg: float, hs_lag_s: float) -> np.ndarray:
    """Contact from the knee: swing starts when flexion rises through
    ``swing_deg``; the foot lands ``hs_lag_s`` after the knee's terminal-swing
    extension (the first flexion minimum below 20 deg after the swing)."""
    c = np.ones(len(t), dtype=bool)
    swing_from = None
    for i in range(1, len(t) - 1):
        if swing_from is None:
            if flex[i] > swing_deg >= flex[i - 1]:
                swing_from = i
        elif flex[i] < 20.0 and flex[i] <= flex[i - 1] and flex[i] <= flex[i + 1]:
            end = int(np.searchsorted(t, t[i] + hs_lag_s))
            c[swing_from:end] = False
            swing_from = None
    if swing_from is not None:
        c[swing_from:] = False
    return c


def _foot_height_contact(t, theta_deg, knee_deg, pelvis_y, on_m: float) -> np.ndarray:
    """Contact from the ankle's height: ``pelvis_ty - L (cos(thigh) + cos(thigh + knee))``
    with ``L = 0.43 m``, within ``on_m`` of its ground level (5th percentile),
    with 1 cm of hysteresis."""
    th = np.radians(theta_deg)
    h = pelvis_y - 0.43 * (np.cos(th) + np.cos(th + np.radians(knee_deg)))
    ground = np.percentile(h, 5)
    c = np.zeros(len(h), dtype=bool)
    state = bool(h[0] < ground + on_m)
    for i, v in enumerate(h):
        if state and v > ground + on_m + 0.01:
            state = False
        elif not state and v < ground + on_m:
            state = True
        c[i] = state
    return c


def plate_onsets(rec: Recording) -> list[tuple[float, str]]:
    """Heel strikes the force plates saw: (time s, leg), from ``read_camargo``."""
    return list(rec.meta.get("plate_heel_strikes", []))


_IK_COLUMNS = ("Header", "pelvis_tilt", "pelvis_ty", "hip_flexion_l", "hip_flexion_r", "knee_angle_l", "knee_angle_r")
_LEGS = ("left", "right")


def _check_options(contact: str, kinematic: str) -> None:
    if contact not in ("plates", "kinematic"):
        raise RecordingError(f"contact: {contact!r}; allowed: plates, kinematic")
    if kinematic not in ("foot_height", "knee"):
        raise RecordingError(f"kinematic: {kinematic!r}; allowed: foot_height, knee")


def _thighs_and_kinematic_contact(ik, ik_path: Path, kinematic: str):
    """(time s, thigh angle per leg, kinematic contact per leg) from the IK table."""
    for col in _IK_COLUMNS:
        if col not in ik.columns:
            raise RecordingError(f"{ik_path}: column {col!r} missing from the IK table")
    t = ik["Header"].to_numpy(dtype=float)
    tilt = ik["pelvis_tilt"].to_numpy(dtype=float)
    theta = {leg: ik[f"hip_flexion_{leg[0]}"].to_numpy(dtype=float) + tilt for leg in _LEGS}
    knee = {leg: ik[f"knee_angle_{leg[0]}"].to_numpy(dtype=float) for leg in _LEGS}
    if kinematic == "knee":
        kin = {leg: _knee_contact(t, -knee[leg], 35.0, 0.05) for leg in _LEGS}
    else:
        pel_y = ik["pelvis_ty"].to_numpy(dtype=float)
        kin = {leg: _foot_height_contact(t, theta[leg], knee[leg], pel_y, 0.03) for leg in _LEGS}
    return t, theta, kin


def _plate_forces(fp, t: np.ndarray) -> tuple[dict[str, np.ndarray], float]:
    """The plates' vertical forces resampled at ``t``, and the body weight
    (median total force while loaded; 700 N if the plates barely see any)."""
    tf = fp["Header"].to_numpy(dtype=float)
    plates = {c: np.interp(t, tf, fp[c].to_numpy(dtype=float)) for c in PLATE_COLUMNS if c in fp.columns}
    total = sum(plates.values()) if plates else np.zeros(len(t))
    loaded = total[total > 200.0]
    bw = float(np.median(loaded)) if len(loaded) > 20 else 700.0
    return plates, bw


def _nearest_leg(t: np.ndarray, s: int, kin_on: dict[str, list[int]]) -> str | None:
    """The leg whose kinematic contact onset is nearest the plate onset at
    index ``s`` (within 0.25 s), or None."""
    best = None
    for leg in _LEGS:
        for ks in kin_on[leg]:
            d = abs(t[ks] - t[s])
            if d < 0.25 and (best is None or d < best[0]):
                best = (d, leg)
    return None if best is None else best[1]


def _apply_plates(t, kin, plates, loads) -> list[tuple[float, str]]:
    """Give each plate stance's force to the nearest leg's overlapping
    kinematic stance (in ``loads``, in place); the plates' heel strikes."""
    onsets: list[tuple[float, str]] = []
    kin_on = {leg: [s for s, _ in _intervals(kin[leg])] for leg in _LEGS}
    for f in plates.values():
        for s, e in _intervals(f > PLATE_ON_N):
            if e - s < 10:  # < 50 ms: a touch, not a stance
                continue
            leg = _nearest_leg(t, s, kin_on)
            if leg is None:
                continue
            # the whole kinematic stance that overlaps the plate takes the plate's force
            seg = [(a, b) for a, b in _intervals(kin[leg]) if a < e and t[b - 1] > t[s] - 0.3]
            lo = min([s] + [a for a, _ in seg])
            hi = max([e] + [b for _, b in seg])
            loads[leg][lo:hi] = f[lo:hi]
            if s > 0 and f[s - 1] <= PLATE_ON_N:
                onsets.append((float(t[s]), leg))
    return onsets


def read_camargo(ik_path: str | Path, contact: str = "plates", kinematic: str = "foot_height") -> Recording:
    """Read one trial, given the path of its ``ik/<trial>.mat`` file.

    ``contact="plates"`` uses the plates where they see a foot and kinematic
    contact elsewhere; ``contact="kinematic"`` ignores the plates (to measure
    how good the kinematic contact alone is).  ``kinematic`` picks the
    contact signal where no plate sees the foot: ``foot_height`` (default) or
    ``knee``.
    """
    ik_path = Path(ik_path)
    _check_options(contact, kinematic)
    root = ik_path.parent.parent
    ik = _load(ik_path)
    fp = _load(root / "fp" / ik_path.name)
    t, theta, kin = _thighs_and_kinematic_contact(ik, ik_path, kinematic)
    plates, bw = _plate_forces(fp, t)
    loads = {leg: np.where(kin[leg], bw / 2, 0.0) for leg in _LEGS}
    onsets = _apply_plates(t, kin, plates, loads) if contact == "plates" else []
    name = ik_path.stem
    return Recording(
        t, theta["left"], theta["right"], loads["left"], loads["right"],
        mode=np.full(len(t), int(Mode.WALK), dtype=np.int8), name=name, subject="camargo-AB",
        meta={"source": "camargo2021", "body_weight_n": bw, "plate_heel_strikes": sorted(onsets),
              "contact": contact},
    )


IMU_LEG = "right"  # Camargo et al. 2021 instrument the right leg (checked against ik/: thigh_Gyro_Z vs hip_flexion_r)


def read_imu_table(ik_path: str | Path) -> dict[str, np.ndarray]:
    """The trial's ``imu/`` table as arrays: ``t`` (s) and ``<segment>_acc`` /
    ``<segment>_gyr`` ``(n, 3)`` in g and rad/s for thigh, shank, foot, trunk."""
    ik_path = Path(ik_path)
    d = _load(ik_path.parent.parent / "imu" / ik_path.name)
    out = {"t": d["Header"].to_numpy(dtype=float)}
    for seg in ("thigh", "shank", "foot", "trunk"):
        for kind, col in (("acc", "Accel"), ("gyr", "Gyro")):
            cols = [f"{seg}_{col}_{a}" for a in "XYZ"]
            if all(c in d.columns for c in cols):
                out[f"{seg}_{kind}"] = np.column_stack([d[c].to_numpy(dtype=float) for c in cols])
    for need in ("thigh_acc", "thigh_gyr", "shank_gyr"):
        if need not in out:
            raise RecordingError(f"{ik_path.name}: imu table lacks {need}")
    return out


def read_camargo_imu(ik_path: str | Path, other_leg: str = "mocap", standing_deg: float | None = None,
                     backend: str = "tilt") -> Recording:
    """One trial with the **instrumented (right) leg from its IMUs** (issue 12).

    * right thigh: :func:`transition_detector.imu.thigh_angle` on ``thigh_*``
      (distal axis ``+x``, flexion axis ``+z``, see :mod:`.imu`), zeroed on the
      first 0.5 s of quiet standing (about 2 s into each trial; the samples
      before it get the same offset, which only an offline reader can do);
      ``standing_deg`` is the angle that standing is set to (default 5 deg,
      the detector's ``standing_default_deg``: the IMU cannot know the true
      one, 3.6-10 deg here); ``backend``: the orientation filter (``tilt``);
    * right load: :class:`transition_detector.imu.GyroContact` on the shank's
      sagittal gyroscope (``shank_Gyro_Y``; its sign differs between the six
      trials - the sensor was remounted - so it is taken from the IMU alone:
      the sign that correlates positively with ``thigh_Gyro_Z``), synthesised
      as half the body weight in contact, 0 in swing;
    * the left leg has no IMU in these trials.  ``other_leg="mocap"`` (default)
      takes the left thigh from the IK and its contact from the kinematic
      foot height (no plates), as ``read_camargo(contact="kinematic")``;
      ``other_leg="mirror"`` uses the right leg's IMU signals delayed by half
      the median stride (a symmetric-gait stand-in, not a measurement).

    ``meta["plate_heel_strikes"]`` holds the plates' heel strikes (for scoring
    the IMU contact), ``meta["imu_heel_strikes"]`` the IMU ones (right leg).
    """
    from . import imu

    ik_path = Path(ik_path)
    if other_leg not in ("mocap", "mirror"):
        raise RecordingError(f"other_leg: {other_leg!r}; allowed: mocap, mirror")
    ref = read_camargo(ik_path)  # plates + IK: plate heel strikes and body weight
    kin = read_camargo(ik_path, contact="kinematic")
    tab = read_imu_table(ik_path)
    t = ref.t_s
    ti = tab["t"]
    if len(ti) != len(t) or np.max(np.abs(ti - t)) > 1e-6:
        raise RecordingError(f"{ik_path.name}: imu and ik time bases differ")
    bw = float(ref.meta["body_weight_n"])
    kw = {} if standing_deg is None else {"standing_deg": float(standing_deg)}
    theta, est = imu.thigh_angle(t, tab["thigh_acc"], tab["thigh_gyr"], backend=backend, **kw)
    gy = tab["shank_gyr"][:, 1]
    sign = 1.0 if np.corrcoef(gy, tab["thigh_gyr"][:, 2])[0, 1] >= 0 else -1.0  # per trial, from the IMUs alone
    load = imu.gyro_contact(t, sign * gy, load_n=bw / 2)
    hs, _ = imu.contact_edges(t, load)
    if other_leg == "mocap":
        th_l, ld_l = kin.thigh_left_deg, kin.load_left_n
    else:
        strides = np.diff(hs)
        lag = 0.5 * float(np.median(strides)) if len(strides) else 0.55
        th_l = np.interp(t - lag, t, theta)
        ld_l = np.interp(t - lag, t, load)
    return Recording(
        t, th_l, theta, ld_l, load, mode=ref.mode.copy(), name=ref.name + "-imu", subject=ref.subject,
        meta={"source": "camargo2021-imu", "body_weight_n": bw, "plate_heel_strikes": ref.meta["plate_heel_strikes"],
              "imu_heel_strikes": hs, "imu_leg": IMU_LEG, "other_leg": other_leg, "shank_gyro_sign": sign,
              "alignment": est.alignment, "imu_backend": est.backend,
              "mocap_thigh_right_deg": ref.thigh_right_deg},
    )


def imu_figures(ik_paths, backend: str = "tilt") -> dict:
    """The issue-12 figures per trial: IMU thigh angle against motion capture
    (RMSE, RMSE without the constant offset, max error, the shift of the IMU
    trace that fits best: positive = the IMU leads), IMU heel strikes against
    the plates' (ms, IMU minus plate), and false transitions of the detector
    fed by the IMU leg and by motion capture (threshold back end)."""
    from .detector import Detector
    from .evaluation import replay, score

    det = Detector.from_yaml()
    out = {}
    for p in ik_paths:
        r = read_camargo_imu(p, backend=backend)
        ref = read_camargo(p)
        mc = r.meta["mocap_thigh_right_deg"]
        e = r.thigh_right_deg - mc
        shifts = list(range(-20, 21))
        cost = [float(np.mean((np.roll(r.thigh_right_deg, k) - mc)[30:-30] ** 2)) for k in shifts]
        dt = 1.0 / r.rate_hz
        ph = [t for t, leg in r.meta["plate_heel_strikes"] if leg == IMU_LEG]
        ih = r.meta["imu_heel_strikes"]
        hs = [min(ih, key=lambda h: abs(h - t)) - t for t in ph] if ih else []
        out[r.name] = {
            "rmse_deg": float(np.sqrt(np.mean(e ** 2))),
            "rmse_offset_free_deg": float(np.std(e)),
            "offset_deg": float(np.mean(e)),
            "max_err_deg": float(np.max(np.abs(e))),
            "lead_ms": shifts[int(np.argmin(cost))] * dt * 1000.0,
            "hs_err_ms": [round(x * 1000.0, 1) for x in hs],
            "false_imu": score(r, replay(r, det).transitions).total_false,
            "false_mocap": score(ref, replay(ref, det).transitions).total_false,
        }
    return out
