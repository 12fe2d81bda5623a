// Internal: the table layer of the three text readers (the observations CSV, the apply CSV and the
// TPOINT files): the content lines of a text with their checks (length, NUL bytes, UTF-8; blank
// and comment lines skipped), and for CSV the header (names, empty and duplicated names, required
// columns) and the field count of each row.
#ifndef EOCAL_SRC_CSV_TABLE_H_
#define EOCAL_SRC_CSV_TABLE_H_

#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "io/csv_lexer.h"

namespace eocal {
namespace internal {

// The text without a leading UTF-8 byte-order mark.
std::string_view StripBom(std::string_view text);

// The content lines of `text` (LF or CRLF): lines whose first non-blank character is in
// `comment_chars`, and blank lines, are skipped; every line (comments too) is checked for its
// length and its bytes first.
class ContentLines {
 public:
  ContentLines(std::string_view text, const CsvLexer& lexer, size_t max_line_bytes,
               std::string_view comment_chars = "#", const char* what = "an observation line",
               int lines_before = 0);
  // The next content line and its 1-based number; false at the end.
  bool Next(std::string_view* line, int* line_no);
  int line_no() const { return lines_.line_no(); }
  size_t position() const { return lines_.position(); }
  // Fails when `line` holds a carriage return before its end: the file's lines end in CR alone
  // (classic Mac OS), which would read as one line. Checked on the skipped lines, a line too long
  // and (ReadCsvHeader) the header, not on every data line.
  void CheckLineEnds(std::string_view line, int line_no) const;

 private:
  LineReader lines_;
  const CsvLexer& lexer_;
  size_t max_line_bytes_;
  // A loop, not find(): a memchr call per line costs more than the one or two characters.
  bool IsCommentStart(char c) const {
    for (char k : comment_chars_)
      if (c == k) return true;
    return false;
  }

  std::string_view comment_chars_;
  const char* what_;
};

struct CsvHeader {
  int line = 0;
  std::vector<std::string> names;

  int size() const { return static_cast<int>(names.size()); }
  // The field index of column `name`, or -1.
  int Find(std::string_view name) const;
  bool Has(std::string_view name) const { return Find(name) >= 0; }
  // Throws at the first missing column, with `hint`.
  void Require(std::initializer_list<const char*> columns, const CsvLexer& lexer,
               const std::string& hint) const;
  // Throws unless a row has one field per header column.
  void CheckFieldCount(const std::vector<Field>& fields, std::string_view line, int line_no,
                       const CsvLexer& lexer, const char* hint) const;
};

// The header: the first content line, split into names (each non-empty, none repeated). Throws
// "empty file" with `empty_hint` when the text has no content line.
CsvHeader ReadCsvHeader(ContentLines* lines, CsvLexer* lexer, std::vector<Field>* fields,
                        const std::string& empty_hint);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_CSV_TABLE_H_
