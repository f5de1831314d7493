#pragma once
// Decoders of serialised ROS messages driven by a Schema (definition.h):
//  - ROS 1: little endian, no alignment, strings and sequences as u32 count + elements,
//    time/duration as two 32-bit integers;
//  - ROS 2 CDR (XCDR1, as rmw writes it): a 4-byte encapsulation header (00 00 big endian,
//    00 01 little endian), each primitive aligned to its size counted from byte 4, strings as u32
//    length including the NUL, sequences as u32 count + elements.
// The result is a Value tree in definition order. Every count is checked against the bytes left
// before anything is allocated; an error names `where`, the field path and the byte offset.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "formats/rosmsg/definition.h"

namespace strata::rosmsg {

enum class Encoding { kRos1, kCdr };

struct Value {
  enum class Kind { kBool, kInt, kUint, kFloat, kString, kTime, kStruct, kList, kBytes, kNumbers };
  Kind kind = Kind::kStruct;
  int64_t i = 0;                      // kInt; kTime: seconds
  uint64_t u = 0;                     // kUint, kBool; kTime: nanoseconds
  double f = 0.0;                     // kFloat
  std::string s;                      // kString; kBytes: an array of uint8/int8, raw
  std::vector<double> numbers;        // kNumbers: an array of any other numeric primitive
  std::vector<Value> items;           // kList: elements; kStruct: fields in definition order
  const MessageSpec* spec = nullptr;  // kStruct: its type, inside the Schema decoded with (which
                                      // must outlive the Value)

  // The field `name` of a struct; throws Error when absent.
  const Value& operator[](std::string_view name) const;
  // A numeric scalar as double (bool, int, uint, float); throws Error otherwise.
  double Number() const;
};

// Decodes one message of the schema's root type. `where` names the file, offset and topic.
Value Decode(const Schema& schema, std::string_view bytes, Encoding encoding,
             const std::string& where);

// Encodes a Value of the schema's root type (little-endian CDR or ROS 1): the fuzz seeds and
// round-trip tests. Fixtures of the tests come from independent writers, not from this.
std::string Encode(const Schema& schema, const Value& value, Encoding encoding);

}  // namespace strata::rosmsg
