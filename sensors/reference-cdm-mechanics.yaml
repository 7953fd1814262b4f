# yaml-language-server: $schema=../schemas/sensor.schema.json
#
# The two-fiber, three-node FBG shape sensor in the cable-driven continuum manipulator
# (CDM) of the reference paper, with its calibrated node geometry and friction gains.
# §, eq. and Table numbers refer to the paper; "RM" to the project's reference model
# (docs/reference-model.md), which fixes what the paper leaves open.
name: reference-cdm-mechanics
description: >-
  The reference sensor (reference-cdm.yaml, unchanged) with the CDM's mechanics described
  and the mechanics reconstruction chosen: each frame's profile is the rod equilibrium
  under the cable moment and the least unlikely loads that agree with the three nodes.
provenance:
  - "Geometry and materials: paper §II-B; lumen circle radius 0.100 mm (RM deviation D1)"
  - "Node geometry r_kj, θ_kj: paper Table II; friction gains: paper Table III"
  - "Reference wavelengths and K_T: not published; nominal values for simulation"
sensor_length_mm: 70.0          # at least the CDM's overall length, 70 mm (§II-A)

optics:
  strain_response:
    kind: photo_elastic
    photo_elastic_coefficient: 0.22   # p_ε = 0.22, K_ε = 1 − p_ε = 0.78 (§III-A)
  temperature_coefficient_per_k: 6.45e-6  # not published: silica, ≈ 10 pm/K at 1550 nm
  temperature_compensation: common_mode   # one K_T·ΔT per active area (eq. 8)
  strain_limit_percent: 1.5               # "strain range ... up to 1.5 %" (§II-B)

# Frame {n}: origin at the NiTi rod centre, +z toward the tube centre, +x toward fiber 1
# (RM "Units and frames"). Lumen centres on a circle of radius r = 0.100 mm about the tube
# centre (0, r), 120° apart: the rod lumen at (0, 0), the fiber lumens at
# (±r·sin 120°, r − r·cos 120°) = (±0.0866025, 0.15) mm (RM D1; the paper's "diameter"
# would make the lumens overlap).
cross_section:
  elements:
    - kind: solid
      id: tube                          # polycarbonate tube, OD 0.500 mm, E 2.6 GPa (§II-B)
      diameter_mm: 0.5
      center: { x_mm: 0.0, z_mm: 0.1 }
      youngs_modulus_gpa: 2.6
    - kind: hole
      id: lumen-rod                     # three lumens Ø0.150 mm (§II-B)
      diameter_mm: 0.15
      center: { x_mm: 0.0, z_mm: 0.0 }
      host: tube
    - kind: hole
      id: lumen-1
      diameter_mm: 0.15
      center: { x_mm: 0.08660254037844387, z_mm: 0.15 }
      host: tube
    - kind: hole
      id: lumen-2
      diameter_mm: 0.15
      center: { x_mm: -0.08660254037844387, z_mm: 0.15 }
      host: tube
    - kind: solid
      id: niti-rod                      # NiTi rod Ø0.125 mm, E 75 GPa (§II-B)
      diameter_mm: 0.125
      center: { x_mm: 0.0, z_mm: 0.0 }
      youngs_modulus_gpa: 75.0
      host: lumen-rod
    - kind: core
      id: core-1                        # fiber, 120 µm coating, E 70 GPa (§II-B)
      diameter_mm: 0.12
      center: { x_mm: 0.08660254037844387, z_mm: 0.15 }
      youngs_modulus_gpa: 70.0
      host: lumen-1
    - kind: core
      id: core-2
      diameter_mm: 0.12
      center: { x_mm: -0.08660254037844387, z_mm: 0.15 }
      youngs_modulus_gpa: 70.0
      host: lumen-2

# Two fibers, three 5 mm gratings each (§II-B). Reference wavelengths are not published:
# nominal values, distinct per grating, for simulation.
fibers:
  - id: f1
    core: core-1
    gratings:
      - { node: aa1, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1555.0, length_mm: 5.0 }
  - id: f2
    core: core-2
    gratings:
      - { node: aa1, reference_wavelength_nm: 1540.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1550.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1560.0, length_mm: 5.0 }

# Active areas 10 mm apart, AA1 5 mm from the distal end (§II-B). Lever arms in the
# paper's calibrated polar form (Table II; RM step 2): ℓx = r·sin α, ℓz = z_c + r·cos α
# with α = σ_k·θ_kj, σ_1 = +1, σ_2 = −1. Friction gains C_p, C_n: Table III. Twist offsets
# are not published: 0° (RM).
nodes:
  - id: aa1
    arc_position_mm: 5.0
    lever_arms:
      kind: polar
      cores:
        - { fiber: f1, radius_mm: 0.159, angle_deg: 60.848 }
        - { fiber: f2, radius_mm: 0.159, angle_deg: -60.848 }
    compensation:
      friction: { kind: per_sign, positive: 1.024, negative: 0.917 }
      twist_offset_deg: 0.0
  - id: aa2
    arc_position_mm: 15.0
    lever_arms:
      kind: polar
      cores:
        - { fiber: f1, radius_mm: 0.150, angle_deg: 60.790 }
        - { fiber: f2, radius_mm: 0.158, angle_deg: -60.790 }
    compensation:
      friction: { kind: per_sign, positive: 0.945, negative: 0.836 }
      twist_offset_deg: 0.0
  - id: aa3
    arc_position_mm: 25.0
    lever_arms:
      kind: polar
      cores:
        - { fiber: f1, radius_mm: 0.155, angle_deg: 60.733 }
        - { fiber: f2, radius_mm: 0.154, angle_deg: -60.733 }
    compensation:
      friction: { kind: per_sign, positive: 0.985, negative: 0.655 }
      twist_offset_deg: 0.0

manipulator:
  kind: planar                   # bidirectional planar bending (§II-A)
  flexible_length_mm: 35.0       # flexible length L (§II-A)
  channel_offset_mm: 2.45        # d_offset (§II-B)
  mount: tip_fixed_sliding       # sensor tip glued at the CDM tip, free to slide (§II-D)
  max_curvature_per_mm: 0.04487989505128276   # 90° over 35 mm: the calibration range (§IV-C)
  # The CDM's mechanics are not published. Only loads over stiffness shape the rod, so the
  # stiffness below is a nominal value and the priors are stated against it: a force of
  # σ = 0.4 N at the tip turns a straight segment by σL²/2EI ≈ 28°.
  mechanics:
    stiffness: { kind: uniform, bending_stiffness_n_mm2: 500.0 }   # nominal, not published
    actuation:
      cable_offset_mm: 1.5         # nominal: the cable's lumen off the CDM centreline
      friction: { kind: none }     # the cable moment is taken uniform along the segment
    loads:
      tip_force: { sigma_n: 0.4 }
      point_contacts:
        - { from_mm: 3.0, to_mm: 33.0, sigma_n: 0.4 }
      distributed:
        - { from_mm: 0.0, to_mm: 35.0, sigma_n_per_mm: 0.012 }
    measurement_noise_pm: 1.0      # node curvatures weighed by a 1 pm interrogator noise

reconstruction:
  interpolation: mechanics       # the rod fit; not_a_knot where it fails
  extrapolation: extend          # end polynomial extended (RM step 8)
  samples: 351                   # every 0.1 mm over 35 mm (RM step 12)

# Interrogator channels (a four-channel sm130 or a Hyperion): fiber 1 on channel 1, fiber
# 2 on channel 2. Peak windows are the defaults: midpoints between a fiber's reference
# wavelengths, so f1's gratings look in [1530, 1540), [1540, 1550), [1550, 1560) nm.
acquisition:
  channels:
    - { fiber: f1, channel: 1 }
    - { fiber: f2, channel: 2 }
