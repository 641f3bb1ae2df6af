# The reward of the terrain-aware mode selectors (seeds 000 and 001), one weight per term.
# r = w_label·label − w_tilt·Σ_{θ ∈ pitch, roll}(exp(min(|θ|, θ_clip)/θ0) − 1)·[|θ| > θ_thr]
#     − w_switch·E_transition + w_progress·Δx − w_roughness·sqrt(v_y² + v_z²) − w_energy·C
# Units: angles in degrees, energy in J, distance in m, speeds in m/s, C in J/m.
reward:
  version: 2
  label: 1.0            # +1 acceptable, −1 dangerous (a fault or the expert's mark), 0 else
  tilt: 0.05            # weight of the thresholded exponential pitch/roll penalty
  tilt_scale_deg: 10.0  # θ0
  tilt_threshold_deg: 8.0   # θ_thr: no penalty below
  tilt_clip_deg: 30.0   # θ_clip: the fault rules tip over at 29°; past it the step is a fault (−1); term ≤ 0.95 per axis
  switch_per_kj: 0.2    # per kJ of the mode-change transition path
  progress_per_m: 2.0   # per metre gained along the heading in the step
  roughness_s_per_m: 5.0    # per m/s of body lateral + vertical speed
  energy_per_kj_per_m: 0.1  # per kJ/m of the step's measured cost (R*'s C)
