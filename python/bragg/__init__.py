"""Bragg: fiber Bragg grating shape sensing from Python.

Load a sensor description, reconstruct frames of wavelengths into shapes, simulate
frames from the forward model and evaluate reconstructions against their truth. Every
number comes from the Rust library the ``bragg`` command line runs (the same values, bit
for bit); see ``python/README.md``.

>>> import bragg
>>> sensor = bragg.load("sensors/reference-cdm.yaml")
>>> sim = bragg.simulate(sensor, shape="constant", steps=5)
>>> result = sensor.reconstruct(sim.wavelengths_nm)
>>> result.tip_mm.shape
(5, 2)

Units are in the names (``_mm``, ``_nm``, ``_deg``, ``_per_mm``, ``_k``, ``_pm``); arrays
are float64 NumPy arrays with the frame as the first axis.
"""

from ._bragg import (
    DescriptionError,
    Diagnostic,
    Interrogator,
    Item,
    Reconstruction,
    Sensor,
    Simulation,
    Simulator,
    __version__,
    evaluate,
    load,
    loads,
    release_cached_arrays,
    serve,
    shapes,
    simulate,
    sweep,
)

__all__ = [
    "DescriptionError",
    "Diagnostic",
    "Interrogator",
    "Item",
    "Reconstruction",
    "Sensor",
    "Simulation",
    "Simulator",
    "__version__",
    "evaluate",
    "load",
    "loads",
    "release_cached_arrays",
    "serve",
    "shapes",
    "simulate",
    "sweep",
]
