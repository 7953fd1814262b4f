# yaml-language-server: $schema=../schemas/sensor.schema.json
#
# A 400 mm catheter with a spun seven-core multicore fiber on its axis: a straight central
# core and six outer cores on a 35 µm radius, wound at a 15 mm pitch (right-handed), with
# gratings at twenty active areas every 20 mm. A 5 mm grating covers 120° of the helix, so
# each outer core reads its lever arm shrunk by sinc(60°) = 0.827 (Bragg averages the
# helix over every grating). The central core is the temperature reference. Typical of
# commercial shape-sensing MCF; not a calibrated device.
name: mcf-7core-helical
description: A 400 mm catheter with a spun 7-core multicore fiber (15 mm pitch), twenty nodes, central reference core.
provenance:
  - "Bragg example design (issue 9): typical spun 7-core MCF geometry, not a calibrated device."
sensor_length_mm: 400.0
optics:
  strain_response: { kind: photo_elastic, photo_elastic_coefficient: 0.22 }   # K_ε = 0.78
  temperature_coefficient_per_k: 6.45e-6
  temperature_compensation: reference_core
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
        - { kind: polar, id: c1, radius_mm: 0.035, angle_deg: 0.0, helix: { pitch_mm: 15.0, handedness: right } }
        - { kind: polar, id: c2, radius_mm: 0.035, angle_deg: 60.0, helix: { pitch_mm: 15.0, handedness: right } }
        - { kind: polar, id: c3, radius_mm: 0.035, angle_deg: 120.0, helix: { pitch_mm: 15.0, handedness: right } }
        - { kind: polar, id: c4, radius_mm: 0.035, angle_deg: 180.0, helix: { pitch_mm: 15.0, handedness: right } }
        - { kind: polar, id: c5, radius_mm: 0.035, angle_deg: 240.0, helix: { pitch_mm: 15.0, handedness: right } }
        - { kind: polar, id: c6, radius_mm: 0.035, angle_deg: 300.0, helix: { pitch_mm: 15.0, handedness: right } }
fibers:
  - id: mcf
    multicore: mcf
    cores:
      - core: c0
        temperature_reference: true
        gratings:
          - { node: aa1, reference_wavelength_nm: 1515.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1517.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1519.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1521.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1523.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1525.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1527.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
          - { node: aa11, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
          - { node: aa12, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
          - { node: aa13, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
          - { node: aa14, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
          - { node: aa15, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
          - { node: aa16, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
          - { node: aa17, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
          - { node: aa18, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
          - { node: aa19, reference_wavelength_nm: 1551.0, length_mm: 5.0 }
          - { node: aa20, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
      - core: c1
        gratings:
          - { node: aa1, reference_wavelength_nm: 1515.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1517.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1519.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1521.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1523.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1525.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1527.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
          - { node: aa11, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
          - { node: aa12, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
          - { node: aa13, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
          - { node: aa14, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
          - { node: aa15, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
          - { node: aa16, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
          - { node: aa17, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
          - { node: aa18, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
          - { node: aa19, reference_wavelength_nm: 1551.0, length_mm: 5.0 }
          - { node: aa20, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
      - core: c2
        gratings:
          - { node: aa1, reference_wavelength_nm: 1515.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1517.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1519.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1521.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1523.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1525.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1527.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
          - { node: aa11, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
          - { node: aa12, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
          - { node: aa13, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
          - { node: aa14, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
          - { node: aa15, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
          - { node: aa16, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
          - { node: aa17, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
          - { node: aa18, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
          - { node: aa19, reference_wavelength_nm: 1551.0, length_mm: 5.0 }
          - { node: aa20, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
      - core: c3
        gratings:
          - { node: aa1, reference_wavelength_nm: 1515.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1517.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1519.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1521.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1523.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1525.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1527.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
          - { node: aa11, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
          - { node: aa12, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
          - { node: aa13, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
          - { node: aa14, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
          - { node: aa15, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
          - { node: aa16, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
          - { node: aa17, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
          - { node: aa18, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
          - { node: aa19, reference_wavelength_nm: 1551.0, length_mm: 5.0 }
          - { node: aa20, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
      - core: c4
        gratings:
          - { node: aa1, reference_wavelength_nm: 1515.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1517.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1519.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1521.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1523.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1525.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1527.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
          - { node: aa11, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
          - { node: aa12, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
          - { node: aa13, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
          - { node: aa14, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
          - { node: aa15, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
          - { node: aa16, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
          - { node: aa17, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
          - { node: aa18, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
          - { node: aa19, reference_wavelength_nm: 1551.0, length_mm: 5.0 }
          - { node: aa20, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
      - core: c5
        gratings:
          - { node: aa1, reference_wavelength_nm: 1515.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1517.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1519.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1521.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1523.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1525.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1527.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
          - { node: aa11, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
          - { node: aa12, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
          - { node: aa13, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
          - { node: aa14, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
          - { node: aa15, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
          - { node: aa16, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
          - { node: aa17, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
          - { node: aa18, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
          - { node: aa19, reference_wavelength_nm: 1551.0, length_mm: 5.0 }
          - { node: aa20, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
      - core: c6
        gratings:
          - { node: aa1, reference_wavelength_nm: 1515.0, length_mm: 5.0 }
          - { node: aa2, reference_wavelength_nm: 1517.0, length_mm: 5.0 }
          - { node: aa3, reference_wavelength_nm: 1519.0, length_mm: 5.0 }
          - { node: aa4, reference_wavelength_nm: 1521.0, length_mm: 5.0 }
          - { node: aa5, reference_wavelength_nm: 1523.0, length_mm: 5.0 }
          - { node: aa6, reference_wavelength_nm: 1525.0, length_mm: 5.0 }
          - { node: aa7, reference_wavelength_nm: 1527.0, length_mm: 5.0 }
          - { node: aa8, reference_wavelength_nm: 1529.0, length_mm: 5.0 }
          - { node: aa9, reference_wavelength_nm: 1531.0, length_mm: 5.0 }
          - { node: aa10, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
          - { node: aa11, reference_wavelength_nm: 1535.0, length_mm: 5.0 }
          - { node: aa12, reference_wavelength_nm: 1537.0, length_mm: 5.0 }
          - { node: aa13, reference_wavelength_nm: 1539.0, length_mm: 5.0 }
          - { node: aa14, reference_wavelength_nm: 1541.0, length_mm: 5.0 }
          - { node: aa15, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
          - { node: aa16, reference_wavelength_nm: 1545.0, length_mm: 5.0 }
          - { node: aa17, reference_wavelength_nm: 1547.0, length_mm: 5.0 }
          - { node: aa18, reference_wavelength_nm: 1549.0, length_mm: 5.0 }
          - { node: aa19, reference_wavelength_nm: 1551.0, length_mm: 5.0 }
          - { node: aa20, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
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
  - id: aa11
    arc_position_mm: 210.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa12
    arc_position_mm: 230.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa13
    arc_position_mm: 250.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa14
    arc_position_mm: 270.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa15
    arc_position_mm: 290.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa16
    arc_position_mm: 310.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa17
    arc_position_mm: 330.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa18
    arc_position_mm: 350.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa19
    arc_position_mm: 370.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa20
    arc_position_mm: 390.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
manipulator:
  kind: spatial
  flexible_length_mm: 400.0
  channel_offset_mm: 0.0
  channel_direction_deg: 0.0
  mount: bonded
reconstruction: { interpolation: not_a_knot, extrapolation: extend, samples: 801 }   # every 0.5 mm
