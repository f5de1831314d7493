#pragma once
// A stage's options described once: each field with its flag, its help text and its key in the
// manifest's "options" object. The CLI11 flags and the manifest entry are both derived from the
// one table, so they cannot drift apart or miss a field.
//
//   const cli::OptionTable<Options>& Table() {
//     using T = cli::OptionTable<Options>;
//     static const T table = {
//         {"resolution_m", "--resolution", &Options::resolution_m, "Cell size, m"},
//         {"floor", "--floor", &Options::floor, "Floor detection", cli::kOnOff},
//         {"radius_m", "--radius", T::Member(&Options::costmap, &CostmapOptions::radius_m),
//          "Footprint radius, m", cli::kValue, CLI::Range(0.0, 5.0)},
//         {"", "--threads", &Options::threads, "Worker threads", cli::kNotInManifest},
//         {"scales", "--scales", &Options::scales, "Pyramid factors"},  // std::vector<double>
//         {"up", "--up", T::Values(&Options::up), "Up direction"},  // e.g. an Eigen::Vector3d
//         {"method", "--method", T::Names(&Options::method, {{"ransac", kRansac}, ...}),
//          "Estimator"}};
//     return table;
//   }
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/manifest.h"

namespace strata::cli {

// How an entry is offered and recorded; kOnOff and one of the manifest kinds may be combined.
enum OptionKind {
  kValue = 0,            // --flag VALUE, and in the manifest
  kOnOff = 1,            // a bool as --flag / --no-flag
  kNotInManifest = 2,    // not in the manifest (threads, progress, files: no option of the outputs)
  kGivenInManifest = 4,  // a path or text; the manifest says whether it was given (true/false),
                         // not its value (a file given is one of the inputs)
  kFlag = 8,             // a bool as a plain --flag, true when given (no --no- form)
  kAutoWhenNaN = 16,     // a double left NaN (its default) is found by the stage: "auto" in
                         // --help and in the manifest
};

template <typename Options>
class OptionTable {
 public:
  // A field of Options: a member (&Options::x) or a member of one (Member(&Options::a, &A::x)).
  template <typename T>
  using Ref = std::function<T&(Options&)>;
  // A field of an enum type, offered and recorded by the names of its values.
  struct Choice {
    std::function<std::string(const Options&)> get;
    std::function<void(Options&, const std::string&)> set;
    std::vector<std::string> names;
  };
  // A fixed number of doubles held one after the other (an Eigen vector, a std::array).
  struct Doubles {
    std::function<double*(Options&)> data;
    size_t size = 0;
  };
  using Field = std::variant<Ref<int>, Ref<int64_t>, Ref<uint64_t>, Ref<uint8_t>, Ref<double>,
                             Ref<bool>, Ref<std::string>, Ref<std::filesystem::path>,
                             Ref<std::vector<double>>, Choice, Doubles>;
  struct Entry {
    std::string key;   // manifest key (empty when not in the manifest)
    std::string flag;  // "--name"
    Field field;
    std::string help;
    int kind = kValue;  // OptionKind values, or'ed
    std::optional<CLI::Validator> check =
        std::nullopt;  // CLI11's check of the value (a range, a file, ...)
  };

  template <typename Outer, typename T>
  static Ref<T> Member(Outer Options::*outer, T Outer::*inner) {
    return [outer, inner](Options& o) -> T& { return (o.*outer).*inner; };
  }
  template <typename Outer, typename Middle, typename T>
  static Ref<T> Member(Outer Options::*outer, Middle Outer::*middle, T Middle::*inner) {
    return [outer, middle, inner](Options& o) -> T& { return ((o.*outer).*middle).*inner; };
  }

  // A list of doubles whose length is fixed by its type; given as that many values (separate or
  // comma-separated), recorded as an array.
  template <typename V>
  static Doubles Values(V Options::*member) {
    return {[member](Options& o) { return (o.*member).data(); }, static_cast<size_t>(V().size())};
  }

  // An enum field by the names of its values (each value named once).
  template <typename E>
  static Choice Names(Ref<E> ref, std::vector<std::pair<std::string, E>> names) {
    Choice c;
    c.get = [ref, names](const Options& o) {
      const E value = ref(const_cast<Options&>(o));  // only read
      for (const auto& [name, v] : names) {
        if (v == value) return name;
      }
      return std::string("?");
    };
    c.set = [ref, names](Options& o, const std::string& text) {
      for (const auto& [name, v] : names) {
        if (name == text) ref(o) = v;
      }
    };
    for (const auto& [name, v] : names) c.names.push_back(name);
    return c;
  }
  template <typename E>
  static Choice Names(E Options::*member, std::vector<std::pair<std::string, E>> names) {
    return Names(Ref<E>(member), std::move(names));
  }

  OptionTable(std::initializer_list<Entry> entries) : entries_(entries) {}

  // Registers every flag on `app`, bound to the fields of `*options` (defaults shown in --help).
  void AddFlags(CLI::App& app, Options* options) const {
    for (const Entry& e : entries_) {
      std::visit(
          [&](const auto& ref) {
            CLI::Option* option = nullptr;
            if constexpr (std::is_same_v<std::decay_t<decltype(ref)>, Choice>) {
              option =
                  app.add_option_function<std::string>(
                         e.flag, [&ref, options](const std::string& v) { ref.set(*options, v); },
                         e.help)
                      ->default_str(ref.get(*options))
                      ->check(CLI::IsMember(ref.names));
            } else if constexpr (std::is_same_v<std::decay_t<decltype(ref)>, Doubles>) {
              const double* values = ref.data(*options);
              option =
                  app.add_option_function<std::vector<double>>(
                         e.flag,
                         [&ref, options](const std::vector<double>& v) {
                           std::copy(v.begin(), v.end(), ref.data(*options));
                         },
                         e.help)
                      ->expected(static_cast<int>(ref.size))
                      ->delimiter(',')
                      ->default_str(Json(std::vector<double>(values, values + ref.size)).dump());
            } else {
              auto& value = ref(*options);
              using T = std::decay_t<decltype(value)>;
              if constexpr (std::is_same_v<T, bool>) {
                if (e.kind & kOnOff) {
                  option = app.add_flag(e.flag + ",!--no-" + e.flag.substr(2), value, e.help)
                               ->capture_default_str();
                } else if (e.kind & kFlag) {
                  option = app.add_flag(e.flag, value, e.help);
                }
              }
              if constexpr (std::is_same_v<T, uint8_t>) {
                // CLI11 reads a uint8_t as a character and prints its default as one: an int.
                option = app.add_option_function<int>(
                                e.flag, [&value](const int& v) { value = static_cast<uint8_t>(v); },
                                e.help)
                             ->default_str(std::to_string(value))
                             ->check(CLI::Range(0, 255));
              }
              if constexpr (std::is_same_v<T, std::vector<double>>) {
                option =
                    app.add_option(e.flag, value, e.help)->delimiter(',')->capture_default_str();
              }
              if constexpr (std::is_same_v<T, double>) {
                if (e.kind & kAutoWhenNaN)
                  option = app.add_option(e.flag, value, e.help)->default_str("auto");
              }
              if (option == nullptr)
                option = app.add_option(e.flag, value, e.help)->capture_default_str();
            }
            if (e.check) option->check(*e.check);
          },
          e.field);
    }
  }

  // The manifest's "options" object: every field in the table's order, by its key.
  Json ToJson(const Options& options) const {
    Json out = Json::object();
    // The references only read here.
    Options& fields = const_cast<Options&>(options);
    for (const Entry& e : entries_) {
      if (e.kind & kNotInManifest) continue;
      std::visit(
          [&](const auto& ref) {
            if constexpr (std::is_same_v<std::decay_t<decltype(ref)>, Choice>) {
              out[e.key] = ref.get(options);
            } else if constexpr (std::is_same_v<std::decay_t<decltype(ref)>, Doubles>) {
              const double* values = ref.data(fields);
              out[e.key] = std::vector<double>(values, values + ref.size);
            } else {
              const auto& value = ref(fields);
              using T = std::decay_t<decltype(value)>;
              if constexpr (std::is_same_v<T, std::string> ||
                            std::is_same_v<T, std::filesystem::path>) {
                if (e.kind & kGivenInManifest) {
                  out[e.key] = !value.empty();
                  return;
                }
              }
              if constexpr (std::is_same_v<T, double>) {
                if ((e.kind & kAutoWhenNaN) && std::isnan(value)) {
                  out[e.key] = "auto";
                  return;
                }
              }
              if constexpr (std::is_same_v<T, std::filesystem::path>) {
                out[e.key] = value.string();
              } else {
                out[e.key] = value;
              }
            }
          },
          e.field);
    }
    return out;
  }

  const std::vector<Entry>& entries() const { return entries_; }

 private:
  std::vector<Entry> entries_;
};

}  // namespace strata::cli
