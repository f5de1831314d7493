#pragma once
// Matching a destination said or typed by the user to a semantic marker.
//
// Both the query and every marker name and alias are normalised: lower case, punctuation to
// spaces, a leading command ("go to", "take me to", "navigate to", "drive to") and articles
// ("the", "a", "an") removed, each word made singular ("boxes" -> "box", "shelves" -> "shelf",
// "batteries" -> "battery", "books" -> "book"). Then, in order, the first tier that matches
// decides:
//   1. exact: the normalised query equals a normalised name or alias;
//   2. words: the query's words are all among the words of a term ("robot" -> "fox robot");
//   3. spelling: Damerau-Levenshtein (optimal string alignment) distance at most
//      max(1, length / 4) for queries of 4 or more characters (none for shorter ones), the
//      smallest distance winning.
// A tier whose best terms belong to two or more markers is ambiguous: Error listing them. No
// match at all: Error listing every known destination.
#include <string>
#include <vector>

namespace strata::route {

struct NamedPlace {
  std::string name;                  // marker name, e.g. "Fox robot"
  std::vector<std::string> aliases;  // other names from the markers or the object database
};

struct DestinationMatch {
  size_t index = 0;          // into the places given
  std::string matched_term;  // the name or alias that matched, as written in the markers
  std::string tier;          // "exact", "words" or "spelling"
  int edit_distance = 0;     // for "spelling"
};

// Normalised form of a name or a query (see above); words separated by one space.
std::string NormalizeName(const std::string& text);

// Damerau-Levenshtein distance (optimal string alignment: adjacent transpositions count one).
int EditDistance(const std::string& a, const std::string& b);

// The place `query` names. Throws Error for an empty, unknown or ambiguous query; the message
// lists the candidates.
DestinationMatch MatchDestination(const std::string& query, const std::vector<NamedPlace>& places);

}  // namespace strata::route
