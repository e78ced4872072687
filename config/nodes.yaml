# Defaults of every node parameter (a ROS 2 params file: `--ros-args --params-file config/nodes.yaml`).
# Written by `python -m transition_detector.rostools.params_file config/nodes.yaml` from the nodes'
# declarations; test_node_params.py checks that they agree.
# Keys are node names (a node in a namespace: /<namespace>/<name>, or /** for every node), each
# with ros__parameters under it, as `ros2 launch` and `--params-file` read them.

sensor_bridge:
  ros__parameters:
    # sensor source
    driver: sim
    # sample rate: sim subject's rate, can/iio polling rate [Hz]
    rate_hz: 200.0
    # sim: course, e.g. 'stand:2,walk:6,stairs_up:8,walk:4'
    course: stand:2,sit:4,walk:6,stairs_up:8,walk:6,ramp_up:6,ramp_down:6,walk_fast:6,stairs_down:8,walk:4,walk_slow:4,stand:1.5,sit:3,stand:1.5
    # sim: seed of the virtual subject's noise and steps
    seed: 7
    # sim/replay: playback speed, x real time
    speed: 1.0
    # replay: recording CSV or rosbag2 folder
    replay_file: ''
    # sim/replay: exit when the course or file ends
    exit_at_end: true
    # sim/replay: wait before the first sample [s]
    start_delay_s: 1.0
    # python-can interface (socketcan, virtual, ...)
    can_interface: socketcan
    # CAN channel
    can_channel: can0
    # RMD motor ids (left, right), 1..32
    can_ids: [1, 2]
    # motor output shaft turns per hip turn
    gear_ratio: 1.0
    # +1/-1 per side (left, right) so flexion is positive
    direction: [1.0, 1.0]
    # homing zero per side (left, right): reading with the thigh vertical [deg]
    zero_deg: [0.0, 0.0]
    # reply timeout per motor request [s]
    can_timeout_s: 0.004
    # IIO ADC device folder
    iio_device: /sys/bus/iio/devices/iio:device0
    # ADC channels of the left and right insole
    iio_channels: [0, 1]
    # left cell calibration: counts
    iio_left_counts: [100.0, 4000.0]
    # left cell calibration: newtons
    iio_left_newtons: [0.0, 1000.0]
    # right cell calibration: counts
    iio_right_counts: [100.0, 4000.0]
    # right cell calibration: newtons
    iio_right_newtons: [0.0, 1000.0]
    # sim/replay: start only when this many nodes subscribe to the joint states (at most 60 s; 0 = at once)
    wait_for_subscribers: 1
    # wait between attempts to reopen a failed device [s]
    retry_period_s: 1.0

transition_detector:
  ros__parameters:
    # thresholds YAML; empty = the packaged config/thresholds.yaml
    thresholds_file: ''
    # classifier back end
    backend: threshold
    # configure and activate at start-up
    autostart: true
    # the loop: waitset (the sensor topics taken raw from one rcl wait set, the rest through an executor; falls back to events), events (rclpy.experimental.EventsExecutor) or single (SingleThreadedExecutor)
    executor: waitset
    # publish wire bytes built once at configure (false: build rclpy messages per publish; an A/B switch for the benchmark)
    reuse_messages: true
    # debug: publish a TransitionEvent on /locomotion/transition for every processed sample, stamped with it (start = goal = the current mode, empty label), to measure latency
    debug_every_sample: false
    # debug: publish /locomotion/icf (Vector3Stamped: ICF value, its cut, index of the transition tested) at every classifier event
    icf_debug: false
    # read the sensor messages from their wire bytes (msg_bridge.cdr) instead of rclpy message objects (an A/B switch for the benchmark)
    raw_input: true
    # a paired foot load older than this makes the sample stale (counted, skipped) [s]
    load_max_age_s: 0.1
    # wait at most this much later data for a sample's loads [s]
    load_wait_s: 0.01
    # time constant of each of the two first-order low-pass stages used to differentiate the thigh angle; the velocity lags by about 2*tau [s]
    velocity_tau_s: 0.01
    # foot load at or above which a swinging foot is in contact (heel strike) [N]
    contact_on_n: 40.0
    # foot load below which a loaded foot leaves contact (toe-off); < contact_on_n [N]
    contact_off_n: 20.0
    # shortest swing that ends in a heel strike [s]
    min_swing_s: 0.15
    # shortest contact before a toe-off is accepted [s]
    min_stance_s: 0.08
    # flexion velocity the swing must exceed before its maximum counts [deg/s]
    mhf_min_velocity_dps: 20.0
    # thigh angle whose crossing (both feet loaded) is the sit event [deg]
    sit_boundary_deg: 35.0
    # the thigh must leave the boundary by this much before it can cross again [deg]
    sit_hysteresis_deg: 3.0
    # both feet must have been in contact this long for a boundary crossing to count (walking's double support is shorter; sitting down and standing up start from longer) [s]
    sit_min_double_support_s: 0.3
    # a longer gap between samples makes the mode stale and restarts the events (a shorter one is bridged: at most a quarter stride is missing, and the stride's events still read) [s]
    max_gap_s: 0.25
    # continuous valid data needed after a gap before the mode is fresh again [s]
    resync_s: 0.3
    # 1: ICF-1 is the peak flexion above the wearer's standing thigh angle, learnt online during quiet standing (removes joint-zero/homing offsets); 0: the paper's absolute angle [flag]
    standing_reference: true
    # standing thigh angle assumed until the wearer has stood still once [deg]
    standing_default_deg: 5.0
    # both thighs slower than this, both feet loaded = quiet standing [deg/s]
    standing_quiet_dps: 30.0
    # quiet standing must last this long before it is learnt [s]
    standing_hold_s: 0.5
    # time constant of the standing-angle estimate [s]
    standing_tau_s: 2.0
    # 1: quiet standing (as for standing_hold_s) in stair ascent or descent returns the mode to walk (beyond the paper: bounds a false or late stair mode to the next stop); 0: off [flag]
    standing_ends_stairs: true
    # negative loads are read as 0; below minus this they also name the insole's zero offset (fault insole_<leg>_negative) [N]
    load_negative_tolerance_n: 5.0
    # 1: after a transition, a gait event decides again only if its swing began after that transition (one step in the new mode: no SA->W and W->SD on the same step off the top stair); 0: off [flag]
    one_step_rule: true
    # 1: the paper's SD->W (ICF-2 at heel strike) ends stair descent; 0: stair descent ends at the first heel strike whose other thigh trails behind (level_contra_deg) or at quiet standing. The first floor step is a descent step to the thigh, and a contact seen early shrinks every descent step's ICF-2 to a floor step's: the paper's exit then fires mid-flight (docs/DESIGN.md, "Real wearers"). Where the level step cannot judge (an insole dead, or the other foot reading airborne at this heel strike), or where the trailing thigh is at or behind standing (off the stairs), the paper's exit is used either way [flag]
    descent_icf2_exit: false
    # W->SD that meets its cuts at a heel strike fires at the other foot's toe-off if that comes within this long (the trailing foot leaves the upper step: the descent goes on); a stopping step, after which both feet stay down, never fires. The transition is stamped at that toe-off, the start of the first swing the descent assistance changes. With the other insole dead, its toe-off is read from its thigh (flexed 2 deg above its angle at the heel strike); 0: always at the heel strike (the paper) [s]
    descent_confirm_s: 0.6
    # in stair descent, a heel strike with the other thigh this far or more behind its standing angle (the trailing foot no longer on a higher step: a level step) returns to walk, whatever ICF-2 says (a late exit when the paper's SD->W missed the bottom step); -60 = off [deg]
    level_contra_deg: -5.0
    # the same in stair ascent (the trailing thigh on a stair is at most ~8 deg behind standing, on level ground 14+); 4 deg below it is also the stance_min cut that ends an ascent while one foot's heel strikes go unseen (a dead insole), and in the double support after a landing while the trailing thigh still goes back at 60 deg/s or faster; -60 = off [deg]
    level_contra_ascent_deg: -11.0
    # in walk, a heel strike that lands like a stair step ends walking: the thigh still flexed this far above standing (a level step lands at 15-25), the other thigh not behind (-6 deg or more: it stands on the step below), and the swing's ICF-1 within stair_hysteresis_deg of the W->SA cut (a low stair swing the paper's W->SA missed by a few degrees); only after a heel strike with the other thigh behind since the last transition; 90 = off [deg]
    ascent_hs_angle_deg: 32.0
    # W->SA at a swing's flexion peak only while the other foot is down (or its insole dead) and its thigh moves no faster forward than this (its velocity low-passed over 0.05 s): a stair swing peaks while the other leg lifts the body from the step below, its thigh extending; a level step's peak read at its landing finds the other foot off or its thigh swinging forward, and a descent's stance thigh flexes as the body is lowered (a stair swing refused so is still caught at its landing, ascent_hs_angle_deg); 5000 = off [deg/s]
    ascent_other_max_dps: 0.0
    # a stair exit on the paper's feature (SA->W on ICF-1, SD->W on ICF-2) also needs the feature this far on the walking side of the entry cut (no flip-flop of one noisy feature around one cut); the W->SA cut less this also opens the stair step's ICF-1 window (ascent_hs_angle_deg) [deg]
    stair_hysteresis_deg: 3.0
    # a sit crossing counts only while the two thighs are within this of each other (sitting moves both thighs together; a swing moves one) [deg]
    sit_max_split_deg: 20.0
    # a sit crossing faster than this is not a sit-down or stand-up (a swing crosses at 300+ deg/s) [deg/s]
    sit_max_rate_dps: 250.0
    # sit-down event before the sit boundary: both thighs flexed this far above the standing angles learnt (standing_reference), together and both flexing, feet planted for sit_min_double_support_s (0: off, only the boundary crossing) [deg]
    sit_onset_deg: 15.0
    # stand-up event: the thigh falls this far below the wearer's seated angle, learnt while seated (0: off, only the sit boundary crossing) [deg]
    stand_rise_deg: 8.0
    # time constant of the seated-angle estimate [s]
    seated_tau_s: 0.5
    # 1: at start and after a stale gap the mode comes from posture (both thighs past the sit boundary = sit, else walk); 0: the initial mode, kept across gaps [flag]
    posture_mode: true
    # a thigh faster than this between two samples is an encoder spike: the sample is dropped and counted [deg/s]
    max_thigh_rate_dps: 1500.0
    # a stamp this far past the previous one (or before it) is a clock fault: rejected and counted unless the next samples continue from it, then it is a gap [s]
    max_jump_s: 10.0
    # an insole whose load stays within fault_load_tol_n this long while its thigh swings (flexes by fault_thigh_range_deg from its lowest angle) and the other foot's load changes is stuck (or dead at zero); at a loaded value 0.4 s (or this, if shorter) is enough: a loaded foot cannot swing [s]
    fault_window_s: 1.2
    # load change that proves a loaded insole alive; an unloaded insole is proven alive only by a contact (contact_on_n), so noise on a dead line is not life [N]
    fault_load_tol_n: 2.0
    # flexion from the thigh's lowest angle (a swing) that must move a live insole [deg]
    fault_thigh_range_deg: 20.0
    # a transient fault (spike, dropout, clock) stays reported this long [s]
    fault_hold_s: 2.0
    # per-wearer adaptation: level-walking strides needed before the cuts adapt to the wearer's range of motion; ICF-1/ICF-2 alone from half as many, 10 at least (0: off) [strides]
    adapt_min_strides: 20.0
    # thigh range of motion per level stride of the population the shipped cuts were trained on (median 43 deg; real level walking: 35-43 deg median per Camargo trial, kept clear by adapt_margin) [deg]
    adapt_nominal_rom_deg: 44.0
    # the cuts shrink at most to this fraction (misalignment shrinking the range of motion) [-]
    adapt_min_scale: 0.5
    # adapted cuts keep the wearer's own level steps (95th percentile) this fraction of the cut below them [-]
    adapt_margin: 0.25

recorder:
  ros__parameters:
    # output folder; empty = recordings/run_<date>_<time>
    output: ''
    # flush to disk at least this often [s]
    flush_interval_s: 1.0
    # start a new part above this size [MB]; 0 = never
    split_size_mb: 0.0
    # start a new part after this long [s]; 0 = never
    split_duration_s: 0.0
    # topics to record (of the package's own)
    topics: [/ewalk/joint_states, /ewalk/insole/left, /ewalk/insole/right, /locomotion/mode, /locomotion/mode_id,
  /locomotion/icf, /locomotion/transition, /ground_truth/mode, /diagnostics]
    # chunk compression inside the MCAP file
    compression: zstd
