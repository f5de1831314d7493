#pragma once
// The three container readers behind Reader::Open (one .cc each) and what they share.
#include <filesystem>
#include <memory>
#include <unordered_map>

#include "formats/bag/bag.h"
#include "formats/bag/file.h"

namespace strata::bag::detail {

// What a reader reads: a file or folder, or bytes in memory named `path`.
struct Source {
  std::filesystem::path path;
  std::shared_ptr<const std::vector<uint8_t>> bytes;  // set: read these instead of `path`
  RandomFile File() const { return bytes ? RandomFile(bytes, path) : RandomFile(path); }
};

std::unique_ptr<Reader> OpenRos1(const Source& source);
std::unique_ptr<Reader> OpenRosbag2(const Source& source);
std::unique_ptr<Reader> OpenMcap(const Source& source);

// Counts every message of `reader` into `summary` (for files without indexes); rewinds before
// and after, so pass a reader of its own.
void CountAllMessages(Reader& reader, Summary* summary);

// Adds `count` messages of `connection` with record times in [first_ns, last_ns] to the per-topic
// tallies of `summary` (topics sorted at the end by FinishSummary).
void CountMessages(Summary* summary, const Connection& connection, uint64_t count, int64_t first_ns,
                   int64_t last_ns);
// Sorts `connections` by id and rebuilds `index` (id -> position).
void SortConnections(std::vector<Connection>* connections,
                     std::unordered_map<uint32_t, size_t>* index);
// Sorts the topics, fills the types and connection ids from `connections` and the bag's start and
// end from the topics.
void FinishSummary(Summary* summary, const std::vector<Connection>& connections);

}  // namespace strata::bag::detail
