// An aligned table for a terminal: a header row, columns two spaces apart, text columns
// left-aligned and number columns right-aligned, no trailing spaces. Columns keep the order
// they are declared in.
//
//   TextTable t({{"NAME"}, {"TILES", TextTable::kRight}});
//   t.AddRow({"w1", "412"});
//   std::fputs(t.Render().c_str(), stdout);
#pragma once

#include <string>
#include <vector>

namespace zc {

class TextTable {
 public:
  enum Align { kLeft, kRight };
  struct Column {
    std::string header;
    Align align = kLeft;
  };
  explicit TextTable(std::vector<Column> columns);
  // Missing cells are empty, extra cells are an error (zc::Error).
  void AddRow(std::vector<std::string> cells);
  size_t rows() const { return rows_.size(); }
  // Every line, each ending in '\n'.
  std::string Render() const;

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace zc
