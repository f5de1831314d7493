#include "stages/route/destination.h"

#include <gtest/gtest.h>

#include "tests/support/testing.h"

namespace strata::route {
namespace {

const std::vector<NamedPlace> kPlaces = {
    {"Fox robot", {"robot fox"}}, {"Coffee table", {}}, {"Kitchen table", {"dining table"}},
    {"Bookshelves", {"library"}}, {"Batteries", {}},    {"Cabinet", {"cupboard"}},
    {"TV", {"television"}},
};

std::string ErrorOf(const std::string& query) {
  return testing::ErrorMessage([&] { MatchDestination(query, kPlaces); });
}

TEST(NormalizeName, CaseArticlesPluralsCommands) {
  EXPECT_EQ(NormalizeName("  The  Coffee-Table! "), "coffee table");
  EXPECT_EQ(NormalizeName("go to the Bookshelves"), "bookshelf");
  EXPECT_EQ(NormalizeName("Take me to a box"), "box");
  EXPECT_EQ(NormalizeName("boxes"), "box");
  EXPECT_EQ(NormalizeName("batteries"), "battery");
  EXPECT_EQ(NormalizeName("glasses"), "glass");
  EXPECT_EQ(NormalizeName("bus"), "bus");
  EXPECT_EQ(NormalizeName("navigate to"), "navigate to");  // a command with no destination
}

TEST(EditDistance, OptimalStringAlignment) {
  EXPECT_EQ(EditDistance("cabinet", "cabinet"), 0);
  EXPECT_EQ(EditDistance("cabinet", "cabnet"), 1);   // deletion
  EXPECT_EQ(EditDistance("cabinet", "cabniet"), 1);  // transposition
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3);
  EXPECT_EQ(EditDistance("", "abc"), 3);
}

TEST(MatchDestination, Tiers) {
  auto m = MatchDestination("the fox robots", kPlaces);
  EXPECT_EQ(m.index, 0u);
  EXPECT_EQ(m.tier, "exact");
  m = MatchDestination("ROBOT", kPlaces);  // words of one marker only
  EXPECT_EQ(m.index, 0u);
  EXPECT_EQ(m.tier, "words");
  m = MatchDestination("the dining table", kPlaces);  // alias
  EXPECT_EQ(m.index, 2u);
  EXPECT_EQ(m.matched_term, "dining table");
  m = MatchDestination("a bookshelf", kPlaces);  // plural in the marker, singular in the query
  EXPECT_EQ(m.index, 3u);
  m = MatchDestination("battery", kPlaces);
  EXPECT_EQ(m.index, 4u);
  m = MatchDestination("cabniet", kPlaces);  // transposed letters
  EXPECT_EQ(m.index, 5u);
  EXPECT_EQ(m.tier, "spelling");
  EXPECT_EQ(m.edit_distance, 1);
  m = MatchDestination("telavision", kPlaces);
  EXPECT_EQ(m.index, 6u);
  m = MatchDestination("tv", kPlaces);
  EXPECT_EQ(m.index, 6u);
  m = MatchDestination("go to the cupboard", kPlaces);
  EXPECT_EQ(m.index, 5u);
}

TEST(MatchDestination, AmbiguousAndUnknownListCandidates) {
  const std::string ambiguous = ErrorOf("table");
  EXPECT_NE(ambiguous.find("ambiguous"), std::string::npos) << ambiguous;
  EXPECT_NE(ambiguous.find("'Coffee table'"), std::string::npos) << ambiguous;
  EXPECT_NE(ambiguous.find("'Kitchen table'"), std::string::npos) << ambiguous;
  EXPECT_EQ(ambiguous.find("Cabinet"), std::string::npos) << ambiguous;
  const std::string unknown = ErrorOf("the garage");
  EXPECT_NE(unknown.find("unknown destination 'the garage'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("'Fox robot'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("'TV' (television)"), std::string::npos) << unknown;
  // Too far from any name for its length: not silently matched.
  EXPECT_NE(ErrorOf("cbnt").find("unknown"), std::string::npos);
  EXPECT_NE(ErrorOf("tx").find("unknown"), std::string::npos);  // short words need exactness
  EXPECT_NE(ErrorOf("").find("names nothing"), std::string::npos);
  EXPECT_NE(ErrorOf("the").find("names nothing"), std::string::npos);
}

}  // namespace
}  // namespace strata::route
