"""Type stubs of the native module (pyo3). Use the package's `kanegen.System`
and `kanegen.sweep`, which wrap these."""

from typing import Optional, Sequence

import numpy as np
import numpy.typing as npt

# simulate and sweep_csv: Ctrl-C raises KeyboardInterrupt with the rows so
# far as its attribute `partial` (simulate's dict with status -2; the CSV
# text of the finished runs).

def systems_json() -> str: ...
def eq40_json() -> str: ...
def sweep_csv(
    params: Sequence[str],
    case: int = 3,
    powered: bool = False,
    duration: float = 30.0,
    surface: str = "bowl",
    samples: Optional[int] = None,
    seed: int = 1,
    threads: Optional[int] = None,
    mu_s: float = 0.3,
    stop_on_slip: bool = False,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    model: str = "full",
) -> str: ...

class NativeSystem:
    def __init__(
        self,
        name: str = "top",
        surface: Optional[str] = None,
        params: Optional[dict[str, float]] = None,
        tape: bool = False,
    ) -> None: ...
    @staticmethod
    def from_autolev(
        text: str, name: str = "autolev", params: Optional[dict[str, float]] = None
    ) -> "NativeSystem": ...
    @property
    def run_defaults(self) -> dict[str, Optional[list[float]]]: ...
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
        self, x: npt.NDArray[np.float64], tau: float = 0.0, inputs: Optional[Sequence[float]] = None
    ) -> npt.NDArray[np.float64]: ...
    def mass_matrix(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def inverse_dynamics(
        self, x: npt.NDArray[np.float64], a: Sequence[float], inputs: Optional[Sequence[float]] = None
    ) -> npt.NDArray[np.float64]: ...
    def energy(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def simulate(
        self,
        x0: Sequence[float],
        duration: float,
        rtol: float = 1e-10,
        atol: float = 1e-10,
        method: str = "dop853",
        step: Optional[float] = None,
        t_eval: Optional[Sequence[float]] = None,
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
    ) -> dict: ...
