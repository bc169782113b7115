"""Type stubs of the extension module (python/src/lib.rs). Use the package's functions
(`flapsweep.sweep`, …); these are what they call."""

from typing import Any, Callable, Optional

import numpy as np
import numpy.typing as npt

__version__: str

class FlapsweepError(Exception): ...

class SpecError(FlapsweepError):
    path: Optional[str]
    line: Optional[int]
    column: Optional[int]
    key: Optional[str]

class RequestError(FlapsweepError): ...
class OutputError(FlapsweepError): ...
class DeviceError(FlapsweepError): ...

class FitError(FlapsweepError):
    path: Optional[str]
    line: Optional[int]
    column: Optional[int]

class MapError(FlapsweepError): ...

class Spec:
    @staticmethod
    def load(path: str) -> Spec: ...
    @staticmethod
    def parse(text: str, source: str, dir: str) -> Spec: ...
    @staticmethod
    def hover_map() -> Spec: ...
    @property
    def text(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def dir(self) -> str: ...
    @property
    def combinations(self) -> int: ...
    @property
    def sampling(self) -> str: ...
    @property
    def axes(self) -> list[tuple[str, str, str, list[float], Optional[list[str]]]]: ...
    def with_changes(self, changes: list[tuple[str, str, str]]) -> Spec: ...

class SweepResult:
    rows: Optional[np.ndarray]
    out: str
    sidecar: str
    rows_done: int
    kept: int
    resumed_at: int
    already_complete: bool
    elapsed_s: float
    files: list[str]
    described: list[str]

class ForceMap:
    @staticmethod
    def open(path: str) -> ForceMap: ...
    @property
    def axes(self) -> list[tuple[str, str, list[float], Optional[list[str]]]]: ...
    @property
    def columns(self) -> list[tuple[str, str]]: ...
    def query(
        self, names: list[str], values: npt.NDArray[np.float64], clamp: bool
    ) -> npt.NDArray[np.float64]: ...
    def invert(
        self,
        targets: list[tuple[str, float]],
        fix: list[tuple[str, float]] = ...,
        weights: list[tuple[str, float]] = ...,
        max: int = 10,
        tolerance: float = 1e-9,
    ) -> str: ...

def section_of(key: str) -> Optional[str]: ...
def columns(spec: Spec) -> list[tuple[str, str, str]]: ...
def wing(preset: Optional[str] = None, csv: Optional[str] = None) -> str: ...
def trace(
    spec: Spec, index: Optional[int] = None
) -> tuple[npt.NDArray[np.float64], list[tuple[str, str]], list[float]]: ...
def sweep(
    spec: Spec,
    out: Optional[str] = None,
    backend_name: str = "auto",
    adapter: Optional[str] = None,
    reductions: Optional[str] = None,
    shard: Optional[tuple[int, int]] = None,
    force: bool = False,
    resume: bool = False,
    chunk_rows: Optional[int] = None,
    zarr_chunk_kib: Optional[int] = None,
    on_device_error: str = "fail",
    progress: Optional[Callable[[int, int], Any]] = None,
) -> SweepResult: ...
def verify_store(store: str) -> str: ...
def merge_reduced(out: str, parts: list[str], force: bool) -> list[str]: ...
def sensitivity(
    spec: Spec,
    outputs: list[str],
    n: int,
    second_order: bool = False,
    batches: int = 16,
    backend_name: str = "auto",
    adapter: Optional[str] = None,
    evaluations: Optional[str] = None,
    force: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> str: ...
def read_forces(path: str) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def fit_forces(
    spec: Spec,
    t: npt.NDArray[np.float64],
    f: npt.NDArray[np.float64],
    free: str,
    window: Optional[tuple[float, float]] = None,
    ridge: Optional[float] = None,
    file: str = "<forces>",
) -> tuple[str, npt.NDArray[np.float64], list[str]]: ...
def validate_spec(
    spec: Spec,
    sample: Optional[int] = None,
    seed: int = 1,
    backend_name: str = "auto",
    adapter: Optional[str] = None,
    worst: int = 8,
) -> tuple[str, str, int, int]: ...
def main(argv: list[str]) -> int: ...
