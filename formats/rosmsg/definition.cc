#include "formats/rosmsg/definition.h"

#include <openssl/evp.h>

#include <array>
#include <cctype>
#include <functional>
#include <set>

#include "common/error.h"
#include "formats/rosmsg/builtin.h"

namespace strata::rosmsg {
namespace {

struct PrimitiveName {
  const char* name;
  Primitive primitive;
};

Primitive PrimitiveOf(std::string_view type, Dialect dialect) {
  static constexpr PrimitiveName kCommon[] = {
      {"bool", Primitive::kBool},       {"int8", Primitive::kInt8},
      {"uint8", Primitive::kUint8},     {"int16", Primitive::kInt16},
      {"uint16", Primitive::kUint16},   {"int32", Primitive::kInt32},
      {"uint32", Primitive::kUint32},   {"int64", Primitive::kInt64},
      {"uint64", Primitive::kUint64},   {"float32", Primitive::kFloat32},
      {"float64", Primitive::kFloat64}, {"string", Primitive::kString},
      {"char", Primitive::kUint8},
  };
  for (const PrimitiveName& p : kCommon) {
    if (type == p.name) return p.primitive;
  }
  // `byte` is a deprecated alias of int8 in ROS 1 and an octet in ROS 2.
  if (type == "byte") return dialect == Dialect::kRos1 ? Primitive::kInt8 : Primitive::kUint8;
  if (dialect == Dialect::kRos1 && type == "time") return Primitive::kTime;
  if (dialect == Dialect::kRos1 && type == "duration") return Primitive::kDuration;
  return Primitive::kMessage;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool IsSeparator(std::string_view line) {
  line = Trim(line);
  if (line.size() < 3) return false;
  for (char c : line) {
    if (c != '=') return false;
  }
  return true;
}

bool ValidName(std::string_view s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

bool ValidTypeName(std::string_view s) {
  if (s.empty()) return false;
  size_t start = 0;
  while (true) {
    const size_t slash = s.find('/', start);
    if (!ValidName(s.substr(start, slash == std::string_view::npos ? slash : slash - start))) {
      return false;
    }
    if (slash == std::string_view::npos) return true;
    start = slash + 1;
  }
}

std::string PackageOf(const std::string& full) {
  const size_t slash = full.find('/');
  return slash == std::string::npos ? "" : full.substr(0, slash);
}

// Resolves a type as written inside package `package` to its full name.
std::string Resolve(std::string_view written, const std::string& package, Dialect dialect) {
  if (dialect == Dialect::kRos1 && written == "Header") return "std_msgs/Header";
  if (written.find('/') == std::string_view::npos) return package + "/" + std::string(written);
  return NormaliseTypeName(written);
}

class Parser {
 public:
  Parser(Dialect dialect, const std::string& where) : dialect_(dialect), where_(where) {}

  MessageSpec ParseSection(const std::string& name, const std::vector<std::string_view>& lines,
                           int first_line) {
    MessageSpec spec;
    spec.name = name;
    const std::string package = PackageOf(name);
    for (size_t i = 0; i < lines.size(); ++i) {
      const int line_no = first_line + static_cast<int>(i);
      std::string_view line = lines[i];
      // The type token ends at the first blank; a constant's value runs to the end of the line
      // (a string constant keeps its '#').
      std::string_view rest = Trim(line);
      if (rest.empty() || rest[0] == '#') continue;
      size_t blank = 0;
      while (blank < rest.size() && !std::isspace(static_cast<unsigned char>(rest[blank]))) ++blank;
      std::string_view type = rest.substr(0, blank);
      rest = Trim(rest.substr(blank));
      if (rest.empty()) Fail(name, line_no, "a field needs a type and a name");
      // Name: up to '=', blank or '#'.
      size_t name_end = 0;
      while (name_end < rest.size() && rest[name_end] != '=' && rest[name_end] != '#' &&
             !std::isspace(static_cast<unsigned char>(rest[name_end]))) {
        ++name_end;
      }
      const std::string field_name(rest.substr(0, name_end));
      rest = rest.substr(name_end);
      const std::string_view after_name = Trim(rest);
      if (!ValidName(field_name)) Fail(name, line_no, "'" + field_name + "' is not a field name");
      if (!after_name.empty() && after_name[0] == '=') {
        Constant c;
        c.type = std::string(type);
        c.name = field_name;
        std::string_view value = after_name.substr(1);
        const bool is_string = type == "string" || type.rfind("string<=", 0) == 0;
        if (!is_string) {
          const size_t hash = value.find('#');
          if (hash != std::string_view::npos) value = value.substr(0, hash);
        }
        c.value = std::string(Trim(value));
        if (PrimitiveOf(c.type.substr(0, c.type.find('<')), dialect_) == Primitive::kMessage) {
          Fail(name, line_no, "constant '" + c.name + "' must have a primitive type");
        }
        spec.constants.push_back(c);
        continue;
      }
      // ROS 2 fields may have a default value after the name (ignored: not on the wire).
      if (dialect_ == Dialect::kRos1 && !after_name.empty() && after_name[0] != '#') {
        Fail(name, line_no, "unexpected '" + std::string(after_name) + "' after the field name");
      }
      spec.fields.push_back(ParseField(type, field_name, package, name, line_no));
    }
    return spec;
  }

  [[noreturn]] void Fail(const std::string& type, int line, const std::string& what) const {
    throw Error(where_ + ": definition of " + type + ", line " + std::to_string(line) + ": " +
                what);
  }

 private:
  Field ParseField(std::string_view type, const std::string& field_name, const std::string& package,
                   const std::string& section, int line_no) {
    Field f;
    f.name = field_name;
    const size_t bracket = type.find('[');
    std::string_view base = type.substr(0, bracket);
    if (bracket != std::string_view::npos) {
      if (type.back() != ']') Fail(section, line_no, "'" + std::string(type) + "' lacks its ']'");
      std::string_view inside = type.substr(bracket + 1, type.size() - bracket - 2);
      f.is_array = true;
      if (inside.rfind("<=", 0) == 0) {
        if (dialect_ == Dialect::kRos1) Fail(section, line_no, "bounded arrays are ROS 2 only");
        inside.remove_prefix(2);
        if (inside.empty()) Fail(section, line_no, "a bounded array needs its bound");
        for (char c : inside) {
          if (!std::isdigit(static_cast<unsigned char>(c))) {
            Fail(section, line_no, "bad array bound '" + std::string(inside) + "'");
          }
        }
      } else if (!inside.empty()) {
        if (inside.size() > 9) Fail(section, line_no, "array length too large");
        int64_t n = 0;
        for (char c : inside) {
          if (!std::isdigit(static_cast<unsigned char>(c))) {
            Fail(section, line_no, "bad array length '" + std::string(inside) + "'");
          }
          n = n * 10 + (c - '0');
        }
        f.array_length = n;
      }
    }
    // ROS 2 bounded strings: string<=N (the bound is not on the wire).
    if (dialect_ == Dialect::kRos2 && base.rfind("string<=", 0) == 0) base = "string";
    if (dialect_ == Dialect::kRos2 && base.rfind("wstring", 0) == 0) {
      Fail(section, line_no, "wstring fields are not supported");
    }
    f.primitive = PrimitiveOf(base, dialect_);
    if (f.primitive == Primitive::kMessage) {
      if (!ValidTypeName(base)) Fail(section, line_no, "'" + std::string(base) + "' is not a type");
      f.type = Resolve(base, package, dialect_);
    } else {
      f.type = std::string(base);
    }
    return f;
  }

  Dialect dialect_;
  const std::string& where_;
};

std::string Md5Hex(std::string_view text) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  if (EVP_Digest(text.data(), text.size(), digest.data(), &length, EVP_md5(), nullptr) != 1) {
    throw Error("MD5 digest failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

}  // namespace

const MessageSpec& Schema::Get(const std::string& name) const {
  const auto it = specs.find(name);
  if (it == specs.end()) throw Error("message type " + name + " is not defined");
  return it->second;
}

std::string NormaliseTypeName(std::string_view name) {
  const size_t first = name.find('/');
  if (first != std::string_view::npos) {
    const size_t second = name.find('/', first + 1);
    if (second != std::string_view::npos && name.substr(first + 1, second - first - 1) == "msg") {
      return std::string(name.substr(0, first)) + std::string(name.substr(second));
    }
  }
  return std::string(name);
}

int PrimitiveSize(Primitive p) {
  switch (p) {
    case Primitive::kBool:
    case Primitive::kInt8:
    case Primitive::kUint8:
      return 1;
    case Primitive::kInt16:
    case Primitive::kUint16:
      return 2;
    case Primitive::kInt32:
    case Primitive::kUint32:
    case Primitive::kFloat32:
      return 4;
    case Primitive::kInt64:
    case Primitive::kUint64:
    case Primitive::kFloat64:
    case Primitive::kTime:
    case Primitive::kDuration:
      return 8;
    case Primitive::kString:
    case Primitive::kMessage:
      return 0;
  }
  return 0;
}

Schema ParseDefinition(std::string_view type_name, std::string_view text, Dialect dialect,
                       const std::string& where) {
  Schema schema;
  schema.dialect = dialect;
  schema.root = NormaliseTypeName(type_name);
  if (!ValidTypeName(schema.root) || schema.root.find('/') == std::string::npos) {
    throw Error(where + ": '" + std::string(type_name) + "' is not a message type name");
  }
  Parser parser(dialect, where);
  // Split into sections: the root, then "MSG: pkg/Type" after each separator line.
  std::string section = schema.root;
  std::vector<std::string_view> lines;
  int first_line = 1;
  int line_no = 0;
  bool expect_msg_line = false;
  auto flush = [&] {
    if (schema.specs.count(section) != 0) {
      parser.Fail(section, first_line, "type defined twice in one definition");
    }
    schema.specs[section] = parser.ParseSection(section, lines, first_line);
    lines.clear();
  };
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++line_no;
    pos = end + 1;
    if (IsSeparator(line)) {
      flush();
      expect_msg_line = true;
      continue;
    }
    if (expect_msg_line) {
      const std::string_view t = Trim(line);
      if (t.empty()) continue;
      if (t.rfind("MSG:", 0) != 0) parser.Fail(section, line_no, "expected 'MSG: pkg/Type'");
      const std::string_view name = Trim(t.substr(4));
      if (!ValidTypeName(name) || name.find('/') == std::string_view::npos) {
        parser.Fail(section, line_no, "'" + std::string(name) + "' is not a message type name");
      }
      section = NormaliseTypeName(name);
      first_line = line_no + 1;
      expect_msg_line = false;
      continue;
    }
    lines.push_back(line);
  }
  if (expect_msg_line) parser.Fail(section, line_no, "separator without a 'MSG:' line");
  flush();

  // Every type used must be defined (built-ins fill the gaps) and the types may not nest
  // themselves.
  std::set<std::string> visiting;
  std::set<std::string> done;
  std::function<void(const std::string&)> visit = [&](const std::string& name) {
    if (done.count(name) != 0) return;
    if (!visiting.insert(name).second) {
      throw Error(where + ": definition of " + name + " contains itself");
    }
    if (schema.specs.count(name) == 0) {
      const char* builtin = BuiltinText(name, dialect);
      if (builtin == nullptr) {
        throw Error(where + ": the definition uses " + name + " but does not define it");
      }
      schema.specs[name] = parser.ParseSection(
          name,
          [&] {
            std::vector<std::string_view> l;
            std::string_view t(builtin);
            size_t p = 0;
            while (p < t.size()) {
              size_t e = t.find('\n', p);
              if (e == std::string_view::npos) e = t.size();
              l.push_back(t.substr(p, e - p));
              p = e + 1;
            }
            return l;
          }(),
          1);
    }
    const std::vector<Field> fields = schema.specs.at(name).fields;
    for (const Field& f : fields) {
      if (f.primitive == Primitive::kMessage) visit(f.type);
    }
    visiting.erase(name);
    done.insert(name);
  };
  visit(schema.root);
  // Sections nothing uses are dropped (a definition may list extra types).
  for (auto it = schema.specs.begin(); it != schema.specs.end();) {
    it = done.count(it->first) ? std::next(it) : schema.specs.erase(it);
  }
  return schema;
}

std::string Ros1Md5(const Schema& schema) {
  std::map<std::string, std::string> memo;
  std::function<std::string(const std::string&)> md5 = [&](const std::string& name) {
    const auto it = memo.find(name);
    if (it != memo.end()) return it->second;
    const MessageSpec& spec = schema.Get(name);
    std::string text;
    for (const Constant& c : spec.constants) text += c.type + " " + c.name + "=" + c.value + "\n";
    for (const Field& f : spec.fields) {
      if (f.primitive == Primitive::kMessage) {
        text += md5(f.type) + " " + f.name + "\n";
      } else {
        std::string type = f.type;
        if (f.is_array) {
          type += "[" + (f.array_length >= 0 ? std::to_string(f.array_length) : "") + "]";
        }
        text += type + " " + f.name + "\n";
      }
    }
    while (!text.empty() && text.back() == '\n') text.pop_back();
    return memo[name] = Md5Hex(text);
  };
  return md5(schema.root);
}

std::string Layout(const Schema& schema) {
  std::string out;
  std::function<void(const std::string&, const std::string&)> walk = [&](const std::string& name,
                                                                         const std::string& path) {
    for (const Field& f : schema.Get(name).fields) {
      std::string shape;
      if (f.is_array)
        shape = f.array_length >= 0 ? "[" + std::to_string(f.array_length) + "]" : "[]";
      const std::string field_path = path + f.name + shape;
      if (f.primitive == Primitive::kMessage) {
        out += field_path + " " + f.type + "\n";
        walk(f.type, field_path + ".");
      } else {
        // Types by their wire meaning (`byte` and `char` are octets in ROS 2).
        static constexpr const char* kNames[] = {
            "message", "bool",   "int8",    "uint8",   "int16",  "uint16", "int32",   "uint32",
            "int64",   "uint64", "float32", "float64", "string", "time",   "duration"};
        out += field_path + " " + kNames[static_cast<int>(f.primitive)] + "\n";
      }
    }
  };
  walk(schema.root, "");
  return out;
}

}  // namespace strata::rosmsg
