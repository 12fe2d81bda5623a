#include "eocal/csv_reader.h"

#include <algorithm>
#include <array>
#include <cerrno>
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

#include "base/large_array.h"
#include "base/parallel.h"
#include "base/unique_ids.h"
#include "io/csv_lexer.h"
#include "io/csv_table.h"
#include "io/file_text.h"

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
  kRefSigma,
  kRefSigmaH,
  kRefSigmaV,
  kNumColumns
};

constexpr std::array<const char*, kNumColumns> kColumnNames = {
    "id",         "gimbal_az_deg", "gimbal_el_deg", "gimbal_range_m", "ref_az_deg",
    "ref_el_deg", "ref_range_m",   "ref_lat_deg",   "ref_lon_deg",    "ref_h_m",
    "weight",     "face",          "ref_sigma_m",   "ref_sigma_h_m",  "ref_sigma_v_m"};

using internal::Field;
using internal::Printable;
using internal::Trim;
namespace lim = limits;

constexpr char kEmptyHint[] =
    "the file needs a header line (e.g. id,gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg) and "
    "one line per observation";
constexpr char kFieldCountHint[] =
    "every line needs one value per header column; leave optional cells empty";

class Parser {
 public:
  Parser(std::string_view text, const std::string& source, const CsvReadOptions& options)
      : text_(internal::StripBom(text)), source_(source), options_(options), lexer_(source) {
    index_.fill(-1);
  }

  [[noreturn]] void Fail(int line, int column, const std::string& what,
                         const std::string& hint = "") const {
    throw Error(SourceLocation{source_, line, column}, what, hint);
  }

  ObservationSet Run(CsvReadSummary* summary) {
    ObservationSet set;
    set.convention = options_.convention;
    set.source_name = source_;
    internal::ContentLines lines(text_, lexer_, options_.max_line_bytes);
    std::vector<Field> fields;
    header_ = internal::ReadCsvHeader(&lines, &lexer_, &fields, kEmptyHint);
    MapColumns(fields, summary);
    CheckReferenceForm(fields);
    const size_t body = std::min(lines.position(), text_.size());
    std::vector<double> sigmas;  // horizontal, vertical of each observation
    const size_t newlines =
        CountLines(0, body) + ParseAll(body, header_.line, &set.observations, &set.ids, &sigmas);
    SplitSigmas(sigmas, &set);
    if (set.observations.empty())
      Fail(header_.line, 1, "no observations after the header", "add one line per observation");
    if (index_[kId] >= 0) CheckUniqueIds(set, 1);
    set.validated = true;  // every field was checked against limits:: as it was read
    if (summary) {
      summary->num_lines =
          static_cast<int>(newlines) + (text_.empty() || text_.back() == '\n' ? 0 : 1);
      summary->num_observations = set.size();
      summary->geodetic = geodetic_;
    }
    return set;
  }

 private:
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
    if (!(v > 0.0 && v <= lim::kMaxRange)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "column '%s': %.10g must be > 0 (and at most %g)",
                    kColumnNames[col], v, lim::kMaxRange);
      Fail(line_no, f.column, buf, hint);
    }
  }

  size_t CountLines(size_t begin, size_t end) const {
    return internal::CountByte(text_.substr(begin, end - begin), '\n');
  }

  // Rejects the first repeated non-empty id (by line).
  void CheckUniqueIds(const ObservationSet& set, int id_column) const {
    const internal::RepeatedId repeat =
        internal::FindFirstRepeatedId(set.ids, options_.num_threads);
    const int first_dup = repeat.later, first_orig = repeat.earlier;
    if (first_dup < 0) return;
    const Observation& o = set.observations[first_dup];
    // Report the column of the id field on that line (the id column's position on the line).
    int column = id_column;
    {
      const std::string_view line = LineAt(o.source_line);
      std::vector<Field> fields;
      internal::CsvLexer lexer(source_);
      lexer.Split(line, o.source_line, &fields);
      if (id_index_ >= 0 && id_index_ < static_cast<int>(fields.size()))
        column = fields[id_index_].column;
    }
    Fail(o.source_line, column,
         "duplicated id '" + Printable(set.id(first_dup)) + "' (first on line " +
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

  // The column map from the header (unknown columns are warned about and ignored).
  void MapColumns(const std::vector<Field>& fields, CsvReadSummary* summary) {
    for (int k = 0; k < header_.size(); ++k) {
      bool known = false;
      for (int c = 0; c < kNumColumns; ++c) {
        if (header_.names[k] == kColumnNames[c]) {
          index_[c] = k;
          known = true;
        }
      }
      if (!known && summary) {
        summary->warnings.push_back(source_ + ":" + std::to_string(header_.line) + ":" +
                                    std::to_string(fields[k].column) + ": unknown column '" +
                                    Printable(header_.names[k]) + "' ignored");
      }
    }
    id_index_ = index_[kId];
  }

  // The required columns and the reference form: local (az, el[, range]) or WGS84.
  void CheckReferenceForm(const std::vector<Field>& fields) {
    const int line_no = header_.line;
    header_.Require({"gimbal_az_deg", "gimbal_el_deg"}, lexer_,
                    "the header needs gimbal_az_deg, gimbal_el_deg and "
                    "ref_az_deg,ref_el_deg[,ref_range_m] or ref_lat_deg,ref_lon_deg,ref_h_m");
    const bool any_local = index_[kRefAz] >= 0 || index_[kRefEl] >= 0 || index_[kRefRange] >= 0;
    const bool any_geo = index_[kRefLat] >= 0 || index_[kRefLon] >= 0 || index_[kRefH] >= 0;
    const bool hv = index_[kRefSigmaH] >= 0 || index_[kRefSigmaV] >= 0;
    if (hv && index_[kRefSigma] >= 0)
      Fail(line_no, fields[index_[kRefSigma]].column,
           "both ref_sigma_m and ref_sigma_h_m/ref_sigma_v_m columns",
           "give one form: ref_sigma_m (isotropic), or ref_sigma_h_m and ref_sigma_v_m");
    if (hv)
      header_.Require({"ref_sigma_h_m", "ref_sigma_v_m"}, lexer_,
                      "separate survey sigmas are ref_sigma_h_m (per horizontal axis) and "
                      "ref_sigma_v_m (vertical), together");
    if (any_local && any_geo)
      Fail(line_no, 1, "both local (ref_az_deg...) and geodetic (ref_lat_deg...) reference columns",
           "give one reference form only");
    if (!any_local && !any_geo)
      Fail(line_no, 1, "no reference columns",
           "add ref_az_deg,ref_el_deg[,ref_range_m] (local) or ref_lat_deg,ref_lon_deg,ref_h_m "
           "(WGS84)");
    if (any_local) {
      header_.Require({"ref_az_deg", "ref_el_deg"}, lexer_,
                      "the local reference form is ref_az_deg,ref_el_deg[,ref_range_m]");
      // The station and the refraction act on geodetic references only.
      if (options_.station || options_.refraction_k != 0.0)
        Fail(line_no, fields[index_[kRefAz]].column,
             std::string(options_.station ? "--station" : "--refraction_k") +
                 " has no effect: the references are local (ref_az_deg, ref_el_deg), not WGS84",
             "drop it (it places and corrects ref_lat_deg, ref_lon_deg, ref_h_m references)");
      return;
    }
    header_.Require({"ref_lat_deg", "ref_lon_deg", "ref_h_m"}, lexer_,
                    "the geodetic reference form is ref_lat_deg,ref_lon_deg,ref_h_m");
    geodetic_ = true;
    if (!options_.station)
      Fail(line_no, fields[index_[kRefLat]].column,
           "geodetic reference columns (ref_lat_deg, ref_lon_deg, ref_h_m) need the station",
           "give the station's WGS84 position: --station=LAT,LON,H (degrees, degrees, "
           "ellipsoidal metres)");
    frame_.emplace(*options_.station);
  }

  // Newlines in one part of the text and an upper bound of its lines with content: the lines
  // (newlines + 1) by a vectorised count, unless that is more than one line per 8 bytes (no
  // observation line is that short: mostly empty lines), then the lines with content exactly.
  struct PartLines {
    int newlines = 0;
    size_t non_empty = 0;
  };
  PartLines CountPart(size_t begin, size_t end) const {
    PartLines c;
    const char* p = text_.data() + begin;
    const char* const stop = text_.data() + end;
    c.newlines = static_cast<int>(CountLines(begin, end));
    c.non_empty = static_cast<size_t>(c.newlines) + 1;
    if (c.non_empty <= (end - begin) / 8 + 1) return c;
    c.non_empty = 0;
    while (p < stop) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', stop - p));
      const char* line_end = nl ? nl : stop;
      if (line_end > p && !(line_end - p == 1 && *p == '\r')) ++c.non_empty;
      p = line_end + 1;
    }
    return c;
  }

  // The lines after the header, in parts split at line ends on up to num_threads threads (files
  // over 4 MiB), each parsed in place into its slice of *out (sized by the lines with content:
  // comment lines leave gaps, closed at the end), the ids (with an id column) into one list per
  // part, appended in order at the end; the first error in the file wins. Returns the number of
  // newlines after the header.
  int ParseAll(size_t body, int header_line, std::vector<Observation>* out, IdList* ids,
               std::vector<double>* sigmas) {
    const bool with_sigmas =
        index_[kRefSigma] >= 0 || index_[kRefSigmaH] >= 0 || index_[kRefSigmaV] >= 0;
    const size_t bytes = text_.size() - body;
    const int chunks = bytes > (size_t{1} << 22) ? std::max(1, options_.num_threads) : 1;
    std::vector<size_t> starts = {body};
    for (int k = 1; k < chunks; ++k) {
      const size_t nl = text_.find('\n', body + bytes * k / chunks);
      if (nl != std::string_view::npos && nl + 1 > starts.back()) starts.push_back(nl + 1);
    }
    starts.push_back(text_.size());
    const int parts = static_cast<int>(starts.size()) - 1;
    std::vector<PartLines> counts(parts);
    internal::ParallelForChunks(
        parts, parts, [&](int k, int, int) { counts[k] = CountPart(starts[k], starts[k + 1]); });
    std::vector<int> lines_before(parts, header_line);
    std::vector<size_t> slot(parts + 1, 0);
    for (int k = 0; k < parts; ++k) {
      if (k > 0) lines_before[k] = lines_before[k - 1] + counts[k - 1].newlines;
      slot[k + 1] = slot[k] + counts[k].non_empty;
    }
    internal::ReserveLarge(out, slot[parts], parts);
    out->resize(slot[parts]);
    if (with_sigmas) sigmas->resize(2 * slot[parts]);
    std::vector<size_t> parsed(parts, 0);
    // The first part's ids go straight into *ids, the others' into lists appended after; each
    // list has room for its lines' ids (at most its bytes, and kIdRoomPerLine a line: longer
    // ids grow the list as push_back does): no reallocation while parsing in the common case,
    // and no reservation far beyond what the ids need (it is address space only, but counts
    // under strict overcommit).
    constexpr size_t kIdRoomPerLine = 32;
    auto id_room = [&](size_t lines, size_t bytes) {
      return std::min(bytes, lines * kIdRoomPerLine);
    };
    std::vector<IdList> part_ids(id_index_ >= 0 ? parts : 0);
    if (id_index_ >= 0) ids->Reserve(slot[parts], id_room(slot[parts], text_.size() - body));
    for (int k = 1; k < static_cast<int>(part_ids.size()); ++k)
      part_ids[k].Reserve(slot[k + 1] - slot[k],
                          id_room(slot[k + 1] - slot[k], starts[k + 1] - starts[k]));
    internal::ParallelForChunks(parts, parts, [&](int k, int, int) {
      internal::CsvLexer lexer(source_);
      IdList* part = part_ids.empty() ? nullptr : k == 0 ? ids : &part_ids[k];
      parsed[k] =
          ParseBody(starts[k], starts[k + 1], lines_before[k], &lexer, out->data() + slot[k], part,
                    with_sigmas ? sigmas->data() + 2 * slot[k] : nullptr, k == 0);
    });
    for (size_t k = 1; k < part_ids.size(); ++k) ids->Append(part_ids[k]);
    // Close the gaps left by comment lines.
    size_t kept = parsed[0];
    for (int k = 1; k < parts; ++k) {
      if (slot[k] != kept) {
        std::move(out->begin() + slot[k], out->begin() + slot[k] + parsed[k], out->begin() + kept);
        if (with_sigmas)
          std::move(sigmas->begin() + 2 * slot[k], sigmas->begin() + 2 * (slot[k] + parsed[k]),
                    sigmas->begin() + 2 * kept);
      }
      kept += parsed[k];
    }
    out->resize(kept);
    if (with_sigmas) sigmas->resize(2 * kept);
    int newlines = 0;
    for (const PartLines& c : counts) newlines += c.newlines;
    return newlines;
  }

  // Parses the lines of [begin, end) into out[0], out[1], ..., their ids into *ids and their
  // reference sigmas (horizontal, vertical) into sigmas[0, 1], ... (each when not null); returns
  // how many.
  size_t ParseBody(size_t begin, size_t end, int lines_before, internal::CsvLexer* lexer,
                   Observation* out, IdList* ids, double* sigmas, bool report_progress) const {
    internal::ContentLines lines(text_.substr(begin, end - begin), *lexer, options_.max_line_bytes,
                                 "#", "an observation line", lines_before);
    std::vector<Field> fields;
    std::string_view line;
    int line_no = 0;
    size_t count = 0;
    while (lines.Next(&line, &line_no)) {
      if (report_progress && options_.progress && (line_no & 0xffff) == 0)
        options_.progress(static_cast<double>(begin + lines.position()) / text_.size());
      lexer->Split(line, line_no, &fields);
      header_.CheckFieldCount(fields, line, line_no, *lexer, kFieldCountHint);
      if (ids != nullptr) ids->push_back(fields[id_index_].text);
      ParseLine(fields, line_no, out + count);
      if (sigmas != nullptr) ParseReferenceSigma(fields, line_no, out[count], sigmas + 2 * count);
      ++count;
    }
    return count;
  }

  const Field* Optional(const std::vector<Field>& fields, Column c) const {
    if (index_[c] < 0) return nullptr;
    const Field& f = fields[index_[c]];
    return f.text.empty() ? nullptr : &f;
  }

  const Field& Required(const std::vector<Field>& fields, Column c, int line_no) const {
    const Field* f = Optional(fields, c);
    if (!f)
      Fail(line_no, fields[index_[c]].column,
           std::string("column '") + kColumnNames[c] + "' is empty", "this value is required");
    return *f;
  }

  void ParseLine(const std::vector<Field>& fields, int line_no, Observation* o) const {
    o->source_line = line_no;
    ParseGimbal(fields, line_no, o);
    if (geodetic_) {
      ParseGeodeticReference(fields, line_no, o);
    } else {
      ParseLocalReference(fields, line_no, o);
    }
  }

  // The gimbal reading: azimuth, face, elevation (face 2 reads 180 - el), laser range, weight.
  void ParseGimbal(const std::vector<Field>& fields, int line_no, Observation* o) const {
    const Field& fa = Required(fields, kGimbalAz, line_no);
    o->gimbal_az_deg = Number(fa, line_no, kGimbalAz);
    CheckRange(o->gimbal_az_deg, -lim::kMaxAbsAzimuthDeg, lim::kMaxAbsAzimuthDeg, fa, line_no,
               kGimbalAz, "azimuths are degrees");
    if (const Field* f = Optional(fields, kFace)) {
      const double face = Number(*f, line_no, kFace);
      if (face != 1.0 && face != 2.0)
        Fail(line_no, f->column, "column 'face': must be 1 or 2",
             "face 2 is the plunged position: the gimbal reads az + 180, 180 - el");
      o->face = static_cast<int>(face);
    }
    const Field& fe = Required(fields, kGimbalEl, line_no);
    o->gimbal_el_deg = Number(fe, line_no, kGimbalEl);
    if (o->face == 2) {
      CheckRange(o->gimbal_el_deg, lim::kMinFace2ElevationDeg, lim::kMaxFace2ElevationDeg, fe,
                 line_no, kGimbalEl, "in face 2 the gimbal reads 180 - elevation");
    } else {
      CheckRange(
          o->gimbal_el_deg, lim::kMinElevationDeg, lim::kMaxElevationDeg, fe, line_no, kGimbalEl,
          "elevations are degrees above the horizontal (face 2 readings need a face column)");
    }
    if (const Field* f = Optional(fields, kGimbalRange)) {
      o->gimbal_range = Number(*f, line_no, kGimbalRange);
      CheckPositive(o->gimbal_range, *f, line_no, kGimbalRange,
                    "leave the cell empty when the laser range is not measured");
    }
    if (const Field* f = Optional(fields, kWeight)) {
      // Any positive finite weight (the result is invariant to a common scale), or 0 to mask:
      // the rule of every reader and of data built in code (observations.h).
      o->weight = Number(*f, line_no, kWeight);
      if (!(o->weight >= 0.0)) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "column 'weight': %.10g must be > 0, or 0", o->weight);
        Fail(line_no, f->column, buf,
             "weights must be > 0, or 0 to mask the observation (left out of the fit, kept in "
             "the outputs)");
      }
    }
  }

  // The set's reference sigmas from the parsed pairs: horizontal (isotropic with ref_sigma_m),
  // and vertical when the columns are ref_sigma_h_m and ref_sigma_v_m.
  void SplitSigmas(const std::vector<double>& pairs, ObservationSet* set) const {
    if (pairs.empty()) return;
    const size_t n = pairs.size() / 2;
    set->reference_sigma.resize(n);
    for (size_t i = 0; i < n; ++i) set->reference_sigma[i] = pairs[2 * i];
    if (index_[kRefSigma] >= 0) return;
    set->reference_sigma_vertical.resize(n);
    for (size_t i = 0; i < n; ++i) set->reference_sigma_vertical[i] = pairs[2 * i + 1];
  }

  // One survey sigma column's value (empty: 0, exact), >= 0, of a position only.
  double SigmaCell(const std::vector<Field>& fields, int line_no, const Observation& o,
                   Column c) const {
    const Field* f = Optional(fields, c);
    if (f == nullptr) return 0.0;
    const double sigma = Number(*f, line_no, c);
    if (!(sigma >= 0.0 && sigma <= lim::kMaxRange)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "column '%s': %.10g must be >= 0 (and at most %g)",
                    kColumnNames[c], sigma, lim::kMaxRange);
      Fail(line_no, f->column, buf,
           "the surveyed position's standard deviation per axis, in the length unit; leave the "
           "cell empty (or 0) for an exact target");
    }
    if (sigma > 0.0 && o.reference_is_direction)
      Fail(line_no, f->column,
           std::string("column '") + kColumnNames[c] +
               "': a direction (no ref_range_m) has no position",
           "leave the survey sigmas empty for a direction (a target at infinity)");
    return sigma;
  }

  // The survey sigmas of the reference: out[0] horizontal, out[1] vertical (ref_sigma_m: both).
  void ParseReferenceSigma(const std::vector<Field>& fields, int line_no, const Observation& o,
                           double* out) const {
    if (index_[kRefSigma] >= 0) {
      out[0] = out[1] = SigmaCell(fields, line_no, o, kRefSigma);
      return;
    }
    out[0] = SigmaCell(fields, line_no, o, kRefSigmaH);
    out[1] = SigmaCell(fields, line_no, o, kRefSigmaV);
  }

  void ParseLocalReference(const std::vector<Field>& fields, int line_no, Observation* o) const {
    const Field& fa = Required(fields, kRefAz, line_no);
    const Field& fe = Required(fields, kRefEl, line_no);
    const double az = Number(fa, line_no, kRefAz);
    CheckRange(az, -lim::kMaxAbsAzimuthDeg, lim::kMaxAbsAzimuthDeg, fa, line_no, kRefAz,
               "azimuths are degrees");
    const double el = Number(fe, line_no, kRefEl);
    CheckRange(el, lim::kMinElevationDeg, lim::kMaxElevationDeg, fe, line_no, kRefEl,
               "elevations are degrees above the horizontal");
    const Eigen::Vector3d u = UnitVectorFromAzEl(az, el, options_.convention);
    if (const Field* fr = Optional(fields, kRefRange)) {
      const double r = Number(*fr, line_no, kRefRange);
      CheckPositive(r, *fr, line_no, kRefRange,
                    "leave the cell empty for a direction (target at infinity)");
      o->target_in_local = r * u;
    } else {
      o->target_in_local = u;
      o->reference_is_direction = true;
    }
  }

  void ParseGeodeticReference(const std::vector<Field>& fields, int line_no, Observation* o) const {
    const Field& fla = Required(fields, kRefLat, line_no);
    const Field& flo = Required(fields, kRefLon, line_no);
    const Field& fh = Required(fields, kRefH, line_no);
    GeodeticPosition g;
    g.lat_deg = Number(fla, line_no, kRefLat);
    CheckRange(g.lat_deg, lim::kMinLatitudeDeg, lim::kMaxLatitudeDeg, fla, line_no, kRefLat,
               "latitude in degrees");
    g.lon_deg = Number(flo, line_no, kRefLon);
    CheckRange(g.lon_deg, lim::kMinLongitudeDeg, lim::kMaxLongitudeDeg, flo, line_no, kRefLon,
               "longitude in degrees");
    g.h_m = Number(fh, line_no, kRefH);
    CheckRange(g.h_m, -lim::kMaxAbsHeightM, lim::kMaxAbsHeightM, fh, line_no, kRefH,
               "ellipsoidal height in metres");
    o->target_in_local =
        ApparentTargetWithRefraction(frame_->LocalFromGeodetic(g), options_.refraction_k);
    if (!(o->target_in_local.norm() > 1e-3))
      Fail(line_no, fla.column, "reference target is at the station itself",
           "a reference target must be away from the station; check --station");
  }

  std::string_view text_;
  std::string source_;
  const CsvReadOptions& options_;
  internal::CsvLexer lexer_;
  internal::CsvHeader header_;
  int id_index_ = -1;  // field index of the id column
  std::array<int, kNumColumns> index_;
  bool geodetic_ = false;
  std::optional<LocalGeodeticFrame> frame_;
};

}  // namespace

ObservationSet ParseObservationsCsv(std::string_view text, const std::string& source_name,
                                    const CsvReadOptions& options, CsvReadSummary* summary) {
  if (summary) *summary = CsvReadSummary();
  Parser parser(text, source_name, options);
  return parser.Run(summary);
}

ObservationSet ReadObservationsCsv(const std::string& path, const CsvReadOptions& options,
                                   CsvReadSummary* summary) {
  const std::string text = ReadFileToString(path);
  return ParseObservationsCsv(text, path, options, summary);
}

}  // namespace eocal
