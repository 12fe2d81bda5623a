// Internal: the lexical layer shared by the CSV readers (observations, apply inputs): line
// checks (NUL bytes, UTF-8), field splitting with RFC 4180 quotes, numbers with locations.
#ifndef EOCAL_SRC_CSV_LEXER_H_
#define EOCAL_SRC_CSV_LEXER_H_

#include <deque>
#include <string>
#include <string_view>
#include <vector>

#include "eocal/error.h"

namespace eocal {
namespace internal {

struct Field {
  std::string_view text;
  int column = 1;  // 1-based byte column of the field's first character
  bool quoted = false;
};

std::string_view Trim(std::string_view s);
// The decimal number that is the whole of `s` (an optional sign, '+' or '-', then digits with '.'
// and an exponent): false for anything else ("+-5", "1,5", "0x10", "") and for NaN, infinity or
// overflow (*finite false then, when the text was a number).
bool ParseDecimal(std::string_view s, double* v, bool* finite = nullptr);
// `s` as a CSV field: double-quoted (quotes doubled) when it holds a comma, a quote, a '#' or
// leading/trailing spaces, so that CsvLexer::Split() reads it back unchanged.
std::string QuoteField(std::string_view s);
// A text cell of a CSV meant for people and spreadsheets (results, residuals, summaries): as
// QuoteField(), and a cell that starts with =, +, -, @, a tab or a carriage return (which a
// spreadsheet would run as a formula) gets a leading apostrophe, inside quotes, as spreadsheet
// exports do (OWASP, "CSV injection"; docs/formats.md, "Outputs").
std::string QuoteTextCell(std::string_view s);
// How many bytes of `text` are `c` (eight bytes at a time: about 5x std::count).
size_t CountByte(std::string_view text, char c);
// At most 40 characters of `s`, with non-printable bytes escaped.
std::string Printable(std::string_view s);

// Iterates the lines of a text (LF or CRLF; the line end is not part of the line), counting them.
class LineReader {
 public:
  // Line numbers continue from `lines_before` (for a text that starts further into a file).
  explicit LineReader(std::string_view text, int lines_before = 0)
      : text_(text), line_no_(lines_before) {}
  // The next line and its 1-based number; false at the end of the text.
  bool Next(std::string_view* line, int* line_no) {
    if (pos_ >= text_.size()) return false;
    size_t nl = text_.find('\n', pos_);
    if (nl == std::string_view::npos) nl = text_.size();
    *line = text_.substr(pos_, nl - pos_);
    pos_ = nl + 1;
    if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
    *line_no = ++line_no_;
    return true;
  }
  int line_no() const { return line_no_; }
  // The byte offset of the next line.
  size_t position() const { return pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_no_ = 0;
};

class CsvLexer {
 public:
  explicit CsvLexer(const std::string& source) : source_(source) {}

  [[noreturn]] void Fail(int line, int column, const std::string& what,
                         const std::string& hint = "") const {
    throw Error(SourceLocation{source_, line, column}, what, hint);
  }
  // Throws on NUL bytes and invalid UTF-8.
  void CheckBytes(std::string_view line, int line_no) const;
  // Splits a line into fields (RFC 4180 quotes, no embedded newlines). Quoted fields' text lives
  // until the next call.
  void Split(std::string_view line, int line_no, std::vector<Field>* fields);
  // A finite number, or an error naming `column_name` at the field.
  double Number(const Field& f, int line_no, const char* column_name) const;
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::deque<std::string> unquoted_;
};

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_CSV_LEXER_H_
