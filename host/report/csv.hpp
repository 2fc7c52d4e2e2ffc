// The CSV files of run folders (eval.csv, train.csv, action logs), read one
// row at a time: a report keeps of a file what it uses (its header, its last
// rows, the first problem of each kind), never every row, so its memory
// does not grow with the runs' length; the figures read the files again
// (statistics.hpp's merged_curves()).
#pragma once

#include <cstddef>
#include <deque>
#include <istream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace vmfer::host::report {

/// A malformed CSV file; the message starts with "file:line: ".
struct CsvError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A numeric CSV file read one row at a time: one header row, then rows of
/// numbers with as many cells as the header. An empty cell (or "nan") reads
/// as NaN, "inf" as infinity; blank lines are skipped.
class CsvReader {
 public:
  /// Opens a file; throws CsvError when it cannot be read or has no header.
  explicit CsvReader(const std::string &path);
  /// Reads from a stream (kept by the caller); `path` names it in messages.
  CsvReader(std::istream &in, std::string path);

  const std::string &path() const { return path_; }
  const std::vector<std::string> &header() const { return header_; }
  /// Index of a column, or -1.
  int column(const std::string &name) const;

  /// Reads the next row; false at the end of the file. Throws CsvError
  /// (file:line: what is wrong).
  bool next();
  /// The row read last, its cells' text, and its line in the file.
  const std::vector<double> &row() const { return row_; }
  const std::vector<std::string> &cells() const { return cells_; }
  std::size_t line() const { return line_; }

 private:
  void read_header();

  std::unique_ptr<std::istream> owned_;
  std::istream *in_;
  std::string path_, text_;
  std::vector<std::string> header_, cells_;
  std::vector<double> row_;
  std::size_t line_ = 0;
};

/// The first non-finite cell of a column, and how many there are.
struct NonFinite {
  std::size_t line = 0;  ///< 0: none
  std::string text;      ///< the cell as written ("" for an empty one)
  std::size_t count = 0;
};

/// A cell as a number: "" and "nan" are NaN, "inf" is infinity; anything
/// else must parse fully. Returns "" or what is wrong.
const char *parse_number(const std::string &cell, double &out);

/// At most n bytes of s, with anything but printable ASCII as '?', for
/// messages.
std::string clip(const std::string &s, std::size_t n = 40);

/// What the report needs of eval.csv or train.csv, read in one pass.
struct CsvSummary {
  std::string path;
  std::vector<std::string> header;
  std::size_t rows = 0;
  double first_step = 0, last_step = 0;  ///< the step column's ends
  std::deque<std::vector<double>> tail;  ///< the last rows, at most `keep`
  std::vector<NonFinite> non_finite;     ///< per column of the header
  /// The first step that is not above the one before (the same step again,
  /// or one going backwards: a run folder two processes wrote at once), or
  /// not a number: "file:line: step 5000 again (line 11 has 5000)"; "" when
  /// the steps rise throughout.
  std::string disorder;

  /// Index of a column, or -1.
  int column(const std::string &name) const;
  /// The last n values of a column, top to bottom (fewer when the file has
  /// fewer rows or keeps fewer; empty when the column is missing).
  std::vector<double> last(const std::string &name, std::size_t n) const;
};

/// Reads every row of a file with a "step" column, keeping the last `keep`
/// rows. Throws CsvError for a malformed file or one without a step column.
CsvSummary summarise_csv(CsvReader &reader, std::size_t keep);

}  // namespace vmfer::host::report
