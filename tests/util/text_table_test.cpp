#include "common/util/text_table.h"

#include <gtest/gtest.h>

#include "common/util/check.h"

namespace zc {
namespace {

TEST(TextTable, AlignsColumnsInTheirOrderWithoutTrailingSpaces) {
  TextTable t({{"NAME"}, {"TILES", TextTable::kRight}, {"NOTE"}});
  t.AddRow({"w1", "412", "µs here"});
  t.AddRow({"worker-22", "7"});
  EXPECT_EQ(t.Render(),
            "NAME       TILES  NOTE\n"
            "w1           412  µs here\n"
            "worker-22      7\n");
  EXPECT_THROW(t.AddRow({"a", "b", "c", "d"}), Error);
}

}  // namespace
}  // namespace zc
