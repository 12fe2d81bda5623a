#include "eocal/csv_reader.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <functional>
#include <iterator>
#include <thread>
#include <unordered_map>

#include "csv_lexer.h"
#include "large_array.h"

namespace eocal {
namespace {

enum Column {
  kId = 0,
  kGimbalAz,
  kGimbalEl,
  kGimbalRange,
  kRefAz,
  kRefEl,
  kRefRange,
  kRefLat,
  kRefLon,
  kRefH,
  kWeight,
  kFace,
  kNumColumns
};

constexpr std::array<const char*, kNumColumns> kColumnNames = {
    "id",          "gimbal_az_deg", "gimbal_el_deg", "gimbal_range_m", "ref_az_deg", "ref_el_deg",
    "ref_range_m", "ref_lat_deg",   "ref_lon_deg",   "ref_h_m",        "weight",     "face"};

constexpr double kEarthRadiusM = 6371000.0;

using internal::Field;
using internal::Printable;
using internal::Trim;

class Parser {
 public:
  Parser(std::string_view text, const std::string& source, const CsvReadOptions& options)
      : text_(text), source_(source), options_(options), lexer_(source) {}

  [[noreturn]] void Fail(int line, int column, const std::string& what,
                         const std::string& hint = "") const {
    throw Error(SourceLocation{source_, line, column}, what, hint);
  }

  void CheckBytes(std::string_view line, int line_no) const { lexer_.CheckBytes(line, line_no); }
  void Split(std::string_view line, int line_no, std::vector<Field>* fields) {
    lexer_.Split(line, line_no, fields);
  }
  double Number(const Field& f, int line_no, Column col) const {
    return lexer_.Number(f, line_no, kColumnNames[col]);
  }

  void CheckRange(double v, double lo, double hi, const Field& f, int line_no, Column col,
                  const char* hint) const {
    if (v < lo || v > hi) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "column '%s': %.10g is outside [%g, %g]", kColumnNames[col],
                    v, lo, hi);
      Fail(line_no, f.column, buf, hint);
    }
  }

  void CheckPositive(double v, const Field& f, int line_no, Column col, const char* hint) const {
    if (!(v > 0.0)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "column '%s': %.10g must be > 0", kColumnNames[col], v);
      Fail(line_no, f.column, buf, hint);
    }
  }

  // Rejects the first repeated non-empty id (by line). Sorting 64-bit hashes is much faster than a
  // hash table on millions of ids; equal hashes are confirmed by comparing the ids.
  void CheckUniqueIds(const ObservationSet& set, int id_column) const {
    std::vector<std::pair<uint64_t, int>> keys;
    keys.reserve(set.observations.size());
    for (int i = 0; i < set.size(); ++i) {
      const std::string& id = set.observations[i].id;
      if (!id.empty()) keys.emplace_back(std::hash<std::string_view>()(id), i);
    }
    std::sort(keys.begin(), keys.end());
    int first_dup = -1, first_orig = -1;
    for (size_t k = 1; k < keys.size(); ++k) {
      if (keys[k].first != keys[k - 1].first) continue;
      // Within a run of equal hashes, compare with every earlier member of the run.
      for (size_t j = k; j-- > 0 && keys[j].first == keys[k].first;) {
        const int a = keys[j].second, b = keys[k].second;
        if (set.observations[a].id != set.observations[b].id) continue;
        const int later = std::max(a, b), earlier = std::min(a, b);
        if (first_dup < 0 || later < first_dup || (later == first_dup && earlier < first_orig)) {
          first_dup = later;
          first_orig = earlier;
        }
      }
    }
    if (first_dup < 0) return;
    const Observation& o = set.observations[first_dup];
    // Report the column of the id field on that line (the id column's position on the line).
    int column = id_column;
    {
      const std::string_view line = LineAt(o.source_line);
      std::vector<Field> fields;
      const_cast<Parser*>(this)->Split(line, o.source_line, &fields);
      if (id_index_ >= 0 && id_index_ < static_cast<int>(fields.size()))
        column = fields[id_index_].column;
    }
    Fail(o.source_line, column,
         "duplicated id '" + Printable(o.id) + "' (first on line " +
             std::to_string(set.observations[first_orig].source_line) + ")",
         "ids must be unique; rename or remove the repeated observation");
  }

  // The text of line `line_no` (1-based), without its line end.
  std::string_view LineAt(int line_no) const {
    size_t pos = 0;
    for (int k = 1; k < line_no && pos < text_.size(); ++k) {
      const size_t nl = text_.find('\n', pos);
      if (nl == std::string_view::npos) return {};
      pos = nl + 1;
    }
    size_t nl = text_.find('\n', pos);
    if (nl == std::string_view::npos) nl = text_.size();
    std::string_view line = text_.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  }

  // Parses the header line's fields; sets the column map and the reference form.
  void ParseHeader(const std::vector<Field>& fields, int line_no, CsvReadSummary* summary) {
    header_line_ = line_no;
    num_header_fields_ = static_cast<int>(fields.size());
    std::unordered_map<std::string, int> seen;
    for (int k = 0; k < num_header_fields_; ++k) {
      const std::string name(fields[k].text);
      if (name.empty())
        Fail(line_no, fields[k].column, "empty column name in the header",
             "every column needs a name, e.g. gimbal_az_deg");
      auto it = seen.find(name);
      if (it != seen.end())
        Fail(
            line_no, fields[k].column,
            "duplicated column '" + name + "' (also column " + std::to_string(it->second + 1) + ")",
            "each column may appear once");
      seen[name] = k;
      bool known = false;
      for (int c = 0; c < kNumColumns; ++c) {
        if (name == kColumnNames[c]) {
          index_[c] = k;
          known = true;
        }
      }
      if (!known && summary) {
        summary->warnings.push_back(source_ + ":" + std::to_string(line_no) + ":" +
                                    std::to_string(fields[k].column) + ": unknown column '" +
                                    Printable(name) + "' ignored");
      }
    }
    id_index_ = index_[kId];
    for (Column c : {kGimbalAz, kGimbalEl}) {
      if (index_[c] < 0)
        Fail(
            line_no, 1, std::string("missing required column '") + kColumnNames[c] + "'",
            "the header needs gimbal_az_deg, gimbal_el_deg and ref_az_deg,ref_el_deg[,ref_range_m] "
            "or ref_lat_deg,ref_lon_deg,ref_h_m");
    }
    const bool any_local = index_[kRefAz] >= 0 || index_[kRefEl] >= 0 || index_[kRefRange] >= 0;
    const bool any_geo = index_[kRefLat] >= 0 || index_[kRefLon] >= 0 || index_[kRefH] >= 0;
    if (any_local && any_geo)
      Fail(line_no, 1, "both local (ref_az_deg...) and geodetic (ref_lat_deg...) reference columns",
           "give one reference form only");
    if (!any_local && !any_geo)
      Fail(line_no, 1, "no reference columns",
           "add ref_az_deg,ref_el_deg[,ref_range_m] (local) or ref_lat_deg,ref_lon_deg,ref_h_m "
           "(WGS84)");
    if (any_local) {
      for (Column c : {kRefAz, kRefEl})
        if (index_[c] < 0)
          Fail(line_no, 1, std::string("missing required column '") + kColumnNames[c] + "'",
               "the local reference form is ref_az_deg,ref_el_deg[,ref_range_m]");
    } else {
      for (Column c : {kRefLat, kRefLon, kRefH})
        if (index_[c] < 0)
          Fail(line_no, 1, std::string("missing required column '") + kColumnNames[c] + "'",
               "the geodetic reference form is ref_lat_deg,ref_lon_deg,ref_h_m");
      geodetic_ = true;
      if (!options_.station)
        Fail(line_no, fields[index_[kRefLat]].column,
             "geodetic reference columns (ref_lat_deg, ref_lon_deg, ref_h_m) need the station",
             "give the station's WGS84 position: --station=LAT,LON,H (degrees, degrees, "
             "ellipsoidal metres)");
      frame_.emplace(*options_.station);
    }
  }

  // Parses one observation line into *o; *id_field receives the id field (or null).
  void ParseLine(std::string_view line, int line_no, const std::vector<Field>& fields,
                 Observation* out, const Field** id_out) const {
    if (static_cast<int>(fields.size()) != num_header_fields_) {
      const int col = static_cast<int>(fields.size()) > num_header_fields_
                          ? fields[num_header_fields_].column
                          : static_cast<int>(line.size()) + 1;
      Fail(line_no, col,
           "expected " + std::to_string(num_header_fields_) + " fields (as in the header on line " +
               std::to_string(header_line_) + "), found " + std::to_string(fields.size()),
           "every line needs one value per header column; leave optional cells empty");
    }
    auto field = [&](Column c) -> const Field* {
      if (index_[c] < 0) return nullptr;
      const Field& f = fields[index_[c]];
      return f.text.empty() ? nullptr : &f;
    };
    auto required = [&](Column c) -> const Field& {
      const Field* f = field(c);
      if (!f)
        Fail(line_no, fields[index_[c]].column,
             std::string("column '") + kColumnNames[c] + "' is empty", "this value is required");
      return *f;
    };

    Observation& o = *out;
    o.source_line = line_no;
    const Field* id_field = field(kId);
    *id_out = id_field;
    if (id_field) o.id.assign(id_field->text);
    {
      const Field& f = required(kGimbalAz);
      o.gimbal_az_deg = Number(f, line_no, kGimbalAz);
      CheckRange(o.gimbal_az_deg, -360.0, 360.0, f, line_no, kGimbalAz, "azimuths are degrees");
    }
    if (const Field* f = field(kFace)) {
      const double face = Number(*f, line_no, kFace);
      if (face != 1.0 && face != 2.0)
        Fail(line_no, f->column, "column 'face': must be 1 or 2",
             "face 2 is the plunged position: the gimbal reads az + 180, 180 - el");
      o.face = static_cast<int>(face);
    }
    {
      const Field& f = required(kGimbalEl);
      o.gimbal_el_deg = Number(f, line_no, kGimbalEl);
      if (o.face == 2) {
        CheckRange(o.gimbal_el_deg, 90.0, 270.0, f, line_no, kGimbalEl,
                   "in face 2 the gimbal reads 180 - elevation");
      } else {
        CheckRange(
            o.gimbal_el_deg, -90.0, 90.0, f, line_no, kGimbalEl,
            "elevations are degrees above the horizontal (face 2 readings need a face column)");
      }
    }
    if (const Field* f = field(kGimbalRange)) {
      o.gimbal_range = Number(*f, line_no, kGimbalRange);
      CheckPositive(o.gimbal_range, *f, line_no, kGimbalRange,
                    "leave the cell empty when the laser range is not measured");
    }
    if (const Field* f = field(kWeight)) {
      o.weight = Number(*f, line_no, kWeight);
      CheckPositive(o.weight, *f, line_no, kWeight,
                    "weights must be > 0; delete the line to drop an observation");
    }
    if (!geodetic_) {
      const Field& fa = required(kRefAz);
      const Field& fe = required(kRefEl);
      const double az = Number(fa, line_no, kRefAz);
      CheckRange(az, -360.0, 360.0, fa, line_no, kRefAz, "azimuths are degrees");
      const double el = Number(fe, line_no, kRefEl);
      CheckRange(el, -90.0, 90.0, fe, line_no, kRefEl,
                 "elevations are degrees above the horizontal");
      const Eigen::Vector3d u = UnitVectorFromAzEl(az, el, options_.convention);
      if (const Field* fr = field(kRefRange)) {
        const double r = Number(*fr, line_no, kRefRange);
        CheckPositive(r, *fr, line_no, kRefRange,
                      "leave the cell empty for a direction (target at infinity)");
        o.target_in_local = r * u;
      } else {
        o.target_in_local = u;
        o.reference_is_direction = true;
      }
    } else {
      const Field& fla = required(kRefLat);
      const Field& flo = required(kRefLon);
      const Field& fh = required(kRefH);
      GeodeticPosition g;
      g.lat_deg = Number(fla, line_no, kRefLat);
      CheckRange(g.lat_deg, -90.0, 90.0, fla, line_no, kRefLat, "latitude in degrees");
      g.lon_deg = Number(flo, line_no, kRefLon);
      CheckRange(g.lon_deg, -180.0, 360.0, flo, line_no, kRefLon, "longitude in degrees");
      g.h_m = Number(fh, line_no, kRefH);
      CheckRange(g.h_m, -1e5, 1e5, fh, line_no, kRefH, "ellipsoidal height in metres");
      o.target_in_local = frame_->LocalFromGeodetic(g);
      if (!(o.target_in_local.norm() > 1e-3))
        Fail(line_no, fla.column, "reference target is at the station itself",
             "a reference target must be away from the station; check --station");
      if (options_.refraction_k != 0.0) {
        // Refraction lifts the apparent target by k D / (2 R) rad at horizontal distance D.
        const double d = std::hypot(o.target_in_local.x(), o.target_in_local.y());
        if (d > 0.0) {
          const double range = o.target_in_local.norm();
          const double lift = options_.refraction_k * d / (2.0 * kEarthRadiusM);
          const double el = std::atan2(o.target_in_local.z(), d) + lift;
          o.target_in_local = Eigen::Vector3d(o.target_in_local.x() / d * range * std::cos(el),
                                              o.target_in_local.y() / d * range * std::cos(el),
                                              range * std::sin(el));
        }
      }
    }
  }

  // Parses the lines in [begin, end) of the text (whole lines), the first being line
  // first_line_no + 1, appending to *out. Thread-compatible: each caller gives its own lexer.
  void ParseBody(size_t begin, size_t end, int first_line_no, internal::CsvLexer* lexer,
                 std::vector<Observation>* out, bool report_progress, int* id_column) const {
    std::vector<Field> fields;
    size_t pos = begin;
    int line_no = first_line_no;
    while (pos < end) {
      size_t nl = text_.find('\n', pos);
      if (nl == std::string_view::npos || nl > end) nl = end;
      std::string_view line = text_.substr(pos, nl - pos);
      pos = nl + 1;
      ++line_no;
      if (report_progress && options_.progress && (line_no & 0xffff) == 0)
        options_.progress(static_cast<double>(pos) / text_.size());
      if (!CheckLine(&line, line_no)) continue;
      lexer->Split(line, line_no, &fields);
      Observation o;
      const Field* id_field = nullptr;
      ParseLine(line, line_no, fields, &o, &id_field);
      out->push_back(std::move(o));
      if (id_field) *id_column = id_field->column;
    }
  }

  // Strips the line end and checks length and bytes; false for blank and comment lines.
  bool CheckLine(std::string_view* line, int line_no) const {
    if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
    if (line->size() > options_.max_line_bytes) {
      Fail(line_no, static_cast<int>(options_.max_line_bytes) + 1,
           "line is longer than " + std::to_string(options_.max_line_bytes) +
               " bytes: this is not an observation line",
           "check that the file is the observations CSV");
    }
    CheckBytes(*line, line_no);
    const std::string_view trimmed = Trim(*line);
    return !(trimmed.empty() || trimmed[0] == '#');
  }

  ObservationSet Run(CsvReadSummary* summary) {
    ObservationSet set;
    set.convention = options_.convention;
    set.source_name = source_;
    if (text_.size() >= 3 && std::memcmp(text_.data(), "\xEF\xBB\xBF", 3) == 0)
      text_.remove_prefix(3);
    index_.fill(-1);
    auto count_lines = [&](size_t begin, size_t end) {
      size_t lines = 0;
      for (const char* p = text_.data() + begin;
           (p = static_cast<const char*>(std::memchr(p, '\n', text_.data() + end - p))) != nullptr;
           ++p)
        ++lines;
      return lines;
    };
    const size_t total_newlines = count_lines(0, text_.size());
    set.observations.reserve(total_newlines + 1);
    internal::AdviseHugePages(set.observations.data(), (total_newlines + 1) * sizeof(Observation));

    // The header: the first line that is not blank or a comment.
    std::vector<Field> fields;
    size_t pos = 0;
    int line_no = 0;
    bool have_header = false;
    while (pos < text_.size() && !have_header) {
      size_t nl = text_.find('\n', pos);
      if (nl == std::string_view::npos) nl = text_.size();
      std::string_view line = text_.substr(pos, nl - pos);
      pos = std::min(nl + 1, text_.size());
      ++line_no;
      if (!CheckLine(&line, line_no)) continue;
      Split(line, line_no, &fields);
      ParseHeader(fields, line_no, summary);
      have_header = true;
    }
    if (!have_header)
      Fail(line_no > 0 ? line_no : 1, 1, "empty file: no header line and no observations",
           "the file needs a header line (e.g. "
           "id,gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg) "
           "and one line per observation");

    // The observations; large files in two halves on two threads (split at a line end). The
    // first error in the file wins.
    int id_column = 0, id_column_b = 0;
    const size_t end = text_.size();
    size_t mid = std::string_view::npos;
    if (options_.num_threads >= 2 && end - pos > (size_t{1} << 22)) {
      mid = text_.find('\n', pos + (end - pos) / 2);
      if (mid != std::string_view::npos) ++mid;
    }
    if (mid == std::string_view::npos || mid >= end) {
      ParseBody(pos, end, line_no, &lexer_, &set.observations, true, &id_column);
    } else {
      const int lines_a = static_cast<int>(count_lines(pos, mid));
      std::vector<Observation> second;
      second.reserve(count_lines(mid, end) + 1);
      std::exception_ptr error_a, error_b;
      internal::CsvLexer lexer_b(source_);
      std::thread worker([&] {
        try {
          ParseBody(mid, end, line_no + lines_a, &lexer_b, &second, false, &id_column_b);
        } catch (...) {
          error_b = std::current_exception();
        }
      });
      try {
        ParseBody(pos, mid, line_no, &lexer_, &set.observations, true, &id_column);
      } catch (...) {
        error_a = std::current_exception();
      }
      worker.join();
      if (error_a) std::rethrow_exception(error_a);
      if (error_b) std::rethrow_exception(error_b);
      set.observations.insert(set.observations.end(), std::make_move_iterator(second.begin()),
                              std::make_move_iterator(second.end()));
      if (id_column == 0) id_column = id_column_b;
    }
    if (set.observations.empty())
      Fail(header_line_, 1, "no observations after the header", "add one line per observation");
    if (index_[kId] >= 0) CheckUniqueIds(set, id_column);
    if (summary) {
      summary->num_lines =
          static_cast<int>(total_newlines) + (text_.empty() || text_.back() == '\n' ? 0 : 1);
      summary->num_observations = set.size();
      summary->geodetic = geodetic_;
    }
    return set;
  }

 private:
  std::string_view text_;
  std::string source_;
  const CsvReadOptions& options_;
  internal::CsvLexer lexer_;
  int id_index_ = -1;  // field index of the id column
  // The header's column map and reference form.
  std::array<int, kNumColumns> index_;
  int num_header_fields_ = 0;
  int header_line_ = 0;
  bool geodetic_ = false;
  std::optional<LocalGeodeticFrame> frame_;
};

}  // namespace

std::string ReadFileToString(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    throw Error(SourceLocation{path, 0, 0}, std::string("cannot open: ") + std::strerror(errno),
                "check the path");
  }
  std::string data;
  // One allocation of the file's size when it is known (regular files), then chunks for the rest.
  if (std::fseek(f, 0, SEEK_END) == 0) {
    const long size = std::ftell(f);
    std::rewind(f);
    if (size > 0) {
      data.resize(static_cast<size_t>(size));
      data.resize(std::fread(data.data(), 1, data.size(), f));
    }
  }
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) data.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw Error(SourceLocation{path, 0, 0}, "read error", "is it a directory?");
  return data;
}

ObservationSet ParseObservationsCsv(std::string_view text, const std::string& source_name,
                                    const CsvReadOptions& options, CsvReadSummary* summary) {
  if (summary) *summary = CsvReadSummary();
  Parser parser(text, source_name, options);
  ObservationSet set = parser.Run(summary);
  ValidateObservations(set);
  return set;
}

ObservationSet ReadObservationsCsv(const std::string& path, const CsvReadOptions& options,
                                   CsvReadSummary* summary) {
  const std::string text = ReadFileToString(path);
  return ParseObservationsCsv(text, path, options, summary);
}

}  // namespace eocal
