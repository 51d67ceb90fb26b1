#pragma once
// Repeated proto fields to and from std::vector, for the proto <-> core conversions of the
// server (server/services/*_convert.cpp) and of the CLI's remote paths; part of anacal_proto.
#include <google/protobuf/repeated_field.h>

#include <iterator>
#include <vector>

namespace anacal::repeated {

// The field's values, in order.
template <class T>
std::vector<T> to_vector(const google::protobuf::RepeatedField<T>& field) {
  return std::vector<T>(field.begin(), field.end());
}

// Replaces the field's values with `values` (a std::vector, a std::span, ...), in order.
template <class T, class Range>
void assign(google::protobuf::RepeatedField<T>* field, const Range& values) {
  field->Assign(std::begin(values), std::end(values));
}

}  // namespace anacal::repeated
