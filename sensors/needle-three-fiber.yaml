# yaml-language-server: $schema=../schemas/sensor.schema.json
#
# A shape-sensing needle: three single-core fibers integrated in an 18 G stainless-steel
# needle, 120° apart, four active areas along its 165 mm length. The needle itself is the
# sensor — the fibers are bonded along their length inside it (no channel offset), and it
# bends in space, so the engine keeps the curvature vector and walks a rotation-minimising
# frame. With three cores and the common-mode column every node matrix is 3×3 and full
# rank. A design layout (uncalibrated), not a published device; the values below say
# where each one comes from.
name: needle-three-fiber
description: >-
  Three single-core fibers bonded in three lumens of an 18 G (Ø1.27 mm) stainless-steel
  needle, 120° apart on a 0.35 mm radius, four active areas at 10, 30, 65 and 115 mm
  from the tip; spatial, bonded, design values, uncalibrated.
provenance:
  - "18 G needle: outer diameter 1.270 mm (ISO 9626 nominal for 18 G)"
  - "Stainless steel (AISI 304) E = 193 GPa, α = 17.3e-6 1/K (handbook values)"
  - "Fibers: single-core silica, Ø0.125 mm cladding, E = 70 GPa, p_ε = 0.22 as in the reference"
  - "Lumen radius 0.35 mm, nodes at 10/30/65/115 mm, wavelengths: design choices"
sensor_length_mm: 165.0         # the needle's length: the sensor is the needle

optics:
  strain_response:
    kind: photo_elastic
    photo_elastic_coefficient: 0.22   # p_ε of silica, K_ε = 0.78 (as the reference, §III-A)
  # Effective thermal coefficient of a silica grating bonded in steel:
  # ξ + K_ε·α_steel = 6.45e-6 + 0.78 × 17.3e-6 = 1.9944e-5 1/K (≈ 31 pm/K at 1550 nm).
  # The common-mode term takes any uniform temperature out of the shape whatever its
  # value; K_T only scales the per-frame temperature diagnostic.
  temperature_coefficient_per_k: 1.9944e-5
  temperature_compensation: common_mode   # one K_T·ΔT per active area (eq. 8)
  strain_limit_percent: 1.5               # the default fiber limit (§II-B)

# Frame {n}: origin at the needle axis, +x toward fiber 1. The needle is modelled as a
# solid Ø1.27 mm steel rod (a needle with its stylet bonded in, the usual build of
# fiber-instrumented needles) with three Ø0.15 mm lumens (or closed grooves) on a circle
# of radius 0.35 mm at 0°, 120° and 240°: centres (0.35, 0), (−0.175, ±0.35·sin 120°) =
# (−0.175, ±0.30310889132455354) mm. Lumens reach 0.425 mm from the axis, inside the
# 0.635 mm outer radius, and are 0.606 mm apart. The epoxy filling the lumens is left out
# (its modulus, a few GPa, is negligible beside steel and silica): each lumen carries −E
# of the steel, each fiber adds its own 70 GPa. The section is symmetric under 120°
# rotation, so the modulus-weighted centroid is the axis and the lever arms are the core
# positions.
cross_section:
  elements:
    - kind: solid
      id: needle                        # 18 G, OD 1.270 mm, AISI 304, E 193 GPa
      diameter_mm: 1.27
      center: { x_mm: 0.0, z_mm: 0.0 }
      youngs_modulus_gpa: 193.0
    - { kind: hole, id: lumen-1, diameter_mm: 0.15, center: { x_mm: 0.35, z_mm: 0.0 }, host: needle }
    - { kind: hole, id: lumen-2, diameter_mm: 0.15, center: { x_mm: -0.175, z_mm: 0.30310889132455354 }, host: needle }
    - { kind: hole, id: lumen-3, diameter_mm: 0.15, center: { x_mm: -0.175, z_mm: -0.30310889132455354 }, host: needle }
    # single-core fibers, Ø0.125 mm, E 70 GPa (silica), centred in their lumens
    - { kind: core, id: core-1, diameter_mm: 0.125, center: { x_mm: 0.35, z_mm: 0.0 }, youngs_modulus_gpa: 70.0, host: lumen-1 }
    - { kind: core, id: core-2, diameter_mm: 0.125, center: { x_mm: -0.175, z_mm: 0.30310889132455354 }, youngs_modulus_gpa: 70.0, host: lumen-2 }
    - { kind: core, id: core-3, diameter_mm: 0.125, center: { x_mm: -0.175, z_mm: -0.30310889132455354 }, youngs_modulus_gpa: 70.0, host: lumen-3 }

# Four gratings per fiber, 5 mm long, 6 nm apart on each fiber: at the stated maximum
# curvature a core at 0.35 mm strains by 0.35 × 0.005 = 0.175 %, a shift of
# ±0.78 × 0.00175 × 1540 nm ≈ ±2.1 nm, plus ≈ ±1.6 nm for ±50 K; 6 nm keeps the peaks of
# one fiber apart. The three fibers are offset by 2 nm so every grating of the needle
# has its own wavelength (1529–1551 nm, inside the C band).
fibers:
  - id: f1
    core: core-1
    gratings:
      - { node: aa1, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
      - { node: aa4, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
  - id: f2
    core: core-2
    gratings:
      - { node: aa1, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
      - { node: aa4, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
  - id: f3
    core: core-3
    gratings:
      - { node: aa1, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
      - { node: aa4, reference_wavelength_nm: 1551.0, length_mm: 5.0 }

# Active areas at 10, 30, 65 and 115 mm from the needle tip: denser near the tip, where
# the tip deflection is most sensitive to the curvature profile. Design lever arms,
# no friction (bonded fibers do not slide), twist 0 (uncalibrated).
nodes:
  - id: aa1
    arc_position_mm: 10.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa2
    arc_position_mm: 30.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa3
    arc_position_mm: 65.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa4
    arc_position_mm: 115.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }

manipulator:
  kind: spatial                  # a needle bends in any direction
  flexible_length_mm: 165.0      # the whole needle is flexible, from the hub to the tip
  channel_offset_mm: 0.0         # the fibers are in the needle: the needle is the sensor
  channel_direction_deg: 0.0     # no offset, so no direction; 0 by convention
  mount: bonded                  # glued along their length: sensor arc = needle arc
  # 1/200 mm: surface strain 0.635 × 0.005 = 0.32 %, elastic for spring-temper 304
  # (yield ≥ 1 GPa ≈ 0.5 % at 193 GPa); tip deflection κL²/2 ≈ 68 mm, well beyond
  # what a steered 18 G needle reaches.
  max_curvature_per_mm: 0.005

reconstruction:
  # A needle loaded at its tip and held at the hub bends with a moment, and so a
  # curvature, growing linearly from the tip; the not-a-knot spline through four nodes
  # is the interpolating cubic, which reproduces that line exactly and extends it to the
  # tip (0–10 mm) and to the hub (115–165 mm).
  interpolation: not_a_knot
  extrapolation: extend
  samples: 331                   # every 0.5 mm over 165 mm
