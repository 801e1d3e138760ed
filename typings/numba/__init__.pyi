# The part of numba robmot/ uses, annotated for mypy (numba ships a py.typed marker, but its
# API is unannotated). mypy reads these stubs instead of numba's source (pyproject.toml
# [tool.mypy] mypy_path); everything not declared here is Any.
from collections.abc import Callable
from typing import Any, TypeVar

_F = TypeVar("_F", bound=Callable[..., Any])

# njit(cache=True)(f): numba's dispatcher compiles f for the argument types it is called with
# and returns what f returns (numba's scalars and arrays as Python floats, ints and numpy
# arrays): to a type checker it is f. Only the keyword robmot/ passes is declared.
def njit(*, cache: bool = ...) -> Callable[[_F], _F]: ...
def __getattr__(name: str) -> Any: ...
