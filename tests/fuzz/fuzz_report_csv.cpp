// libFuzzer target: the CSV reader of `vmfer report` (eval.csv, train.csv,
// action logs) and what it keeps of a run's file: its summary (last rows,
// steps out of order, non-finite cells) and the decimated curve of its
// first column after the step. Any input must end in a summary or a
// CsvError, never a crash, hang or other exception.
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "report/csv.hpp"
#include "report/statistics.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  using namespace vmfer::host::report;
  const std::string text(reinterpret_cast<const char *>(data), size);
  try {
    std::istringstream in(text);
    CsvReader reader(in, "fuzz.csv");
    const CsvSummary s = summarise_csv(reader, 5);
    (void)s.last("return_mean", 5);
    if (!s.disorder.empty() || s.header.size() < 2) return 0;
    // The rows again, as the figures read them: a curve of column 1.
    std::istringstream again(text);
    CsvReader rows(again, "fuzz.csv");
    const int step = rows.column("step");
    const std::size_t y = step == 0 ? 1 : 0;
    Decimator d(s.first_step, s.last_step, 8);
    while (rows.next()) {
      const double x = rows.row()[std::size_t(step)];
      if (std::isfinite(x)) d.add(x, rows.row()[y], rows.row()[y] - 1, NAN);
    }
    Curve c;
    d.finish(c, true);
    if (c.x.size() > s.rows || c.x.size() != c.lo.size()) __builtin_trap();
  } catch (const CsvError &) {
  }
  return 0;
}
