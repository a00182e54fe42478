"""Type stubs of hoverlab (the docstrings are in the module)."""

from typing import Any, Mapping, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

from . import design as design

FILTERS: tuple[str, ...]

ArrayLike = npt.ArrayLike

class Flags(TypedDict):
    acc_rejected: npt.NDArray[np.bool_]
    mag_rejected: npt.NDArray[np.bool_]
    gyr_rejected: npt.NDArray[np.bool_]
    at_rest: npt.NDArray[np.bool_]
    gimbal_clamped: npt.NDArray[np.bool_]
    mag_hard_iron: npt.NDArray[np.bool_]
    gyr_clipped: npt.NDArray[np.bool_]

class EstimateResult(TypedDict):
    quat: npt.NDArray[np.float64]
    euler_deg: npt.NDArray[np.float64]
    bias: Optional[npt.NDArray[np.float64]]
    sigma_deg: Optional[npt.NDArray[np.float64]]
    flags: Flags
    ns_per_sample: float

class BroadMetric(TypedDict):
    total_rmse_deg: Optional[float]
    inclination_rmse_deg: Optional[float]
    heading_rmse_deg: Optional[float]
    scored_samples: int
    skipped_samples: int
    total_deg: npt.NDArray[np.float64]
    inclination_deg: npt.NDArray[np.float64]
    heading_deg: npt.NDArray[np.float64]

def estimate(
    gyr: ArrayLike,
    acc: ArrayLike,
    mag: Optional[ArrayLike] = None,
    *,
    dt: Union[float, ArrayLike],
    filter: str = "mekf",
    frame: str = "ned",
    params: Optional[Mapping[str, Any]] = None,
    init: str = "calibration",
) -> EstimateResult: ...

class Estimator:
    def __init__(
        self, filter: str, dt: float, params: Optional[Mapping[str, Any]] = None, frame: str = "ned"
    ) -> None: ...
    def update(self, gyr: Sequence[float], acc: Sequence[float], mag: Optional[Sequence[float]] = None) -> None: ...
    def update_batch(self, gyr: ArrayLike, acc: ArrayLike, mag: Optional[ArrayLike] = None) -> EstimateResult: ...
    def initialize(self, quat: Sequence[float], bias: Optional[Sequence[float]] = None) -> None: ...
    def reset(self) -> None: ...
    @property
    def quat(self) -> npt.NDArray[np.float64]: ...
    @property
    def bias(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def filter(self) -> str: ...
    @property
    def dt(self) -> float: ...

class Recording:
    @property
    def t_s(self) -> npt.NDArray[np.float64]: ...
    @property
    def dt(self) -> npt.NDArray[np.float64]: ...
    @property
    def gyr(self) -> npt.NDArray[np.float64]: ...
    @property
    def acc(self) -> npt.NDArray[np.float64]: ...
    @property
    def mag(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def quat_ref(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def movement(self) -> Optional[npt.NDArray[np.bool_]]: ...
    @property
    def pwm_us(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def frame(self) -> str: ...
    @property
    def format(self) -> str: ...
    @property
    def reference_kind(self) -> str: ...
    @property
    def notes(self) -> list[str]: ...
    @property
    def source(self) -> str: ...
    def reference_timing(self, skip_s: float = 0.0) -> Optional[dict[str, float]]: ...
    def __len__(self) -> int: ...

def read(path: Any, format: Optional[str] = None, frame: Optional[str] = None) -> Recording: ...
def broad_metric(q_est: ArrayLike, q_ref: ArrayLike, movement: Optional[ArrayLike] = None) -> BroadMetric: ...
def simulate(scenario: Union[str, Mapping[str, Any]], seeds: int = 1) -> list[dict[str, Any]]: ...
