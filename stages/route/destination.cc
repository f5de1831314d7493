#include "stages/route/destination.h"

#include <algorithm>
#include <cctype>
#include <limits>
#include <set>
#include <sstream>

#include "common/error.h"

namespace strata::route {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string Singular(std::string w) {
  if (w.size() > 4 && EndsWith(w, "ies")) return w.substr(0, w.size() - 3) + "y";
  if (w.size() > 4 && EndsWith(w, "ves")) return w.substr(0, w.size() - 3) + "f";
  for (const char* s : {"sses", "ches", "shes", "xes", "zes"}) {
    if (w.size() > 4 && EndsWith(w, s)) return w.substr(0, w.size() - 2);
  }
  if (w.size() > 3 && EndsWith(w, "s") && !EndsWith(w, "ss") && !EndsWith(w, "us") &&
      !EndsWith(w, "is")) {
    return w.substr(0, w.size() - 1);
  }
  return w;
}

std::vector<std::string> Words(const std::string& text) {
  std::string cleaned;
  for (unsigned char c : text) {
    cleaned.push_back(std::isalnum(c) ? static_cast<char>(std::tolower(c)) : ' ');
  }
  std::vector<std::string> words;
  std::istringstream in(cleaned);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::vector<std::string> Split(const std::string& normalized) {
  std::vector<std::string> words;
  std::istringstream in(normalized);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

struct Term {
  size_t place;
  std::string written;     // as in the markers
  std::string normalized;  // NormalizeName(written)
};

}  // namespace

std::string NormalizeName(const std::string& text) {
  std::vector<std::string> words = Words(text);
  // A leading command, longest first.
  static const std::vector<std::vector<std::string>> kCommands = {{"please", "take", "me", "to"},
                                                                  {"take", "me", "to"},
                                                                  {"bring", "me", "to"},
                                                                  {"navigate", "to"},
                                                                  {"go", "to"},
                                                                  {"drive", "to"},
                                                                  {"move", "to"}};
  for (const auto& command : kCommands) {
    if (words.size() > command.size() &&
        std::equal(command.begin(), command.end(), words.begin())) {
      words.erase(words.begin(), words.begin() + static_cast<long>(command.size()));
      break;
    }
  }
  std::string out;
  for (const std::string& w : words) {
    if (w == "the" || w == "a" || w == "an") continue;
    if (!out.empty()) out.push_back(' ');
    out += Singular(w);
  }
  return out;
}

int EditDistance(const std::string& a, const std::string& b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

DestinationMatch MatchDestination(const std::string& query, const std::vector<NamedPlace>& places) {
  std::vector<Term> terms;
  for (size_t i = 0; i < places.size(); ++i) {
    terms.push_back({i, places[i].name, NormalizeName(places[i].name)});
    for (const std::string& alias : places[i].aliases) {
      terms.push_back({i, alias, NormalizeName(alias)});
    }
  }
  auto known = [&] {
    std::string list;
    for (size_t i = 0; i < places.size(); ++i) {
      list += (i ? ", " : "") + Quoted(places[i].name);
      if (!places[i].aliases.empty()) {
        list += " (";
        for (size_t k = 0; k < places[i].aliases.size(); ++k) {
          list += (k ? ", " : "") + places[i].aliases[k];
        }
        list += ")";
      }
    }
    return list.empty() ? std::string("none (the map has no markers)") : list;
  };
  const std::string q = NormalizeName(query);
  if (q.empty()) {
    throw Error("destination " + Quoted(query) + " names nothing; known destinations: " + known());
  }
  // Decides a tier from the terms that matched it (best first), or returns false.
  DestinationMatch match;
  auto decide = [&](const std::vector<const Term*>& hits, const char* tier, int distance) {
    if (hits.empty()) return false;
    std::set<size_t> distinct;
    for (const Term* t : hits) distinct.insert(t->place);
    if (distinct.size() > 1) {
      std::string list;
      for (size_t p : distinct) list += (list.empty() ? "" : ", ") + Quoted(places[p].name);
      throw Error("destination " + Quoted(query) + " is ambiguous (" + tier +
                  " match): it could be " + list + "; say the full name");
    }
    match = {hits.front()->place, hits.front()->written, tier, distance};
    return true;
  };
  std::vector<const Term*> hits;
  for (const Term& t : terms) {
    if (t.normalized == q) hits.push_back(&t);
  }
  if (decide(hits, "exact", 0)) return match;
  hits.clear();
  const std::vector<std::string> qw = Split(q);
  for (const Term& t : terms) {
    const std::vector<std::string> tw = Split(t.normalized);
    if (std::all_of(qw.begin(), qw.end(), [&](const std::string& w) {
          return std::find(tw.begin(), tw.end(), w) != tw.end();
        })) {
      hits.push_back(&t);
    }
  }
  if (decide(hits, "words", 0)) return match;
  hits.clear();
  const int limit = q.size() < 4 ? 0 : std::max<int>(1, static_cast<int>(q.size()) / 4);
  int best = std::numeric_limits<int>::max();
  for (const Term& t : terms) {
    const int d = EditDistance(q, t.normalized);
    if (d > limit) continue;
    if (d < best) {
      best = d;
      hits.clear();
    }
    if (d == best) hits.push_back(&t);
  }
  if (decide(hits, "spelling", best)) return match;
  throw Error("unknown destination " + Quoted(query) + " (read as " + Quoted(q) +
              "); known destinations: " + known());
}

}  // namespace strata::route
