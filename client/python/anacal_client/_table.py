"""Catalogue streams (CatalogSchema + CatalogBatch messages) -> astropy Table, column by column."""
from __future__ import annotations

from typing import Any, Dict, Iterable, List, Optional

import numpy as np

from ._proto.anacal.v1 import common_pb2

_DTYPES = {
    common_pb2.DATA_TYPE_FLOAT64: np.dtype("<f8"),
    common_pb2.DATA_TYPE_FLOAT32: np.dtype("<f4"),
    common_pb2.DATA_TYPE_INT32: np.dtype("<i4"),
    common_pb2.DATA_TYPE_INT64: np.dtype("<i8"),
    common_pb2.DATA_TYPE_BOOL: np.dtype("|b1"),
}
# Which Column oneof case may carry which schema dtype (raw_le carries any).
_TYPED_CASES = {
    "f8": common_pb2.DATA_TYPE_FLOAT64,
    "f4": common_pb2.DATA_TYPE_FLOAT32,
    "i4": common_pb2.DATA_TYPE_INT32,
    "i8": common_pb2.DATA_TYPE_INT64,
    "b1": common_pb2.DATA_TYPE_BOOL,
}


def header_value(card: common_pb2.HeaderCard) -> Any:
    """A HeaderCard's value in its declared kind (text if it does not parse)."""
    kind = card.kind
    text = card.value
    try:
        if kind == common_pb2.HeaderCard.KIND_INT:
            return int(text)
        if kind == common_pb2.HeaderCard.KIND_DOUBLE:
            return float(text)
        if kind == common_pb2.HeaderCard.KIND_BOOL:
            return text.strip().upper() in ("T", "TRUE", "1", "YES")
    except ValueError:
        return text
    return text


def header_meta(cards: Iterable[common_pb2.HeaderCard]) -> Dict[str, Any]:
    meta: Dict[str, Any] = {}
    comments: Dict[str, str] = {}
    for card in cards:
        meta[card.key] = header_value(card)
        if card.comment:
            comments[card.key] = card.comment
    if comments:
        meta["header_comments"] = comments
    return meta


class CatalogAssembler:
    """Collects the batches of one catalogue and builds the Table at the end.

    Checks what a silent mismatch would hide: batch order (first_row), column count, and that
    every column of a batch holds n_rows values of the schema's dtype.
    """

    def __init__(self, schema: common_pb2.CatalogSchema):
        self.schema = schema
        self.names = [c.name for c in schema.columns]
        self.dtypes: List[np.dtype] = []
        for c in schema.columns:
            if c.dtype not in _DTYPES:
                raise ValueError(f"catalogue column '{c.name}': unknown dtype {c.dtype}")
            self.dtypes.append(_DTYPES[c.dtype])
        self.parts: List[List[np.ndarray]] = [[] for _ in self.names]
        self.rows = 0

    def add(self, batch: common_pb2.CatalogBatch) -> None:
        if batch.first_row != self.rows:
            raise ValueError(f"catalogue batch starts at row {batch.first_row}, expected {self.rows}")
        if len(batch.columns) != len(self.names):
            raise ValueError(
                f"catalogue batch has {len(batch.columns)} columns, the schema {len(self.names)}")
        n = batch.n_rows
        for i, col in enumerate(batch.columns):
            values = self._column_values(i, col, n)
            self.parts[i].append(values)
        self.rows += n

    def _column_values(self, i: int, col: common_pb2.Column, n: int) -> np.ndarray:
        name, dtype = self.names[i], self.dtypes[i]
        case = col.WhichOneof("values")
        if case == "raw_le":
            raw = col.raw_le
            if len(raw) != n * dtype.itemsize:
                raise ValueError(f"catalogue column '{name}': {len(raw)} raw bytes for {n} rows of "
                                 f"{dtype.itemsize} bytes")
            # frombuffer views the message's bytes; copy once into a native, writable array.
            return np.frombuffer(raw, dtype=dtype).astype(dtype.newbyteorder("="), copy=True)
        if case is None:
            if n == 0:
                return np.empty(0, dtype=dtype)
            raise ValueError(f"catalogue column '{name}': no values in a batch of {n} rows")
        want = self.schema.columns[i].dtype
        if _TYPED_CASES[case] != want:
            raise ValueError(f"catalogue column '{name}': values sent as {case}, schema says "
                             f"{common_pb2.DataType.Name(want)}")
        values = getattr(col, case).values
        if len(values) != n:
            raise ValueError(f"catalogue column '{name}': {len(values)} values for {n} rows")
        return np.fromiter(values, dtype=dtype.newbyteorder("="), count=n)

    def table(self, check_rows: bool = True):
        """The astropy Table (astropy is imported here: importing anacal_client stays fast)."""
        from astropy.table import Table

        if check_rows and self.schema.total_rows and self.schema.total_rows != self.rows:
            raise ValueError(f"catalogue '{self.schema.name}': {self.rows} rows received, "
                             f"schema announced {self.schema.total_rows}")
        t = Table()
        for i, c in enumerate(self.schema.columns):
            parts = self.parts[i]
            data = np.concatenate(parts) if parts else np.empty(0, self.dtypes[i].newbyteorder("="))
            t.add_column(data, name=c.name)
            if c.unit:
                t[c.name].unit = _unit(c.unit)
            if c.description:
                t[c.name].description = c.description
        t.meta.update(header_meta(self.schema.header))
        return t


def _unit(text: str) -> Any:
    import astropy.units as u

    try:
        return u.Unit(text, format="fits")
    except ValueError:
        return u.Unit(text, parse_strict="silent")


def catalog_table(schema: common_pb2.CatalogSchema,
                  batches: Iterable[common_pb2.CatalogBatch],
                  summary: Optional[Dict[str, Any]] = None):
    """Build the Table of a schema and its batches (what Client.measure does with a stream)."""
    acc = CatalogAssembler(schema)
    for b in batches:
        acc.add(b)
    t = acc.table()
    if summary is not None:
        t.meta["summary"] = summary
    return t
