#pragma once
// ROS message definitions (spec: formats/rosmsg/README.md): the text a ROS 1 connection record,
// an MCAP `ros1msg`/`ros2msg` schema or a rosbag2 `message_definitions` row carries: the root
// message's fields, then each type it uses after a line of `=` and `MSG: pkg/Type`.
//
// A Schema is the parsed definition: one MessageSpec per type, fields in wire order. It drives
// the decoders (decode.h) and is compared with the built-in definition of a standard type
// (builtin.h) so that a file whose definition disagrees is refused, not decoded wrongly.
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace strata::rosmsg {

// The definition language: ROS 1 `.msg` (`Header` is std_msgs/Header, `time`/`duration`
// primitives, `byte` is int8) or ROS 2 `.msg` (bounded strings and sequences, default values,
// `byte` is an octet, time is builtin_interfaces/Time).
enum class Dialect { kRos1, kRos2 };

enum class Primitive {
  kMessage,  // not a primitive: a nested message (Field::type names it)
  kBool,
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kInt64,
  kUint64,
  kFloat32,
  kFloat64,
  kString,
  kTime,      // ROS 1: uint32 sec, uint32 nsec
  kDuration,  // ROS 1: int32 sec, int32 nsec
};

struct Field {
  std::string name;
  Primitive primitive = Primitive::kMessage;
  std::string type;           // as written without array suffix ("float32", "byte") or, for
                              // a message, its full name "pkg/Type"
  bool is_array = false;      // T[] or T[N] (ROS 2 also T[<=N])
  int64_t array_length = -1;  // N of a fixed-length array; -1 for a sequence (count on the wire)
};

struct Constant {
  std::string type, name, value;  // value as written (strings unstripped after '=')
};

struct MessageSpec {
  std::string name;  // "pkg/Type"
  std::vector<Field> fields;
  std::vector<Constant> constants;
};

struct Schema {
  Dialect dialect = Dialect::kRos1;
  std::string root;                                       // full name of the root type
  std::map<std::string, MessageSpec> specs;               // every type the root uses, and the root
  const MessageSpec& Get(const std::string& name) const;  // throws Error when absent
  const MessageSpec& Root() const { return Get(root); }
};

// "pkg/msg/Type" -> "pkg/Type"; "pkg/Type" unchanged.
std::string NormaliseTypeName(std::string_view name);

// Parses `text` as the definition of `type_name`. Types the text uses but does not define are
// taken from the built-in definitions (builtin.h) when there are any, else an Error. Errors
// name `where` (the file and topic), the section's type and the line.
Schema ParseDefinition(std::string_view type_name, std::string_view text, Dialect dialect,
                       const std::string& where);

// The ROS 1 md5sum of the root type, computed as ROS does (genmsg): constants, then fields, a
// nested type replaced by its own md5sum, trailing newline removed.
std::string Ros1Md5(const Schema& schema);

// The wire layout of the root type, flattened: one line per primitive field with its path, type
// and array shape. Two definitions with the same layout decode the same bytes the same way.
std::string Layout(const Schema& schema);

// Size in bytes of a primitive on the wire (string: 0, variable).
int PrimitiveSize(Primitive p);

}  // namespace strata::rosmsg
