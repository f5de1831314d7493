#pragma once
// Shared body of the message decoder fuzz targets (rosmsg_*_fuzz.cc): the selector byte picks
// ROS 1 serialisation (0) or CDR (1), the rest is one serialised message of the target's type,
// decoded with the built-in definition and read into its typed message (formats/rosmsg).
// Seeds: a valid message of the type in both encodings, made by formats/rosmsg's encoder from a
// zero message with the fields the typed reader insists on set.
#include <functional>
#include <string>
#include <vector>

#include "formats/rosmsg/builtin.h"
#include "formats/rosmsg/decode.h"
#include "formats/rosmsg/messages.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

// A message of `spec` with every number 0, strings and sequences empty, fixed arrays of zeros.
inline rosmsg::Value ZeroMessage(const rosmsg::Schema& schema, const rosmsg::MessageSpec& spec) {
  rosmsg::Value v;
  v.kind = rosmsg::Value::Kind::kStruct;
  v.spec = &spec;
  for (const rosmsg::Field& f : spec.fields) {
    rosmsg::Value x;
    const bool bytes =
        f.primitive == rosmsg::Primitive::kUint8 || f.primitive == rosmsg::Primitive::kInt8;
    if (f.is_array) {
      const size_t n = f.array_length > 0 ? static_cast<size_t>(f.array_length) : 0;
      if (bytes) {
        x.kind = rosmsg::Value::Kind::kBytes;
        x.s.assign(n, '\0');
      } else if (f.primitive == rosmsg::Primitive::kMessage) {
        x.kind = rosmsg::Value::Kind::kList;
        for (size_t k = 0; k < n; ++k) x.items.push_back(ZeroMessage(schema, schema.Get(f.type)));
      } else {
        x.kind = rosmsg::Value::Kind::kNumbers;
        x.numbers.assign(n, 0.0);
      }
    } else if (f.primitive == rosmsg::Primitive::kMessage) {
      x = ZeroMessage(schema, schema.Get(f.type));
    } else if (f.primitive == rosmsg::Primitive::kString) {
      x.kind = rosmsg::Value::Kind::kString;
    } else if (f.primitive == rosmsg::Primitive::kTime ||
               f.primitive == rosmsg::Primitive::kDuration) {
      x.kind = rosmsg::Value::Kind::kTime;
    } else {
      x.kind = rosmsg::Value::Kind::kFloat;
    }
    v.items.push_back(x);
  }
  return v;
}

// The field at a dotted path ("pose.pose.orientation.w"); a list's first element is "[0]".
inline rosmsg::Value& At(rosmsg::Value& v, const std::string& path) {
  rosmsg::Value* cur = &v;
  size_t start = 0;
  while (start <= path.size()) {
    const size_t dot = path.find('.', start);
    const std::string name = path.substr(start, dot == std::string::npos ? dot : dot - start);
    if (name == "[0]") {
      cur = &cur->items.at(0);
    } else {
      size_t k = 0;
      while (cur->spec->fields.at(k).name != name) ++k;
      cur = &cur->items.at(k);
    }
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return *cur;
}

struct MessageTarget {
  const char* type;
  // Sets the fields the typed reader requires on a zero message of each dialect.
  std::function<void(rosmsg::Value&, rosmsg::Dialect)> make_valid;
  // Reads the decoded message as the importer does (throws strata::Error on bad content).
  std::function<void(const rosmsg::Value&)> read;
};
const MessageTarget& Target();  // defined by each target

inline const rosmsg::Schema& SchemaOf(rosmsg::Dialect d) {
  static const rosmsg::Schema ros1 = rosmsg::BuiltinSchema(Target().type, rosmsg::Dialect::kRos1);
  static const rosmsg::Schema ros2 = rosmsg::BuiltinSchema(Target().type, rosmsg::Dialect::kRos2);
  return d == rosmsg::Dialect::kRos1 ? ros1 : ros2;
}

inline std::vector<Seed> MessageSeeds() {
  std::vector<Seed> seeds;
  for (const rosmsg::Dialect d : {rosmsg::Dialect::kRos1, rosmsg::Dialect::kRos2}) {
    const rosmsg::Schema& schema = SchemaOf(d);
    rosmsg::Value v = ZeroMessage(schema, schema.Root());
    Target().make_valid(v, d);
    const bool ros1 = d == rosmsg::Dialect::kRos1;
    const std::string bytes =
        rosmsg::Encode(schema, v, ros1 ? rosmsg::Encoding::kRos1 : rosmsg::Encoding::kCdr);
    seeds.push_back({ros1 ? "seed-ros1" : "seed-cdr", WithSelector(ros1 ? 0 : 1, bytes)});
  }
  return seeds;
}

inline void FeedMessage(const uint8_t* data, size_t size) {
  const Selected in = Select(data, size, 2);
  const bool ros1 = in.selector == 0;
  const rosmsg::Schema& schema = SchemaOf(ros1 ? rosmsg::Dialect::kRos1 : rosmsg::Dialect::kRos2);
  Guard([&] {
    const rosmsg::Value v = rosmsg::Decode(
        schema, in.rest, ros1 ? rosmsg::Encoding::kRos1 : rosmsg::Encoding::kCdr, "fuzz");
    Target().read(v);
  });
}

}  // namespace strata::fuzz

#define STRATA_ROSMSG_FUZZ_TARGET()                                         \
  namespace strata::fuzz {                                                  \
  std::vector<Seed> Seeds() { return MessageSeeds(); }                      \
  }                                                                         \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    strata::fuzz::FeedMessage(data, size);                                  \
    return 0;                                                               \
  }
