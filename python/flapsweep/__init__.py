"""flapsweep: the quasi-steady blade-element aerodynamics of flapping wings (Sane & Dickinson
2002, the MFI force-map paper, Cheng et al. 2010), evaluated in-process by the flapsweep engine.

    import flapsweep as fs
    spec = fs.Spec.load("examples/hover-map.toml")
    ds = fs.sweep(spec, backend="cpu")              # an xarray.Dataset over the axes
    tr = fs.trace(spec.with_(stroke_amplitude_deg=120, alpha_mid_deg=45, axis=0.25))
    f = fs.fit("wing.toml", forces_df, free=["lift_coefficients", "drag_coefficients"])

Errors are exceptions (`SpecError`, `RequestError`, `OutputError`, `DeviceError`, `FitError`,
`MapError`, all `FlapsweepError`) whose messages are the command line's. `flapsweep.dask`
runs a Zarr sweep's shards on a Dask cluster.
"""

from ._api import (
    FitResult,
    ForceMap,
    Reduced,
    Validation,
    fit,
    open_output,
    sensitivity,
    sweep,
    trace,
    validate,
    wing,
)
from ._flapsweep import (
    DeviceError,
    FitError,
    FlapsweepError,
    MapError,
    OutputError,
    RequestError,
    SpecError,
    __version__,
)
from ._spec import Axis, Spec

__all__ = [
    "Axis",
    "DeviceError",
    "FitError",
    "FitResult",
    "FlapsweepError",
    "ForceMap",
    "MapError",
    "OutputError",
    "Reduced",
    "RequestError",
    "Spec",
    "SpecError",
    "Validation",
    "__version__",
    "fit",
    "open_output",
    "sensitivity",
    "sweep",
    "trace",
    "validate",
    "wing",
]
