"""Type stubs of the native module (the Rust binding crate); use the ``v2g`` package."""

import os
from typing import Optional, Union

FLEET_COLUMNS: list[str]

def storage_law(label: str, tests: bytes) -> str: ...
def cycle_law(label: str, tests: bytes) -> str: ...
def rate_law(label: str, tests: bytes) -> str: ...

class InfeasibleSession(ValueError):
    """No schedule meets the session's target."""

    reachable: Optional[tuple[float, float]]

class Model:
    @staticmethod
    def load(checkpoint_dir: Union[str, os.PathLike[str]]) -> Model: ...
    @property
    def checkpoint_dir(self) -> str: ...
    @property
    def optional_inputs(self) -> list[str]: ...
    def rate_parts(
        self,
        age_days: bytes,
        temperature_c: bytes,
        c_rate: bytes,
        efc: Optional[bytes] = None,
        soc: Optional[bytes] = None,
        history_temperature_c: Optional[bytes] = None,
    ) -> tuple[bytes, bytes]: ...
    def schedule(
        self,
        kind: str,
        session: str,
        rho: Optional[float] = None,
        method_name: str = "pgd",
        algorithm_name: str = "newton",
        strict: bool = False,
    ) -> str: ...
    def fleet(
        self,
        sessions_csv: bytes,
        kind: str,
        base_session: str,
        algorithm_name: str = "newton",
        threads: Optional[int] = None,
    ) -> list[tuple[str, list[object]]]: ...
    def storage_tests(
        self, label: str, tests: bytes, celsius: Optional[float] = None
    ) -> str: ...
    def cycle_tests(
        self, label: str, tests: bytes, c_rate: float, celsius: Optional[float] = None
    ) -> str: ...
    def export(self) -> str: ...
