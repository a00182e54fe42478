"""The compiled core (private): use the functions of hoverlab."""

from typing import Any

Recording: Any
_Estimator: Any

def __getattr__(name: str) -> Any: ...
