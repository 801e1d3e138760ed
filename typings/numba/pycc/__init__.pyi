# numba.pycc.CC as robmot/_aot.py uses it (see ../__init__.pyi)
from collections.abc import Callable
from typing import Any, TypeVar

_F = TypeVar("_F", bound=Callable[..., Any])

class CC:
    output_dir: str
    target_cpu: str
    verbose: bool
    def __init__(self, extension_name: str, source_module: str | None = ...) -> None: ...
    # export(name, signature)(f): f, compiled into the module as `name` with that signature
    def export(self, exported_name: str, sig: str) -> Callable[[_F], _F]: ...
    def compile(self) -> None: ...

def __getattr__(name: str) -> Any: ...
