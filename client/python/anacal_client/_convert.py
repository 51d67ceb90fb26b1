"""Messages -> plain Python dicts (ints stay ints, enums become names)."""
from __future__ import annotations

from typing import Any, Dict

from google.protobuf.descriptor import FieldDescriptor


def _value(field: FieldDescriptor, value: Any) -> Any:
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        return message_to_dict(value)
    if field.type == FieldDescriptor.TYPE_ENUM:
        enum_value = field.enum_type.values_by_number.get(value)
        return enum_value.name if enum_value is not None else value
    return value


def message_to_dict(msg: Any) -> Dict[str, Any]:
    """Every scalar field (defaults included, so summary['detections'] always exists), set
    sub-messages, repeated fields as lists, and set oneof members only."""
    out: Dict[str, Any] = {}
    for field in msg.DESCRIPTOR.fields:
        if field.label == FieldDescriptor.LABEL_REPEATED:
            out[field.name] = [_value(field, v) for v in getattr(msg, field.name)]
            continue
        has_presence = field.type == FieldDescriptor.TYPE_MESSAGE or field.containing_oneof is not None \
            or getattr(field, "has_presence", False)
        if has_presence and not msg.HasField(field.name):
            continue
        out[field.name] = _value(field, getattr(msg, field.name))
    return out
