#pragma once
// A stage's options described once: each field with its flag, its help text and its key in the
// manifest's "options" object. The CLI11 flags and the manifest entry are both derived from the
// one table, so they cannot drift apart or miss a field.
//
//   const cli::OptionTable<Options>& Table() {
//     static const cli::OptionTable<Options> table = {
//         {"resolution_m", "--resolution", &Options::resolution_m, "Cell size, m"},
//         {"floor", "--floor", &Options::floor, "Floor detection", cli::kOnOff},
//         {"", "--threads", &Options::threads, "Worker threads", cli::kNotInManifest}};
//     return table;
//   }
#include <cstdint>
#include <initializer_list>
#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/manifest.h"

namespace strata::cli {

enum OptionKind {
  kValue = 0,          // --flag VALUE, and in the manifest
  kOnOff = 1,          // a bool as --flag / --no-flag, and in the manifest
  kNotInManifest = 2,  // --flag VALUE only (threads, progress: no effect on the outputs)
};

template <typename Options>
class OptionTable {
 public:
  using Field = std::variant<int Options::*, int64_t Options::*, uint64_t Options::*,
                             double Options::*, bool Options::*, std::string Options::*>;
  struct Entry {
    std::string key;   // manifest key (empty with kNotInManifest)
    std::string flag;  // "--name"
    Field field;
    std::string help;
    OptionKind kind = kValue;
  };

  OptionTable(std::initializer_list<Entry> entries) : entries_(entries) {}

  // Registers every flag on `app`, bound to the fields of `*options` (defaults shown in --help).
  void AddFlags(CLI::App& app, Options* options) const {
    for (const Entry& e : entries_) {
      std::visit(
          [&](auto member) {
            auto& value = options->*member;
            using T = std::decay_t<decltype(value)>;
            if constexpr (std::is_same_v<T, bool>) {
              if (e.kind == kOnOff) {
                app.add_flag(e.flag + ",!--no-" + e.flag.substr(2), value, e.help)
                    ->capture_default_str();
                return;
              }
            }
            app.add_option(e.flag, value, e.help)->capture_default_str();
          },
          e.field);
    }
  }

  // The manifest's "options" object: every field in the table's order, by its key.
  Json ToJson(const Options& options) const {
    Json out = Json::object();
    for (const Entry& e : entries_) {
      if (e.kind == kNotInManifest) continue;
      std::visit([&](auto member) { out[e.key] = options.*member; }, e.field);
    }
    return out;
  }

  const std::vector<Entry>& entries() const { return entries_; }

 private:
  std::vector<Entry> entries_;
};

}  // namespace strata::cli
