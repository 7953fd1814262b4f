# yaml-language-server: $schema=../schemas/sensor.schema.json
#
# A layout to compare with the reference: three fibers 120° apart in the same three-lumen
# tube (no NiTi rod), three active areas, in the reference CDM. With three cores and the
# common-mode column every node matrix is square and full rank, so a uniform temperature
# change is separated from bending exactly instead of by a minimum-norm projection.
name: three-fiber-120
description: >-
  Three single-core fibers at 120° in a three-lumen polycarbonate tube, three active
  areas, in the reference 35 mm planar CDM. Design values, uncalibrated.
provenance:
  - "Tube, fibers, CDM and node positions as in reference-cdm (paper §II); NiTi rod removed"
  - "Lumen circle radius 0.100 mm (reference model D1); wavelengths nominal"
sensor_length_mm: 70.0

optics:
  strain_response: { kind: photo_elastic, photo_elastic_coefficient: 0.22 }
  temperature_coefficient_per_k: 6.45e-6
  temperature_compensation: common_mode
  strain_limit_percent: 1.5

# Frame {n} here: origin at the tube centre, +x toward fiber 1. Lumens on a circle of
# radius 0.100 mm at 0°, 120° and 240° from +x.
cross_section:
  elements:
    - { kind: solid, id: tube, diameter_mm: 0.5, center: { x_mm: 0.0, z_mm: 0.0 }, youngs_modulus_gpa: 2.6 }
    - { kind: hole, id: lumen-1, diameter_mm: 0.15, center: { x_mm: 0.1, z_mm: 0.0 }, host: tube }
    - { kind: hole, id: lumen-2, diameter_mm: 0.15, center: { x_mm: -0.05, z_mm: 0.08660254037844387 }, host: tube }
    - { kind: hole, id: lumen-3, diameter_mm: 0.15, center: { x_mm: -0.05, z_mm: -0.08660254037844387 }, host: tube }
    - { kind: core, id: core-1, diameter_mm: 0.12, center: { x_mm: 0.1, z_mm: 0.0 }, youngs_modulus_gpa: 70.0, host: lumen-1 }
    - { kind: core, id: core-2, diameter_mm: 0.12, center: { x_mm: -0.05, z_mm: 0.08660254037844387 }, youngs_modulus_gpa: 70.0, host: lumen-2 }
    - { kind: core, id: core-3, diameter_mm: 0.12, center: { x_mm: -0.05, z_mm: -0.08660254037844387 }, youngs_modulus_gpa: 70.0, host: lumen-3 }

fibers:
  - id: f1
    core: core-1
    gratings:
      - { node: aa1, reference_wavelength_nm: 1530.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1540.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1550.0, length_mm: 5.0 }
  - id: f2
    core: core-2
    gratings:
      - { node: aa1, reference_wavelength_nm: 1533.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1543.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1553.0, length_mm: 5.0 }
  - id: f3
    core: core-3
    gratings:
      - { node: aa1, reference_wavelength_nm: 1536.0, length_mm: 5.0 }
      - { node: aa2, reference_wavelength_nm: 1546.0, length_mm: 5.0 }
      - { node: aa3, reference_wavelength_nm: 1556.0, length_mm: 5.0 }

nodes:
  - id: aa1
    arc_position_mm: 5.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa2
    arc_position_mm: 15.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }
  - id: aa3
    arc_position_mm: 25.0
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0.0 }

manipulator:
  kind: planar
  flexible_length_mm: 35.0
  channel_offset_mm: 2.45
  mount: tip_fixed_sliding
  max_curvature_per_mm: 0.04487989505128276   # 90° over 35 mm

reconstruction: { interpolation: not_a_knot, extrapolation: extend, samples: 351 }
