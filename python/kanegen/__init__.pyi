"""Type stubs of the kanegen package."""

from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

ArrayLike = Union[npt.ArrayLike, Sequence[float]]

def systems() -> list[dict[str, Any]]: ...
def eq40() -> dict[str, Any]: ...

# Ctrl-C during System.simulate or sweep raises KeyboardInterrupt with the
# rows so far as its attribute `partial`: a Trajectory (status -2) from
# simulate, the finished runs (a DataFrame, or a dict with as_frame=False)
# from sweep.

class Trajectory:
    t: npt.NDArray[np.float64]
    x: npt.NDArray[np.float64]
    outputs: npt.NDArray[np.float64]
    events: list[tuple[float, str, str]]
    status: int  # 0 finished, 1 terminal event, -1 failed, -2 interrupted
    message: str
    steps: int
    state_names: list[str]
    output_names: list[str]
    @property
    def success(self) -> bool: ...
    def __getitem__(self, name: str) -> npt.NDArray[np.float64]: ...
    def to_pandas(self) -> Any: ...

class System:
    def __init__(
        self,
        name: str = "top",
        surface: Optional[str] = None,
        params: Optional[dict[str, float]] = None,
        tape: bool = False,
    ) -> None: ...
    @classmethod
    def from_autolev(
        cls, text: str, name: str = "autolev", params: Optional[dict[str, float]] = None
    ) -> "System": ...
    @property
    def run_defaults(self) -> dict[str, Any]: ...
    @property
    def name(self) -> str: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def params(self) -> dict[str, float]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    def xdot(
        self, x: ArrayLike, tau: float = 0.0, inputs: Optional[Sequence[float]] = None
    ) -> npt.NDArray[np.float64]: ...
    def mass_matrix(self, x: ArrayLike) -> npt.NDArray[np.float64]: ...
    def inverse_dynamics(
        self, x: ArrayLike, a: Sequence[float], inputs: Optional[Sequence[float]] = None
    ) -> npt.NDArray[np.float64]: ...
    def energy(self, x: ArrayLike) -> npt.NDArray[np.float64]: ...
    def simulate(
        self,
        x0: Optional[ArrayLike] = None,
        duration: Optional[float] = None,
        *,
        rtol: float = 1e-10,
        atol: float = 1e-10,
        method: str = "dop853",
        step: Optional[float] = None,
        t_eval: Optional[ArrayLike] = None,
        grid: Optional[float] = None,
        max_steps: int = 2000000,
        powered: bool = False,
        model: str = "full",
        fall_limit: float = 60.0,
        mu_s: float = 0.3,
        stop_on_slip: bool = False,
        orientation: str = "euler123",
        contact: str = "rolling",
        friction: str = "exact",
        mu_k: float = 0.25,
        v_eps: float = 1.0,
    ) -> Trajectory: ...

def sweep(params: Sequence[str], *, as_frame: bool = True, **kw: Any) -> Any: ...
