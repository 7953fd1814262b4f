# yaml-language-server: $schema=../schemas/sensor.schema.json
#
# A layout to compare with the reference: the same two-fiber sensing unit with five active
# areas instead of three, spread over the 35 mm flexible segment (centres 6.5 mm apart,
# from 3 mm to 29 mm), so the curvature profile is sampled where the reference's parabola
# has to extrapolate. The last node stays on the segment at the stated maximum curvature:
# bent 90° toward the channel the sliding sensor covers the segment in only 31.15 mm.
# Design values, uncalibrated.
# §, eq. and Table numbers refer to the paper; "RM" to the project's reference model
# (docs/reference-model.md), which fixes what the paper leaves open.
name: two-fiber-five-node
description: >-
  Two single-core fibers and a NiTi rod in a three-lumen polycarbonate tube, five active
  areas 6.5 mm apart, in the reference 35 mm planar CDM; design values, uncalibrated.
provenance:
  - "Geometry and materials: paper §II-B; lumen circle radius 0.100 mm (RM deviation D1)"
  - "Lever arms from the cross-section (design form); gains 1 and twist 0 (uncalibrated)"
  - "Five nodes at 3, 9.5, 16, 22.5, 29 mm: a design choice, not from the paper"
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

# Two fibers, five 5 mm gratings each; nominal reference wavelengths, 8 nm apart.
fibers:
  - id: f1
    core: core-1
    gratings:
      - { node: aa1, reference_wavelength_nm: 1530.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1538.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1546.0, length_mm: 5.0 }
      - { node: aa4, reference_wavelength_nm: 1554.0, length_mm: 5.0 }
      - { node: aa5, reference_wavelength_nm: 1562.0, length_mm: 5.0 }
  - id: f2
    core: core-2
    gratings:
      - { node: aa1, reference_wavelength_nm: 1534.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1542.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1550.0, length_mm: 5.0 }
      - { node: aa4, reference_wavelength_nm: 1558.0, length_mm: 5.0 }
      - { node: aa5, reference_wavelength_nm: 1566.0, length_mm: 5.0 }

# Five active areas 6.5 mm apart; lever arms from the cross-section (design form).
nodes:
  - id: aa1
    arc_position_mm: 3.0
    lever_arms: { kind: cross_section }
    compensation:
      friction: { kind: none }
      twist_offset_deg: 0.0
  - id: aa2
    arc_position_mm: 9.5
    lever_arms: { kind: cross_section }
    compensation:
      friction: { kind: none }
      twist_offset_deg: 0.0
  - id: aa3
    arc_position_mm: 16.0
    lever_arms: { kind: cross_section }
    compensation:
      friction: { kind: none }
      twist_offset_deg: 0.0
  - id: aa4
    arc_position_mm: 22.5
    lever_arms: { kind: cross_section }
    compensation:
      friction: { kind: none }
      twist_offset_deg: 0.0
  - id: aa5
    arc_position_mm: 29.0
    lever_arms: { kind: cross_section }
    compensation:
      friction: { kind: none }
      twist_offset_deg: 0.0

manipulator:
  kind: planar                   # bidirectional planar bending (§II-A)
  flexible_length_mm: 35.0       # flexible length L (§II-A)
  channel_offset_mm: 2.45        # d_offset (§II-B)
  mount: tip_fixed_sliding       # sensor tip glued at the CDM tip, free to slide (§II-D)
  max_curvature_per_mm: 0.04487989505128276   # 90° over 35 mm: the calibration range (§IV-C)

reconstruction:
  interpolation: not_a_knot      # MATLAB `spline` (RM step 8)
  extrapolation: extend          # end polynomial extended (RM step 8)
  samples: 351                   # every 0.1 mm over 35 mm (RM step 12)
