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
        return self.message

    @property
    def code_name(self) -> str:
        return self.status.name

    def __str__(self) -> str:
        return f"{self.status.name}: {self.message}"


def from_rpc_error(err: grpc.RpcError) -> AnacalError:
    if isinstance(err, AnacalError):
        return err
    code = err.code() if hasattr(err, "code") else grpc.StatusCode.UNKNOWN
    details = err.details() if hasattr(err, "details") else str(err)
    return AnacalError(code or grpc.StatusCode.UNKNOWN, details or "", cause=err)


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
