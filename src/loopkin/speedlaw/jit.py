"""numba's ``njit`` as loopkin's compiled kernels use it: cached on disk (the first call on a new machine compiles,
later processes load the cache), without the GIL, numpy's error model; typed as the identity (numba ships no type
information)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

_F = TypeVar("_F", bound=Callable[..., Any])
#: numba's decorator, typed as the identity.
njit = cast(Callable[[_F], _F], numba.njit(cache=True, nogil=True, error_model="numpy"))
