"""gRPC failures as one exception type that names the status code."""
from __future__ import annotations

import functools
from typing import Any, Callable, Optional, TypeVar

import grpc

F = TypeVar("F", bound=Callable[..., Any])


class AnacalError(grpc.RpcError):
    """A failed anacald call: `code()` is the grpc.StatusCode, `details()` the server's message.

    str(err) reads like "NOT_FOUND: upload u-12 not found", so the code name is always visible.
    """

    def __init__(self, code: grpc.StatusCode, message: str, *, cause: Optional[BaseException] = None):
        super().__init__(f"{code.name}: {message}")
        self.status = code
        self.message = message
        self.cause = cause

    def code(self) -> grpc.StatusCode:
        return self.status

    def details(self) -> str:
        """The server's own message (str(err) words it for Python: keyword names, not CLI flags)."""
        return getattr(self, "server_message", None) or self.message

    @property
    def code_name(self) -> str:
        return self.status.name

    def __str__(self) -> str:
        return f"{self.status.name}: {self.message}"


# The server words some errors for anacal-cli users ("give --pixel-scale"); a Python user reads
# the keyword argument of Client.measure instead. `details()` keeps the server's text.
_FLAG_KEYWORDS = [("--ignore-wcs", "ignore_wcs=True"), ("--overwrite", "overwrite=True"),
                  ("--pixel-scale", "pixel_scale="), ("--noise-variance", "noise_variance="),
                  ("--shear-frame", "shear_frame="), ("--mask-bits", "mask_bits="), ("--mask-hdu", "mask_hdu="),
                  ("--variance-hdu", "variance_hdu="), ("--psf-grid", "psf_grid="), ("--mask", "mask="),
                  ("--psf", "psf=")]


def pythonic(message: str) -> str:
    """CLI wording -> Client keyword arguments: "--set fpfs.snr_min=-1" -> "snr_min=-1",
    "--pixel-scale" -> "pixel_scale=" (flags the client has no keyword for are left as they are)."""
    import re
    message = re.sub(r"--set (?:fpfs\.)?([A-Za-z_][\w.]*)=", r"\1=", message)
    for flag, keyword in _FLAG_KEYWORDS:
        message = re.sub(re.escape(flag) + r"(?![\w-])=?", keyword, message)
    return message


def from_rpc_error(err: grpc.RpcError) -> AnacalError:
    if isinstance(err, AnacalError):
        return err
    code = err.code() if hasattr(err, "code") else grpc.StatusCode.UNKNOWN
    details = err.details() if hasattr(err, "details") else str(err)
    out = AnacalError(code or grpc.StatusCode.UNKNOWN, pythonic(details or ""), cause=err)
    out.server_message = details or ""
    return out


def translated(fn: F) -> F:
    """Decorator: re-raise grpc.RpcError from `fn` as AnacalError (generators included)."""
    import inspect

    if inspect.isgeneratorfunction(fn):
        @functools.wraps(fn)
        def gen_wrapper(*args, **kwargs):
            try:
                yield from fn(*args, **kwargs)
            except AnacalError:
                raise
            except grpc.RpcError as err:
                raise from_rpc_error(err) from None
        return gen_wrapper  # type: ignore[return-value]

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except AnacalError:
            raise
        except grpc.RpcError as err:
            raise from_rpc_error(err) from None
    return wrapper  # type: ignore[return-value]
