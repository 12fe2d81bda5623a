#include "eocal/tpoint.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "eocal/csv_reader.h"
#include "eocal/rotation.h"
#include "io/csv_lexer.h"
#include "io/csv_table.h"
#include "io/file_text.h"

namespace eocal {
namespace {

struct Token {
  std::string_view text;
  int column;
};

std::vector<Token> Tokens(std::string_view line) {
  std::vector<Token> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back({line.substr(start, i - start), static_cast<int>(start) + 1});
  }
  return out;
}

bool ToNumber(std::string_view s, double* v) {
  bool finite = false;
  return internal::ParseDecimal(s, v, &finite) && finite;
}

}  // namespace

TpointIndexAndTilt TpointIndexAndTiltOf(const Calibration& c) {
  TpointIndexAndTilt t;
  t.ia_arcsec = c.Euler().yaw_deg * 3600.0;
  t.ie_arcsec = c.pitch_offset_deg * 3600.0;
  const Eigen::Vector3d axis = c.local_from_gimbal.col(2);
  t.an_arcsec = std::asin(axis.y()) * kArcsecPerRad;
  t.aw_arcsec = -std::asin(axis.x()) * kArcsecPerRad;
  return t;
}

Calibration CalibrationFromTpoint(const TpointIndexAndTilt& t, const AxisTerms& terms) {
  const double yaw = t.ia_arcsec / 3600.0;
  const double an = t.an_arcsec / kArcsecPerRad, aw = t.aw_arcsec / kArcsecPerRad;
  // The azimuth axis in the local frame, then in the frame before the yaw rotation.
  Eigen::Vector3d axis(-std::sin(aw), std::sin(an), 0.0);
  axis.z() = std::sqrt(std::max(0.0, 1.0 - axis.x() * axis.x() - axis.y() * axis.y()));
  const Eigen::Vector3d b = RotationZ(-yaw) * axis;  // (sin p cos r, -sin r, cos p cos r)
  EulerXyzDeg e;
  e.yaw_deg = yaw;
  e.roll_deg = RadToDeg(-std::asin(b.y()));
  e.pitch_deg = RadToDeg(std::atan2(b.x(), b.z()));
  Calibration c = Calibration::FromParameters(e, Eigen::Vector3d::Zero(), t.ie_arcsec / 3600.0,
                                              AzimuthConvention::kNorthClockwise);
  c.terms = terms;
  return c;
}

namespace {

constexpr char kSouthZeroMarker[] = " [azimuth S=0, E=90]";

// TPOINT's IA, IE, AN, AW in a term list (arcsec, at most a turn).
const ParameterInfo kIndexOrTiltInfo = {"IA/IE/AN/AW",   ParameterKind::kRotationAngle,
                                        "arcsec",        "arcsec",
                                        "index or tilt", 360.0 * 3600.0};

// The sign a value takes in the S=0, E=90 convention (A_file = 180 - A): IA, CA, NPAE and AN
// change sign (AW, IE, TF, TX keep theirs); a first-order term by FirstOrderSouthZeroSign(), 0
// when it has no S=0 form (NRX, NRY).
double SouthZeroSign(const std::string& name) {
  if (name == "IA" || name == "CA" || name == "NPAE" || name == "AN") return -1.0;
  const int term = FindTerm(name);
  return term >= 0 && IsFirstOrderTerm(term) ? FirstOrderSouthZeroSign(term) : 1.0;
}

// The stars a fit used (TPOINT's N): masked ones and rejected outliers left out.
int StarsUsed(const CalibrationRecord& record) {
  if (!record.refinement) return record.num_observations;
  const RefineSummary& s = record.refinement->summary;
  return record.num_observations - s.num_masked - (s.num_outliers - s.num_outliers_kept);
}

// A sigma that is absent because its quantity was held fixed (HeldFixedReason(): "held fixed").
bool IsHeld(const ParameterSigma& s) {
  return !s.value && s.reason.find("held") != std::string::npos;
}

// '=' for a term held fixed, '&' for one the automatic selection chose, else ' '.
char MarkOfTerm(const CalibrationRecord& record, const TermEstimate& term) {
  if (IsHeld(term.sigma)) return '=';
  if (record.term_selection && record.term_selection->selected[term.term]) return '&';
  return ' ';
}

// TPOINT's IA IE AN AW: their field of TpointIndexAndTilt and the parameter whose sigma they
// carry.
struct IndexOrTilt {
  const char* name;
  double TpointIndexAndTilt::*field;
  int parameter;  // ParameterIndex
};
constexpr IndexOrTilt kIndexOrTilt[] = {{"IA", &TpointIndexAndTilt::ia_arcsec, kYaw},
                                        {"IE", &TpointIndexAndTilt::ie_arcsec, kPitchOffset},
                                        {"AN", &TpointIndexAndTilt::an_arcsec, kRoll},
                                        {"AW", &TpointIndexAndTilt::aw_arcsec, kPitch}};

// The entry named `name`, or null.
const IndexOrTilt* FindIndexOrTilt(const std::string& name) {
  for (const IndexOrTilt& e : kIndexOrTilt)
    if (name == e.name) return &e;
  return nullptr;
}

}  // namespace

double TpointSigmaFactor(const CalibrationRecord& record) {
  if (!record.refinement) return 1.0;
  const int n = StarsUsed(record);
  const int redundancy = record.refinement->summary.redundancy;
  return n > 0 && redundancy > 0 ? std::sqrt(static_cast<double>(redundancy) / n) : 1.0;
}

TpointTermList TermListOfRecord(const CalibrationRecord& record, const std::string& caption,
                                bool south_zero) {
  TpointTermList list;
  list.caption = caption;
  list.south_zero = south_zero;
  list.num_observations = StarsUsed(record);
  list.sky_rms_arcsec = record.sky_rms_arcsec;
  const double factor = TpointSigmaFactor(record);
  const TpointIndexAndTilt t = TpointIndexAndTiltOf(record.calibration);
  auto sigma = [&](int k) {
    return record.has_sigma && record.sigma[k].value ? *record.sigma[k].value * 3600.0 * factor
                                                     : 0.0;
  };
  std::vector<std::pair<std::string, char>> entries;
  for (const IndexOrTilt& e : kIndexOrTilt)
    entries.push_back({e.name, record.has_sigma && IsHeld(record.sigma[e.parameter]) ? '=' : ' '});
  for (const TermEstimate& term : record.terms)
    entries.push_back(
        {term.spelling.empty() ? term.name() : term.spelling, MarkOfTerm(record, term)});
  if (!record.tpoint_order.empty()) entries = record.tpoint_order;
  for (const auto& [name, mark] : entries) {
    double value = 0.0, s = 0.0;
    if (const IndexOrTilt* index_or_tilt = FindIndexOrTilt(name)) {
      value = t.*(index_or_tilt->field), s = sigma(index_or_tilt->parameter);
    } else {
      const TermEstimate* e = FindTermEstimate(record.terms, FindTerm(name));
      if (e == nullptr) continue;
      value = e->value, s = e->sigma.value.value_or(0.0) * factor;
    }
    list.terms.push_back({name, {value, mark == '=' ? 0.0 : s}});
    list.marks.push_back(mark);
  }
  if (south_zero)
    for (auto& [name, vs] : list.terms) {
      if (SouthZeroSign(name) == 0.0)
        throw Error(name +
                        " has no form in TPOINT's S=0 azimuth convention (the mirrored "
                        "azimuth turns a right Nasmyth into a left one)",
                    "write the term list in north_cw (without --tpoint_south_zero)");
      vs.first *= SouthZeroSign(name);
    }
  return list;
}

std::string FormatTpointTermList(const TpointTermList& list) {
  std::string out = list.caption.empty() ? std::string("eocal fit") : list.caption;
  if (list.south_zero) out += kSouthZeroMarker;
  out += "\n";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "T%5d%9.4f%9.3f%9.4f\n", list.num_observations,
                list.sky_rms_arcsec, 0.0, 0.0);
  out += buf;
  for (size_t k = 0; k < list.terms.size(); ++k) {
    const auto& [name, vs] = list.terms[k];
    const char mark = list.MarkOf(k);
    const char* prefix = mark == '&' ? "& " : mark == '=' ? " =" : "  ";
    if (mark == '=')
      std::snprintf(buf, sizeof(buf), "%s%-8s%+10.4f\n", prefix, name.c_str(), vs.first);
    else
      std::snprintf(buf, sizeof(buf), "%s%-8s%+10.4f%12.5f\n", prefix, name.c_str(), vs.first,
                    vs.second);
    out += buf;
  }
  return out + "END\n";
}

TpointTermList ParseTpointTermList(std::string_view text, const std::string& source) {
  TpointTermList list;
  int line_no = 0;
  bool have_caption = false, have_t = false, ended = false;
  internal::CsvLexer lexer(source);
  internal::ContentLines lines(internal::StripBom(text), lexer, 4096, "!#",
                               "a TPOINT term list line");
  std::string_view line;
  while (!ended && lines.Next(&line, &line_no)) {
    const std::vector<Token> tokens = Tokens(line);
    if (!have_caption) {
      list.caption = std::string(line);
      have_caption = true;
      continue;
    }
    if (tokens.empty()) continue;
    if (tokens[0].text == "END") {
      ended = true;
      break;
    }
    if (!have_t) {
      double n = 0, rms = 0;
      if (tokens.size() < 3 || tokens[0].text != "T" || !ToNumber(tokens[1].text, &n) ||
          !ToNumber(tokens[2].text, &rms))
        throw Error(SourceLocation{source, line_no, tokens[0].column},
                    "expected the 'T  N  SKY_RMS ...' line of a TPOINT term list",
                    "a calibration is a JSON written by `eocal calibrate --output` or a TPOINT "
                    "term list written by its --tpoint_output (docs/formats.md)");
      list.num_observations = static_cast<int>(n);
      list.sky_rms_arcsec = rms;
      have_t = true;
      continue;
    }
    // TPOINT's prefixes: '&' a term its automatic fit (fauto) chose, '=' one held at its value
    // ("& HASA2", "&HASA2", " =IE", "= IE").
    std::vector<Token> rest = tokens;
    char mark = ' ';
    if (rest[0].text[0] == '&' || rest[0].text[0] == '=') {
      mark = rest[0].text[0];
      if (rest[0].text.size() == 1) {
        rest.erase(rest.begin());
      } else {
        rest[0].text.remove_prefix(1);
        ++rest[0].column;
      }
    }
    double value = 0, sigma = 0;
    if (rest.size() < 2 || !ToNumber(rest[1].text, &value))
      throw Error(SourceLocation{source, line_no, rest.size() > 1 ? rest[1].column : 1},
                  "expected '[&|=]TERM VALUE [SIGMA]' (arcsec)");
    if (rest.size() > 2 && !ToNumber(rest[2].text, &sigma))
      throw Error(SourceLocation{source, line_no, rest[2].column}, "the sigma is not a number");
    const std::string name(rest[0].text);
    if (FindIndexOrTilt(name) == nullptr && FindTerm(name) < 0)
      throw Error(
          SourceLocation{source, line_no, rest[0].column},
          "term '" + internal::Printable(name) + "' is not supported: " + UnknownTermText(name),
          "supported: IA IE AN AW, " + TermNamesText());
    list.terms.push_back({name, {value, sigma}});
    list.marks.push_back(mark);
  }
  if (!have_t || !ended)
    throw Error(SourceLocation{source, line_no, 0},
                "incomplete TPOINT term list (no 'T' line or no END)");
  const size_t marker = list.caption.rfind(kSouthZeroMarker);
  if (marker != std::string::npos &&
      marker + std::strlen(kSouthZeroMarker) == list.caption.size()) {
    list.south_zero = true;
    list.caption.resize(marker);
  }
  return list;
}

Calibration CalibrationFromTermList(const TpointTermList& list, const std::string& source) {
  TpointIndexAndTilt t;
  Calibration fitted;  // holds the terms' values
  for (const auto& [name, vs] : list.terms) {
    if (list.south_zero && SouthZeroSign(name) == 0.0)
      throw Error(SourceLocation{source, 0, 0},
                  "term '" + name + "' in a term list of the S=0 azimuth convention",
                  "NRX and NRY have no S=0 form (docs/terms.md): give a north_cw term list");
    const double v = list.south_zero ? SouthZeroSign(name) * vs.first : vs.first;
    const int term = FindTerm(name);
    // IA, IE, AN, AW are angles up to a turn; the terms have their own bounds.
    const ParameterInfo& info = term >= 0 ? InfoOfTerm(term) : kIndexOrTiltInfo;
    const double bound = info.max_abs;
    if (!IsPlausibleValue(info, v) || !(vs.second >= 0.0))
      throw Error(SourceLocation{source, 0, 0},
                  "term '" + name + "' = " + std::to_string(v) +
                      " is implausible (|value| <= " + std::to_string(bound) + ", sigma >= 0)",
                  "give a term list written by `eocal calibrate --tpoint_output` or TPOINT");
    if (const IndexOrTilt* e = FindIndexOrTilt(name)) {
      t.*(e->field) = v;
    } else if (term >= 0) {
      fitted.SetTermValue(term, v);
    } else {
      throw Error(SourceLocation{source, 0, 0}, "term '" + name + "' is not supported",
                  "supported: IA IE AN AW, " + TermNamesText());
    }
  }
  Calibration c = CalibrationFromTpoint(t, fitted.terms);
  c.range_terms = fitted.range_terms;
  c.first_order = fitted.first_order;
  return c;
}

CalibrationRecord RecordFromTermList(const TpointTermList& list, const std::string& source) {
  CalibrationRecord r;
  r.method = "tpoint";
  r.calibration = CalibrationFromTermList(list, source);
  r.num_observations = list.num_observations;
  r.sky_rms_arcsec = list.sky_rms_arcsec;
  ParameterMatrix cov = ParameterMatrix::Zero();
  bool any_sigma = false;
  for (size_t k = 0; k < list.terms.size(); ++k)
    r.tpoint_order.push_back({list.terms[k].first, list.MarkOf(k)});
  for (const auto& [name, vs] : list.terms) {
    if (const IndexOrTilt* e = FindIndexOrTilt(name); e != nullptr && vs.second > 0.0) {
      cov(e->parameter, e->parameter) = std::pow(vs.second / 3600.0, 2);
      any_sigma = true;
    }
    const int term = FindTerm(name);
    if (term < 0) continue;
    TermEstimate e;
    e.term = term;
    e.spelling = name;
    e.value = r.calibration.TermValue(term);
    if (vs.second > 0.0)
      e.sigma.value = vs.second;
    else
      e.sigma.reason = "no sigma in the term list";
    r.terms.push_back(e);
  }
  if (any_sigma) r.covariance = cov;
  return r;
}

bool LooksLikeTpoint(std::string_view text) {
  size_t pos = 0;
  int content_lines = 0;
  while (pos < text.size() && content_lines < 4) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.remove_suffix(1);
    if (line.empty() || line[0] == '#' || line[0] == '!') continue;
    if (line[0] == ':' || line == "END") return true;
    ++content_lines;
    if (line.find("gimbal_az_deg") != std::string_view::npos) return false;
  }
  return false;
}

namespace {

bool IsInteger(std::string_view s) {
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) s.remove_prefix(1);
  return !s.empty() && s.find_first_not_of("0123456789") == std::string_view::npos;
}

// The latitude of TPOINT's run-parameter line, which starts with it as integer degrees, integer
// minutes and seconds (e.g. "+31 41 19.6 2021 8 21 ..."). A line that does not (a star line: the
// file has no run-parameter line) is an error: reading it as one would lose a star.
double LatitudeOfRunParameters(const std::vector<Token>& tokens, int line_no,
                               const internal::CsvLexer& lexer) {
  double d = 0, m = -1, s = -1;
  const bool ok = tokens.size() >= 3 && IsInteger(tokens[0].text) && IsInteger(tokens[1].text) &&
                  ToNumber(tokens[0].text, &d) && ToNumber(tokens[1].text, &m) &&
                  ToNumber(tokens[2].text, &s) && std::abs(d) <= 90 && m >= 0 && m < 60 && s >= 0 &&
                  s < 60;
  if (!ok)
    lexer.Fail(line_no, tokens[0].column,
               "expected TPOINT's run-parameter line (the latitude as degrees minutes seconds, "
               "e.g. '+31 41 19.6 ...') after the caption",
               "add the run-parameter line; without it the first star would be lost");
  const bool negative = tokens[0].text[0] == '-';
  return (negative ? -1 : 1) * (std::abs(d) + m / 60 + s / 3600);
}

// The id of a star line: the last word of its comment, else "L" and its line number.
std::string StarId(std::string_view line, int line_no) {
  const size_t semicolon = line.find(';');
  if (semicolon != std::string_view::npos) {
    const std::vector<Token> comment = Tokens(line.substr(semicolon + 1));
    if (!comment.empty() && !comment.back().text.empty()) return std::string(comment.back().text);
  }
  return "L" + std::to_string(line_no);
}

// The star number of a star line: the [NNNN] of its comment, or 0.
int StarNumber(std::string_view line) {
  const size_t semicolon = line.find(';');
  if (semicolon == std::string_view::npos) return 0;
  for (const Token& t : Tokens(line.substr(semicolon + 1))) {
    const std::string_view w = t.text;
    if (w.size() < 3 || w.front() != '[' || w.back() != ']') continue;
    int n = 0;
    for (char c : w.substr(1, w.size() - 2)) {
      if (c < '0' || c > '9' || n > 1000000) return 0;
      n = n * 10 + (c - '0');
    }
    return n;
  }
  return 0;
}

// One star line `A_obs E_obs A_raw E_raw [...]` (its tokens before the comment) as an observation
// (north_cw).
Observation StarOfLine(const std::vector<Token>& tokens, int line_no,
                       const internal::CsvLexer& lexer, const TpointReadOptions& options) {
  if (tokens.size() < 4)
    lexer.Fail(
        line_no, tokens.back().column,
        "expected 4 numbers (A_obs E_obs A_raw E_raw), found " + std::to_string(tokens.size()),
        "each star line is: observed azimuth, elevation, encoder azimuth, elevation "
        "(degrees)");
  double v[4];
  for (int k = 0; k < 4; ++k)
    if (!ToNumber(tokens[k].text, &v[k]))
      lexer.Fail(line_no, tokens[k].column,
                 "'" + internal::Printable(tokens[k].text) + "' is not a finite number");
  // An encoder elevation above 90 deg is a face II (plunged) reading.
  if (v[1] < limits::kMinElevationDeg || v[1] > limits::kMaxElevationDeg)
    lexer.Fail(line_no, tokens[1].column, "observed elevation outside [-90, 90] deg");
  if (v[3] < limits::kMinElevationDeg || v[3] > limits::kMaxFace2ElevationDeg)
    lexer.Fail(line_no, tokens[3].column, "encoder elevation outside [-90, 270] deg");
  for (int k : {0, 2}) {
    if (std::abs(v[k]) > limits::kMaxAbsAzimuthDeg)
      lexer.Fail(line_no, tokens[k].column, "azimuth outside [-360, 360] deg");
    if (options.south_zero_azimuth) v[k] = 180.0 - v[k];
    v[k] = WrapDeg360(v[k]);
  }
  Observation o;
  o.gimbal_az_deg = v[2];
  o.gimbal_el_deg = v[3];
  o.face = v[3] > 90.0 ? 2 : 1;
  o.target_in_local = UnitVectorFromAzEl(v[0], v[1], AzimuthConvention::kNorthClockwise);
  o.reference_is_direction = true;
  o.source_line = line_no;
  return o;
}

}  // namespace

TpointData ParseTpointIndat(std::string_view text, const std::string& source,
                            const TpointReadOptions& options) {
  TpointData data;
  data.observations.convention = AzimuthConvention::kNorthClockwise;
  data.observations.source_name = source;
  internal::CsvLexer lexer(source);
  internal::ContentLines lines(internal::StripBom(text), lexer, 4096, "!#", "a TPOINT line");
  bool have_caption = false, have_run_parameters = false;
  int line_no = 0;
  std::string_view line;
  while (lines.Next(&line, &line_no)) {
    const std::vector<Token> tokens = Tokens(line.substr(0, line.find(';')));
    if (tokens.empty()) continue;
    if (!have_caption) {
      data.caption = std::string(line);
      have_caption = true;
    } else if (tokens[0].text[0] == ':') {  // option record (": ALTAZ", ":ROTNL")
      const std::string_view option =
          tokens[0].text.size() > 1 ? tokens[0].text.substr(1)
                                    : (tokens.size() > 1 ? tokens[1].text : std::string_view());
      if (option == "ROTNL") data.observations.left_nasmyth = true;
      continue;
    } else if (tokens[0].text == "END") {
      break;
    } else if (!have_run_parameters) {
      have_run_parameters = true;
      data.latitude_deg = LatitudeOfRunParameters(tokens, line_no, lexer);
    } else {
      data.observations.Add(StarOfLine(tokens, line_no, lexer, options), StarId(line, line_no));
      data.star_numbers.push_back(StarNumber(line));
    }
  }
  if (data.observations.observations.empty())
    throw Error(
        SourceLocation{source, line_no, 0}, "no star lines in the TPOINT file",
        "after the caption and the run-parameter line, one line per star: A_obs E_obs A_raw E_raw");
  data.observations.validated = true;  // every field was checked against limits:: as it was read
  return data;
}

TpointData ReadTpointIndat(const std::string& path, const TpointReadOptions& options) {
  return ParseTpointIndat(ReadFileToString(path), path, options);
}

}  // namespace eocal
