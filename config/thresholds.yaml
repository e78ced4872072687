# Thresholds made by `transition-detector train` (see docs/RESULTS.md).
# Each classifier decides 'transition' when lo < feature <= hi for one of its intervals,
# and every one of its gates (other features of the same event) agrees.
# A model file is code (a pickle): it is loaded only from beside this file, with its sha256.
detector:
  velocity_tau_s: 0.01
  contact_on_n: 40.0
  contact_off_n: 20.0
  min_swing_s: 0.15
  min_stance_s: 0.08
  mhf_min_velocity_dps: 20.0
  sit_boundary_deg: 35.0
  sit_hysteresis_deg: 3.0
  sit_min_double_support_s: 0.3
  max_gap_s: 0.25
  resync_s: 0.3
  standing_reference: 1.0
  standing_default_deg: 5.0
  standing_quiet_dps: 30.0
  standing_hold_s: 0.5
  standing_tau_s: 2.0
  standing_ends_stairs: 1.0
  load_negative_tolerance_n: 5.0
  one_step_rule: 1.0
  descent_icf2_exit: 0.0
  descent_confirm_s: 0.6
  level_contra_deg: -5.0
  level_contra_ascent_deg: -11.0
  ascent_hs_angle_deg: 32.0
  stair_hysteresis_deg: 3.0
  sit_max_split_deg: 20.0
  sit_max_rate_dps: 250.0
  stand_rise_deg: 8.0
  seated_tau_s: 0.5
  posture_mode: 1.0
  max_thigh_rate_dps: 1500.0
  max_jump_s: 10.0
  fault_window_s: 1.2
  fault_load_tol_n: 2.0
  fault_thigh_range_deg: 20.0
  fault_hold_s: 2.0
  adapt_min_strides: 20.0
  adapt_nominal_rom_deg: 44.0
  adapt_min_scale: 0.5
  adapt_margin: 0.25
classifiers:
  walk_to_sit:
    feature: icf3
    algorithm: logistic_regression
    intervals:
    - - 0.00325366396627737
      - .inf
    model: models/walk_to_sit.joblib
    sha256: 9cab74b8df8cc355f5a2634b51628ca86c1f3e9ea593efa8e1731b4cd0c672f6
    validation_score: 1.0
  sit_to_walk:
    feature: icf3
    algorithm: logistic_regression
    intervals:
    - - -.inf
      - 0.0031220096404164124
    model: models/sit_to_walk.joblib
    sha256: 55015e0f77c1303c86dddb33fee9f8362815cf035db6327a95498d267a803a8b
    validation_score: 1.0
  walk_to_stair_ascent:
    feature: icf1
    algorithm: logistic_regression
    intervals:
    - - 41.53186917756719
      - .inf
    model: models/walk_to_stair_ascent.joblib
    sha256: b69b8d0cfaa3fb32484cbc61c38cdc7473a8ba1b150079922b0a15d998fc5fbd
    validation_score: 1.0
  stair_ascent_to_walk:
    feature: icf1
    algorithm: linear_svm
    intervals:
    - - -.inf
      - 44.632957011987905
    model: models/stair_ascent_to_walk.joblib
    sha256: a40c934844f208db82f7a1d50fb32b5feafed7fa2c6f8f50e52332fbf91a9e21
    validation_score: 1.0
  walk_to_stair_descent:
    feature: icf2
    algorithm: logistic_regression
    intervals:
    - - 10.607819582863517
      - .inf
    model: models/walk_to_stair_descent.joblib
    sha256: 6edcfa9514eabef66724617a0ee8f3cb955117a72203e0816aa5d899776b30b7
    validation_score: 1.0
    gates:
    - feature: contra_hs
      algorithm: knn
      intervals:
      - - 3.8369850875606852
        - .inf
      model: models/walk_to_stair_descent.contra_hs.joblib
      sha256: f5be5e70a4eac4bea4663a552a90ee59aa4ff836335c07227cdaa177f8dc0fb6
      validation_score: 1.0
  stair_descent_to_walk:
    feature: icf2
    algorithm: logistic_regression
    intervals:
    - - -.inf
      - 10.835879828008865
    model: models/stair_descent_to_walk.joblib
    sha256: 53b6a3d2825cdcefa7b119b2fd354c2eceec916e3eca7770d5024fa5628e28bf
    validation_score: 0.5758
    gates:
    - feature: hs_angle
      algorithm: logistic_regression
      intervals:
      - - 14.183083715711506
        - .inf
      model: models/stair_descent_to_walk.hs_angle.joblib
      sha256: 4f332e6cf0cc7bfc9b6522c525083981d346ae2568b7379d66db045fc67ee128
      validation_score: 0.8726
training:
  data: '6 real recordings (levelground_ccw_fast_02_01, levelground_ccw_normal_01_01,
    levelground_ccw_slow_01_01, levelground_cw_fast_01_01, levelground_cw_normal_01_01,
    levelground_cw_slow_02_01), real weight 1; synthetic population: 50 subjects,
    seed 0, repeats 2'
  seed: 0
  split_by_recording:
    train: 40
    test: 10
    held_back: 6
  command: transition-detector train ../shared/data/camargo_gt21 --synthetic 50 --seed
    0 --out config --quiet
