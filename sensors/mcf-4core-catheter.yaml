# yaml-language-server: $schema=../schemas/sensor.schema.json
#
# A catheter with a four-core multicore fiber (MCF) along its axis: a central core and
# three outer cores at 120°, gratings at ten active areas every 20 mm over 200 mm, and the
# central core as the temperature reference. Values: a commercial-style 4-core MCF
# (Ø125 µm silica cladding, outer cores on a 35 µm radius); a Pebax-like catheter body
# (Ø2.0 mm, 0.2 GPa) with the MCF glued in a Ø0.2 mm central lumen; 5 mm gratings,
# 4 nm apart in each core (1520–1556 nm). The MCF is on the catheter's centreline, so the
# channel offset is 0 and the mount is bonded: sensor and catheter share arc length.
name: mcf-4core-catheter
description: A 200 mm catheter with a 4-core multicore fiber on its axis, ten nodes, the central core as temperature reference.
provenance:
  - "Bragg example design (issue 9): typical 4-core MCF geometry, not a calibrated device."
sensor_length_mm: 200.0
optics:
  strain_response: { kind: photo_elastic, photo_elastic_coefficient: 0.22 }   # K_ε = 0.78 (silica)
  temperature_coefficient_per_k: 6.45e-6                                       # ≈ 10 pm/K at 1550 nm
  temperature_compensation: reference_core   # ΔT from the central core, then bending from the outer three
cross_section:
  elements:
    - { kind: solid, id: catheter, diameter_mm: 2.0, center: { x_mm: 0.0, z_mm: 0.0 }, youngs_modulus_gpa: 0.2 }
    - { kind: hole, id: lumen, diameter_mm: 0.2, center: { x_mm: 0.0, z_mm: 0.0 }, host: catheter }
    - kind: multicore
      id: mcf
      diameter_mm: 0.125
      center: { x_mm: 0.0, z_mm: 0.0 }
      youngs_modulus_gpa: 70.0
      host: lumen
      cores:
        - { kind: polar, id: c0, radius_mm: 0.0, angle_deg: 0.0 }
        - { kind: polar, id: c1, radius_mm: 0.035, angle_deg: 0.0 }
        - { kind: polar, id: c2, radius_mm: 0.035, angle_deg: 120.0 }
        - { kind: polar, id: c3, radius_mm: 0.035, angle_deg: 240.0 }
fibers:
  - id: mcf
    multicore: mcf
    cores:
      - core: c0
        temperature_reference: true   # on the neutral axis: sees temperature only
        gratings:
          - { node: aa1, reference_wavelength_nm: 1520.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1524.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1528.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1532.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1536.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1540.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1544.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1548.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1552.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1556.0, length_mm: 5.0 }
      - core: c1
        gratings:
          - { node: aa1, reference_wavelength_nm: 1520.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1524.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1528.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1532.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1536.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1540.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1544.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1548.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1552.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1556.0, length_mm: 5.0 }
      - core: c2
        gratings:
          - { node: aa1, reference_wavelength_nm: 1520.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1524.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1528.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1532.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1536.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1540.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1544.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1548.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1552.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1556.0, length_mm: 5.0 }
      - core: c3
        gratings:
          - { node: aa1, reference_wavelength_nm: 1520.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1524.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1528.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1532.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1536.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1540.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1544.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1548.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1552.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1556.0, length_mm: 5.0 }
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
    arc_position_mm: 50.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa4
    arc_position_mm: 70.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa5
    arc_position_mm: 90.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa6
    arc_position_mm: 110.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa7
    arc_position_mm: 130.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa8
    arc_position_mm: 150.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa9
    arc_position_mm: 170.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa10
    arc_position_mm: 190.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
manipulator:
  kind: spatial
  flexible_length_mm: 200.0
  channel_offset_mm: 0.0
  channel_direction_deg: 0.0
  mount: bonded
reconstruction: { interpolation: not_a_knot, extrapolation: extend, samples: 401 }   # every 0.5 mm
