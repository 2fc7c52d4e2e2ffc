// Numbers and names as the report writes them: in tables (rounded), in
// report.csv (exact), in markdown cells, shell words and file names.
#pragma once

#include <string>

namespace vmfer::host::report {

/// %.10g, or "" for a value that is not finite (report.csv).
std::string exact(double v);

/// Decimals that show about four significant digits of v.
int decimals_for(double v);

/// v with that many decimals, or "n/a" when it is not finite.
std::string fixed(double v, int decimals);

/// A CSV field, quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string &s);

/// Text for a markdown table cell or heading: markdown's special
/// characters escaped, line breaks as spaces.
std::string md_cell(const std::string &s);

/// A word for a shell command line, quoted when needed.
std::string shell_word(const std::string &s);

/// A file-name part: letters, digits, '.', '-', '_' (others become '_').
std::string file_part(const std::string &s);

}  // namespace vmfer::host::report
