# study control, condition free: its resolved experiment.
# seed: set per run (the study's seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]); add `seed: S` to
# get the config of the run (condition free, seed S). Replay its champion:
#   neuroevo study replay RESULTS --condition free --seed S --out F.mcap
name: control-free
description: Hold 90 deg for 3 s against a load of 0.3 of muscle 1's maximal torque;
  error only.
population: 40
generations: 500
plant: {}
encoding:
  name: common_drive
  params:
    n_cmd: 6
    n_inter: 16
    n_mu: 16
    dale: true
    masks: false
    recurrent: true
    input_to_motor: true
    evolve_delays: false
    max_delay: 5
    delay_substeps: 1
    substeps: 10
    dt_n_ms: 1.0
    tau_e_ms: 5.0
    tau_i_ms: 10.0
    t_ref_ms: 2.0
    theta_mv: 20.0
    v_reset_mv: 0.0
    w_max_mv: 50.0
    bias_min_mv: -10.0
    bias_max_mv: 30.0
    tau_m_min_ms: 5.0
    tau_m_max_ms: 50.0
    cmd_rate_max_hz: 100.0
    cmd_rate_base_hz: 0.0
    cmd_width_deg: null
    order: free
    gain_max: 1.0
    threshold_min_mv: -10.0
    threshold_max_mv: 30.0
    theta0_min_mv: 0.0
    theta0_max_mv: 30.0
    beta_min: -1.0
    beta_max: 1.0
    unit_sizes: null
    unit_muscle: null
task:
  episodes: 1
  duration_s: 3.0
  settle_s: 0.5
  resample_each_generation: false
  encoder_noise_sigma: 0.0
  name: hold
  target_deg: 90.0
  target_jitter_deg: 0.0
  theta0_deg: 90.0
  theta0_jitter_deg: 0.0
  load_nm: null
  load_fraction: 0.3
  load_rise_s: 0.0
fitness:
  mode: weighted
  effort_mode: spikes
  weights:
    error: 1.0
    overshoot: 0.0
    desens: 0.5
    effort: 0.0
    pain: 0.0
    contact: 0.0
    steadiness: 0.0
  objectives: null
algorithm:
  name: ga
  selection:
    name: tournament
    size: 3
  crossover:
    name: blend
    alpha: 0.5
  mutation:
    name: gaussian
    sigma: 0.1
    indpb: 0.05
  cxpb: 0.7
  mutpb: 0.9
  elitism: 2
  hall_of_fame: 5
  engine: numpy
checkpoint:
  interval: 20
  keep: 2
backend:
  name: local
  threads: null
initial_genomes: null
