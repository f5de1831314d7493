#include "formats/rosmsg/decode.h"

#include <bit>
#include <cstring>

#include "common/error.h"

namespace strata::rosmsg {
namespace {

constexpr int kMaxDepth = 32;  // nesting of the standard types is at most 5

class Reader {
 public:
  Reader(std::string_view bytes, Encoding encoding, const std::string& where)
      : bytes_(bytes), encoding_(encoding), where_(where) {
    if (encoding_ == Encoding::kCdr) {
      if (bytes_.size() < 4) Fail("", "a CDR message needs its 4-byte encapsulation header");
      const uint8_t kind = static_cast<uint8_t>(bytes_[1]);
      if (bytes_[0] != 0 || kind > 1) {
        Fail("", "encapsulation " + std::to_string(static_cast<uint8_t>(bytes_[0])) + " " +
                     std::to_string(kind) + " is not plain CDR (expected 00 00 or 00 01)");
      }
      big_endian_ = kind == 0;
      pos_ = 4;
    }
  }

  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    throw Error(where_ + ": byte " + std::to_string(pos_) +
                (path.empty() ? "" : " (" + path + ")") + ": " + what);
  }

  void Align(size_t n) {
    if (encoding_ != Encoding::kCdr || n <= 1) return;
    const size_t rel = pos_ - 4;
    const size_t pad = (n - rel % n) % n;
    // Trailing padding of the last field may be absent; a missing pad before data fails below.
    pos_ = std::min(bytes_.size(), pos_ + pad);
  }

  void Need(size_t n, const std::string& path) const {
    if (bytes_.size() - pos_ < n) {
      Fail(path, "needs " + std::to_string(n) + " bytes, " + std::to_string(bytes_.size() - pos_) +
                     " left");
    }
  }

  template <typename T>
  T Read(const std::string& path) {
    Align(sizeof(T));
    Need(sizeof(T), path);
    using U = std::conditional_t<
        sizeof(T) == 1, uint8_t,
        std::conditional_t<sizeof(T) == 2, uint16_t,
                           std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>>;
    U u = 0;
    for (size_t i = 0; i < sizeof(T); ++i) {
      const U byte = static_cast<uint8_t>(bytes_[pos_ + i]);
      u |= big_endian_ ? byte << (8 * (sizeof(T) - 1 - i)) : byte << (8 * i);
    }
    pos_ += sizeof(T);
    T v;
    std::memcpy(&v, &u, sizeof(T));
    return v;
  }

  // A count followed by at least `count * min_element` bytes.
  uint32_t Count(const std::string& path, size_t min_element) {
    const uint32_t n = Read<uint32_t>(path);
    const size_t left = bytes_.size() - pos_;
    if (static_cast<uint64_t>(n) * std::max<size_t>(min_element, 1) > left) {
      Fail(path, "count " + std::to_string(n) + " needs more than the " + std::to_string(left) +
                     " bytes left");
    }
    return n;
  }

  std::string String(const std::string& path) {
    const uint32_t n = Count(path, 1);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    if (encoding_ == Encoding::kCdr) {
      if (n == 0 || s.back() != '\0') Fail(path, "a CDR string must end with its NUL");
      s.pop_back();
    }
    return s;
  }

  std::string_view Take(size_t n) {
    std::string_view v = bytes_.substr(pos_, n);
    pos_ += n;
    return v;
  }

  size_t pos() const { return pos_; }
  size_t size() const { return bytes_.size(); }
  Encoding encoding() const { return encoding_; }
  bool big_endian() const { return big_endian_; }

 private:
  std::string_view bytes_;
  Encoding encoding_;
  const std::string& where_;
  size_t pos_ = 0;
  bool big_endian_ = false;
};

// Smallest wire size of one element of a field's type (for count checks before allocating).
size_t MinSize(const Schema& schema, const Field& f, int depth = 0) {
  if (f.primitive == Primitive::kString) return 4;
  if (f.primitive != Primitive::kMessage) return PrimitiveSize(f.primitive);
  if (depth > kMaxDepth) return 0;
  size_t n = 0;
  for (const Field& g : schema.Get(f.type).fields) {
    const size_t one = MinSize(schema, g, depth + 1);
    n += !g.is_array ? one : g.array_length >= 0 ? one * static_cast<size_t>(g.array_length) : 4;
  }
  return n;
}

Value Scalar(Reader& r, Primitive p, const std::string& path) {
  Value v;
  switch (p) {
    case Primitive::kBool:
      v.kind = Value::Kind::kBool;
      v.u = r.Read<uint8_t>(path);
      if (v.u > 1) r.Fail(path, "a bool must be 0 or 1");
      break;
    case Primitive::kInt8:
      v.kind = Value::Kind::kInt;
      v.i = r.Read<int8_t>(path);
      break;
    case Primitive::kUint8:
      v.kind = Value::Kind::kUint;
      v.u = r.Read<uint8_t>(path);
      break;
    case Primitive::kInt16:
      v.kind = Value::Kind::kInt;
      v.i = r.Read<int16_t>(path);
      break;
    case Primitive::kUint16:
      v.kind = Value::Kind::kUint;
      v.u = r.Read<uint16_t>(path);
      break;
    case Primitive::kInt32:
      v.kind = Value::Kind::kInt;
      v.i = r.Read<int32_t>(path);
      break;
    case Primitive::kUint32:
      v.kind = Value::Kind::kUint;
      v.u = r.Read<uint32_t>(path);
      break;
    case Primitive::kInt64:
      v.kind = Value::Kind::kInt;
      v.i = r.Read<int64_t>(path);
      break;
    case Primitive::kUint64:
      v.kind = Value::Kind::kUint;
      v.u = r.Read<uint64_t>(path);
      break;
    case Primitive::kFloat32:
      v.kind = Value::Kind::kFloat;
      v.f = r.Read<float>(path);
      break;
    case Primitive::kFloat64:
      v.kind = Value::Kind::kFloat;
      v.f = r.Read<double>(path);
      break;
    case Primitive::kString:
      v.kind = Value::Kind::kString;
      v.s = r.String(path);
      break;
    case Primitive::kTime:
      v.kind = Value::Kind::kTime;
      v.i = r.Read<uint32_t>(path);
      v.u = r.Read<uint32_t>(path);
      break;
    case Primitive::kDuration:
      v.kind = Value::Kind::kTime;
      v.i = r.Read<int32_t>(path);
      v.u = static_cast<uint64_t>(static_cast<int64_t>(r.Read<int32_t>(path)));
      break;
    case Primitive::kMessage:
      r.Fail(path, "internal: not a primitive");
  }
  return v;
}

Value DecodeStruct(const Schema& schema, const MessageSpec& spec, Reader& r,
                   const std::string& path, int depth);

Value DecodeOne(const Schema& schema, const Field& f, Reader& r, const std::string& path,
                int depth) {
  if (f.primitive == Primitive::kMessage) {
    return DecodeStruct(schema, schema.Get(f.type), r, path, depth + 1);
  }
  return Scalar(r, f.primitive, path);
}

Value DecodeField(const Schema& schema, const Field& f, Reader& r, const std::string& path,
                  int depth) {
  if (!f.is_array) return DecodeOne(schema, f, r, path, depth);
  const size_t min = MinSize(schema, f);
  uint64_t n = 0;
  if (f.array_length >= 0) {
    n = static_cast<uint64_t>(f.array_length);
    if (n * std::max<size_t>(min, 1) > r.size() - r.pos() && n > 0) {
      r.Fail(path, "fixed array of " + std::to_string(n) + " needs more than the bytes left");
    }
  } else {
    n = r.Count(path, min);
  }
  Value v;
  if (f.primitive == Primitive::kUint8 || f.primitive == Primitive::kInt8) {
    v.kind = Value::Kind::kBytes;
    r.Need(n, path);
    v.s = std::string(r.Take(n));
    return v;
  }
  if (f.primitive != Primitive::kMessage && f.primitive != Primitive::kString &&
      f.primitive != Primitive::kTime && f.primitive != Primitive::kDuration) {
    v.kind = Value::Kind::kNumbers;
    v.numbers.reserve(n);
    for (uint64_t k = 0; k < n; ++k) v.numbers.push_back(Scalar(r, f.primitive, path).Number());
    return v;
  }
  v.kind = Value::Kind::kList;
  v.items.reserve(n);
  for (uint64_t k = 0; k < n; ++k) {
    v.items.push_back(DecodeOne(schema, f, r, path + "[" + std::to_string(k) + "]", depth));
  }
  return v;
}

Value DecodeStruct(const Schema& schema, const MessageSpec& spec, Reader& r,
                   const std::string& path, int depth) {
  if (depth > kMaxDepth) r.Fail(path, "messages nested too deep");
  Value v;
  v.kind = Value::Kind::kStruct;
  v.spec = &spec;
  v.items.reserve(spec.fields.size());
  for (const Field& f : spec.fields) {
    v.items.push_back(
        DecodeField(schema, f, r, path.empty() ? f.name : path + "." + f.name, depth));
  }
  return v;
}

class Writer {
 public:
  explicit Writer(Encoding e) : encoding_(e) {
    if (e == Encoding::kCdr) out_ = std::string("\x00\x01\x00\x00", 4);
  }
  void Align(size_t n) {
    if (encoding_ != Encoding::kCdr || n <= 1) return;
    while ((out_.size() - 4) % n != 0) out_.push_back('\0');
  }
  template <typename T>
  void Put(T v) {
    Align(sizeof(T));
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out_.append(b, sizeof(T));  // little-endian host (x86-64, arm64)
  }
  void String(const std::string& s) {
    Put<uint32_t>(static_cast<uint32_t>(s.size() + (encoding_ == Encoding::kCdr ? 1 : 0)));
    out_ += s;
    if (encoding_ == Encoding::kCdr) out_.push_back('\0');
  }
  std::string& out() { return out_; }

 private:
  Encoding encoding_;
  std::string out_;
};

void EncodeScalar(Writer& w, Primitive p, const Value& v) {
  switch (p) {
    case Primitive::kBool:
    case Primitive::kUint8:
      w.Put<uint8_t>(static_cast<uint8_t>(v.Number()));
      break;
    case Primitive::kInt8:
      w.Put<int8_t>(static_cast<int8_t>(v.Number()));
      break;
    case Primitive::kInt16:
      w.Put<int16_t>(static_cast<int16_t>(v.Number()));
      break;
    case Primitive::kUint16:
      w.Put<uint16_t>(static_cast<uint16_t>(v.Number()));
      break;
    case Primitive::kInt32:
      w.Put<int32_t>(v.kind == Value::Kind::kInt ? static_cast<int32_t>(v.i)
                                                 : static_cast<int32_t>(v.Number()));
      break;
    case Primitive::kUint32:
      w.Put<uint32_t>(v.kind == Value::Kind::kUint ? static_cast<uint32_t>(v.u)
                                                   : static_cast<uint32_t>(v.Number()));
      break;
    case Primitive::kInt64:
      w.Put<int64_t>(v.i);
      break;
    case Primitive::kUint64:
      w.Put<uint64_t>(v.u);
      break;
    case Primitive::kFloat32:
      w.Put<float>(static_cast<float>(v.Number()));
      break;
    case Primitive::kFloat64:
      w.Put<double>(v.Number());
      break;
    case Primitive::kString:
      w.String(v.s);
      break;
    case Primitive::kTime:
    case Primitive::kDuration:
      w.Put<uint32_t>(static_cast<uint32_t>(v.i));
      w.Put<uint32_t>(static_cast<uint32_t>(v.u));
      break;
    case Primitive::kMessage:
      break;
  }
}

void EncodeStruct(const Schema& schema, const MessageSpec& spec, const Value& v, Writer& w) {
  for (size_t k = 0; k < spec.fields.size() && k < v.items.size(); ++k) {
    const Field& f = spec.fields[k];
    const Value& x = v.items[k];
    auto one = [&](const Value& e) {
      if (f.primitive == Primitive::kMessage) {
        EncodeStruct(schema, schema.Get(f.type), e, w);
      } else {
        EncodeScalar(w, f.primitive, e);
      }
    };
    if (!f.is_array) {
      one(x);
      continue;
    }
    if (x.kind == Value::Kind::kBytes) {
      if (f.array_length < 0) w.Put<uint32_t>(static_cast<uint32_t>(x.s.size()));
      w.out() += x.s;
    } else if (x.kind == Value::Kind::kNumbers) {
      if (f.array_length < 0) w.Put<uint32_t>(static_cast<uint32_t>(x.numbers.size()));
      for (double d : x.numbers) {
        Value e;
        e.kind = Value::Kind::kFloat;
        e.f = d;
        e.i = static_cast<int64_t>(d);
        e.u = static_cast<uint64_t>(d < 0 ? 0 : d);
        EncodeScalar(w, f.primitive, e);
      }
    } else {
      if (f.array_length < 0) w.Put<uint32_t>(static_cast<uint32_t>(x.items.size()));
      for (const Value& e : x.items) one(e);
    }
  }
}

}  // namespace

const Value& Value::operator[](std::string_view name) const {
  if (kind == Kind::kStruct && spec != nullptr) {
    for (size_t k = 0; k < spec->fields.size() && k < items.size(); ++k) {
      if (spec->fields[k].name == name) return items[k];
    }
  }
  throw Error("message has no field '" + std::string(name) + "'" +
              (spec != nullptr ? " (type " + spec->name + ")" : ""));
}

double Value::Number() const {
  switch (kind) {
    case Kind::kBool:
    case Kind::kUint:
      return static_cast<double>(u);
    case Kind::kInt:
      return static_cast<double>(i);
    case Kind::kFloat:
      return f;
    default:
      throw Error("field is not a number");
  }
}

Value Decode(const Schema& schema, std::string_view bytes, Encoding encoding,
             const std::string& where) {
  Reader r(bytes, encoding, where);
  Value v = DecodeStruct(schema, schema.Root(), r, "", 0);
  const size_t left = r.size() - r.pos();
  // CDR serialisers may pad the message to a multiple of 4; ROS 1 has no padding.
  if (left > 0 && (encoding == Encoding::kRos1 || left > 3)) {
    r.Fail("", std::to_string(left) + " bytes after the end of the " + schema.root +
                   " message (the definition does not describe these bytes)");
  }
  return v;
}

std::string Encode(const Schema& schema, const Value& value, Encoding encoding) {
  Writer w(encoding);
  EncodeStruct(schema, schema.Root(), value, w);
  return w.out();
}

}  // namespace strata::rosmsg
