// RecordSpill: records come back as they went in, from the write buffer, the read-ahead block
// or the file, in any order.
#include "stages/import/spill.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace strata::import {
namespace {

TEST(RecordSpill, RecordsReadBackInAnyOrderAndInBlocks) {
  RecordSpill spill(12);  // not a divisor of the 64 KiB block
  const uint32_t n = 20000;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t r[3] = {i, i * 3, ~i};
    spill.Append(r);
  }
  EXPECT_EQ(spill.size(), n);
  uint32_t r[3];
  for (uint32_t i : {n - 1, 0u, 5461u, 5462u, 19999u, 1u, 10923u}) {  // around block edges
    spill.Read(i, r);
    EXPECT_EQ(r[0], i);
    EXPECT_EQ(r[1], i * 3);
    EXPECT_EQ(r[2], ~i);
  }
  for (uint32_t i = 0; i < n; ++i) {
    spill.Read(i, r);
    ASSERT_EQ(r[0], i);
  }
  uint32_t next = 0;
  spill.ForEach([&](const void* record) {
    std::memcpy(r, record, sizeof r);
    ASSERT_EQ(r[0], next++);
  });
  EXPECT_EQ(next, n);
  // Appending after reads, and reading what is still in the write buffer.
  const uint32_t last[3] = {n, 0, 0};
  spill.Append(last);
  spill.Read(n, r);
  EXPECT_EQ(r[0], n);
  EXPECT_ANY_THROW(spill.Read(n + 1, r));
}

TEST(RecordSpill, EmptyRecordsAreCounted) {
  RecordSpill spill(0);
  spill.Append(nullptr);
  spill.Append(nullptr);
  EXPECT_EQ(spill.size(), 2u);
  int calls = 0;
  spill.ForEach([&](const void*) { ++calls; });
  EXPECT_EQ(calls, 2);
}

}  // namespace
}  // namespace strata::import
