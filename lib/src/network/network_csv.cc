// The network's files (network_csv.h).
#include "eocal/network_csv.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "eocal/calibration_json.h"
#include "eocal/geodetic.h"
#include "eocal/output_files.h"
#include "io/csv_lexer.h"
#include "io/csv_table.h"
#include "io/file_text.h"
#include "io/json_values.h"
#include "network/network_internal.h"

namespace eocal {
namespace {

using internal::Field;

// One CSV file read row by row, its columns by name: every header column must be one of
// `known`, each of `required` present.
class Table {
 public:
  Table(NetworkCsv input, const std::vector<const char*>& known,
        std::initializer_list<const char*> required, const char* hint)
      : path_(std::move(input.name)), text_(std::move(input.text)), lexer_(path_) {
    lines_.emplace(internal::StripBom(text_), lexer_, size_t{1} << 16, "#", "a line");
    std::vector<Field> fields;
    header_ = internal::ReadCsvHeader(&*lines_, &lexer_, &fields, hint);
    for (int k = 0; k < header_.size(); ++k) {
      bool ok = false;
      for (const char* name : known) ok = ok || header_.names[k] == name;
      if (!ok) {
        std::string list;
        for (const char* name : known) list += std::string(list.empty() ? "" : ", ") + name;
        lexer_.Fail(header_.line, fields[k].column, "unknown column '" + header_.names[k] + "'",
                    std::string("the columns of this file are ") + list);
      }
    }
    header_.Require(required, lexer_, hint);
    for (const Field& f : fields) header_columns_.push_back(f.column);
  }

  bool Next() {
    std::string_view line;
    if (!lines_->Next(&line, &line_)) return false;
    lexer_.Split(line, line_, &fields_);
    header_.CheckFieldCount(fields_, line, line_, lexer_, "one value per header column");
    return true;
  }
  // The cell of column `name` on this row, or null when the column is absent or the cell empty.
  const Field* Cell(const char* name) const {
    const int k = header_.Find(name);
    return k < 0 || fields_[k].text.empty() ? nullptr : &fields_[k];
  }
  std::optional<double> Number(const char* name) const {
    const Field* f = Cell(name);
    if (f == nullptr) return std::nullopt;
    return lexer_.Number(*f, line_, name);
  }
  double Required(const char* name) const {
    const std::optional<double> v = Number(name);
    if (!v) Fail(name, std::string("column '") + name + "' is empty", "this value is required");
    return *v;
  }
  std::string Text(const char* name) const {
    const Field* f = Cell(name);
    return f ? std::string(f->text) : std::string();
  }
  [[noreturn]] void Fail(const char* name, const std::string& what, const std::string& hint) const {
    const Field* f = Cell(name);
    lexer_.Fail(line_, f ? f->column : 1, what, hint);
  }
  // An error of the header's column `name` (present).
  [[noreturn]] void FailHeader(const char* name, const std::string& what,
                               const std::string& hint) const {
    const int k = header_.Find(name);
    lexer_.Fail(header_.line, k < 0 ? 1 : header_columns_[k], what, hint);
  }
  bool Has(const char* name) const { return header_.Has(name); }
  int line() const { return line_; }

 private:
  std::string path_, text_;
  internal::CsvLexer lexer_;
  std::optional<internal::ContentLines> lines_;
  internal::CsvHeader header_;
  std::vector<Field> fields_;
  std::vector<int> header_columns_;
  int line_ = 0;
};

// A row's position in the site frame: e_m, n_m, u_m, or lat_deg, lon_deg, h_m (WGS84, with the
// site); false when every cell of the form is empty (allowed when `may_be_empty`).
bool PositionOf(const Table& t, const LocalGeodeticFrame* site, bool may_be_empty,
                Eigen::Vector3d* out) {
  const bool geodetic = t.Has("lat_deg") || t.Has("lon_deg") || t.Has("h_m");
  if (geodetic && (t.Has("e_m") || t.Has("n_m") || t.Has("u_m")))
    t.Fail("lat_deg", "both e_m,n_m,u_m and lat_deg,lon_deg,h_m columns", "give one form");
  if (geodetic && site == nullptr)
    t.Fail("lat_deg", "WGS84 positions need the site",
           "give the frame's origin: --site=LAT,LON,H (adjust), --station=LAT,LON,H "
           "(calibrate)");
  const char* names[3] = {"e_m", "n_m", "u_m"};
  if (geodetic) names[0] = "lat_deg", names[1] = "lon_deg", names[2] = "h_m";
  const int given = !!t.Cell(names[0]) + !!t.Cell(names[1]) + !!t.Cell(names[2]);
  if (given == 0 && may_be_empty) return false;
  if (given != 3)
    t.Fail(names[0], "give all three coordinates" + std::string(may_be_empty ? " or none" : ""),
           may_be_empty ? "empty coordinates: an unknown target" : "the position is required");
  const double a = t.Required(names[0]), b = t.Required(names[1]), c = t.Required(names[2]);
  if (!geodetic) {
    *out = {a, b, c};
    return true;
  }
  GeodeticPosition g{a, b, c};
  try {
    ValidateGeodeticPosition(g, "the position");
  } catch (const Error& e) {
    t.Fail(names[0], e.message(), e.hint());
  }
  *out = site->LocalFromGeodetic(g);
  return true;
}

// The rotation of the site frame into the East-North-Up frame at `nominal` (site frame): the
// map between two such frames is a rotation and a shift, its columns the images of the axes.
Eigen::Matrix3d LocalFromSite(const LocalGeodeticFrame& site, const Eigen::Vector3d& nominal) {
  const LocalGeodeticFrame local(site.GeodeticFromLocal(nominal));
  const double step = 100.0;
  Eigen::Matrix3d m;
  const Eigen::Vector3d origin = local.LocalFromGeodetic(site.GeodeticFromLocal(nominal));
  for (int k = 0; k < 3; ++k)
    m.col(k) = (local.LocalFromGeodetic(
                    site.GeodeticFromLocal(nominal + step * Eigen::Vector3d::Unit(k))) -
                origin) /
               step;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();  // the nearest rotation (rounding)
}

// The tracker's `terms` column: a term list as calibrate's --terms (CA NPAE TF TX RC RS here,
// separated by commas or spaces; a comma needs the field quoted).
void TrackerTerms(Table* t, NetworkTracker* k) {
  // Spaces separate names as commas do ("CA NPAE RC", "CA, NPAE"): --terms' list of them.
  std::string list = t->Text("terms");
  std::replace(list.begin(), list.end(), ',', ' ');
  std::istringstream words(list);
  std::string name, names;
  while (words >> name) names += (names.empty() ? "" : ",") + name;
  std::string error;
  if (!ParseTermList(names, &k->terms, &error))
    t->Fail("terms", error.c_str(), "list terms as --terms does: CA NPAE TF TX RC RS");
  const std::string problem = NetworkTermsProblem(k->terms, k->convention);
  if (!problem.empty())
    t->Fail("terms", problem.c_str(),
            "fit the rigorous terms CA NPAE TF TX RC RS (the axis terms with azimuth north_cw)");
}

std::vector<NetworkTracker> ReadTrackers(NetworkCsv input, const LocalGeodeticFrame* site) {
  Table t(std::move(input),
          {"tracker", "e_m", "n_m", "u_m", "azimuth", "sigma_arcsec", "sigma_range_m", "lat_deg",
           "lon_deg", "h_m", "terms"},
          {"tracker"}, "the header is tracker,e_m,n_m,u_m[,azimuth,...]");
  std::vector<NetworkTracker> trackers;
  std::set<std::string> names;
  while (t.Next()) {
    NetworkTracker k;
    k.name = t.Text("tracker");
    if (k.name.empty() || !names.insert(k.name).second)
      t.Fail("tracker", "a tracker needs a name of its own", "name each tracker once");
    PositionOf(t, site, false, &k.nominal_in_site);
    if (site != nullptr) k.local_from_site = LocalFromSite(*site, k.nominal_in_site);
    const std::string azimuth = t.Text("azimuth");
    if (!azimuth.empty() && !ParseAzimuthConvention(azimuth, &k.convention))
      t.Fail("azimuth", "azimuth must be north_cw or x_ccw", "or leave it empty (north_cw)");
    TrackerTerms(&t, &k);
    k.sigma_arcsec = t.Number("sigma_arcsec").value_or(k.sigma_arcsec);
    k.sigma_range = t.Number("sigma_range_m").value_or(k.sigma_range);
    if (!(k.sigma_arcsec > 0.0) || !(k.sigma_range > 0.0))
      t.Fail("sigma_arcsec", "sigmas must be > 0", "a priori sigmas of a reading");
    trackers.push_back(k);
  }
  return trackers;
}

// A target's survey sigmas: sigma_m, or sigma_h_m and sigma_v_m (both > 0, or both 0 for an
// exact target); none for an unknown one.
void TargetSigmas(const Table& t, NetworkTarget* x) {
  const bool split = t.Has("sigma_h_m");
  const char* column = split ? "sigma_h_m" : "sigma_m";
  x->sigma = t.Number(column).value_or(0.0);
  if (!(x->sigma >= 0.0) || (!x->known && x->sigma != 0.0))
    t.Fail(column, std::string(column) + " is >= 0, for a known target",
           "leave it empty for an unknown target (or 0 for an exact one)");
  if (!split) return;
  x->sigma_vertical = t.Number("sigma_v_m").value_or(0.0);
  if (!(x->sigma_vertical >= 0.0) || (!x->known && x->sigma_vertical != 0.0) ||
      ((x->sigma > 0.0) != (x->sigma_vertical > 0.0)))
    t.Fail("sigma_v_m", "sigma_v_m is > 0 with sigma_h_m > 0, for a known target",
           "give both sigmas (or both 0 for an exact target); leave them empty for an unknown one");
}

// The targets; *geodetic (when not null): whether their positions are lat_deg, lon_deg, h_m.
std::vector<NetworkTarget> ReadTargets(NetworkCsv input, const LocalGeodeticFrame* site,
                                       bool* geodetic = nullptr) {
  Table t(
      std::move(input),
      {"id", "e_m", "n_m", "u_m", "sigma_m", "lat_deg", "lon_deg", "h_m", "sigma_h_m", "sigma_v_m"},
      {"id"},
      "the header is id,e_m,n_m,u_m[,sigma_m or sigma_h_m,sigma_v_m] (or lat_deg,lon_deg,h_m "
      "with --site)");
  std::vector<NetworkTarget> targets;
  std::set<std::string> ids;
  if (geodetic != nullptr) *geodetic = t.Has("lat_deg") || t.Has("lon_deg") || t.Has("h_m");
  if (t.Has("sigma_m") && (t.Has("sigma_h_m") || t.Has("sigma_v_m")))
    t.FailHeader(t.Has("sigma_h_m") ? "sigma_h_m" : "sigma_v_m",
                 "both sigma_m and sigma_h_m,sigma_v_m columns",
                 "give one form: sigma_m per axis, or sigma_h_m and sigma_v_m");
  if (t.Has("sigma_h_m") != t.Has("sigma_v_m"))
    t.FailHeader(t.Has("sigma_h_m") ? "sigma_h_m" : "sigma_v_m",
                 "sigma_h_m and sigma_v_m go together", "give both columns, or sigma_m");
  while (t.Next()) {
    NetworkTarget x;
    x.id = t.Text("id");
    if (x.id.empty() || !ids.insert(x.id).second)
      t.Fail("id", "a target needs an id of its own", "name each target once");
    x.known = PositionOf(t, site, true, &x.surveyed_in_site);
    TargetSigmas(t, &x);
    targets.push_back(x);
  }
  return targets;
}

template <typename T, typename F>
int IndexOf(const std::vector<T>& v, const std::string& name, F key) {
  for (size_t i = 0; i < v.size(); ++i)
    if (key(v[i]) == name) return static_cast<int>(i);
  return -1;
}

// A row's face: 1 (an empty cell too) or 2.
int FaceOf(const Table& t) {
  const double face = t.Number("face").value_or(1.0);
  if (face != 1.0 && face != 2.0) t.Fail("face", "face is 1 or 2", "leave it empty for face 1");
  return static_cast<int>(face);
}

// The tracker of a row of one tracker's readings (ReadSurveyWithTargets()): an optional tracker
// column names it, once for every row.
int SurveyTrackerOf(const Table& t, Network* network, bool* named) {
  if (!t.Has("tracker")) return 0;
  const std::string name = t.Text("tracker");
  if (name.empty()) t.Fail("tracker", "the tracker is empty", "name it, or drop the column");
  if (!*named) {
    network->trackers[0].name = name;
    *named = true;
  } else if (name != network->trackers[0].name) {
    t.Fail("tracker",
           "a second tracker '" + name + "' (the first rows are '" + network->trackers[0].name +
               "'): a calibration is of one tracker",
           "keep one tracker's rows, or adjust the trackers together with `eocal adjust`");
  }
  return 0;
}

// The readings into `network`: of its trackers (`one_tracker`: of its one tracker, the tracker
// column optional).
void ReadObservationsInto(NetworkCsv input, Network* network, bool one_tracker = false) {
  Table t(
      std::move(input),
      {"tracker", "id", "gimbal_az_deg", "gimbal_el_deg", "gimbal_range_m", "weight", "face"},
      one_tracker
          ? std::initializer_list<const char*>{"id", "gimbal_az_deg", "gimbal_el_deg"}
          : std::initializer_list<const char*>{"tracker", "id", "gimbal_az_deg", "gimbal_el_deg"},
      one_tracker
          ? "the header is id,gimbal_az_deg,gimbal_el_deg[,gimbal_range_m,weight,face] (the "
            "references are in the targets file)"
          : "the header is tracker,id,gimbal_az_deg,gimbal_el_deg[,gimbal_range_m,weight,face]");
  bool named = false;
  while (t.Next()) {
    NetworkObservation o;
    o.source_line = t.line();
    o.tracker = one_tracker ? SurveyTrackerOf(t, network, &named)
                            : IndexOf(network->trackers, t.Text("tracker"),
                                      [](const NetworkTracker& k) { return k.name; });
    if (o.tracker < 0)
      t.Fail("tracker", "tracker '" + t.Text("tracker") + "' is not in the trackers file",
             "add it there, or fix the name");
    o.target = IndexOf(network->targets, t.Text("id"), [](const NetworkTarget& x) { return x.id; });
    if (o.target < 0)
      t.Fail("id", "target '" + t.Text("id") + "' is not in the targets file",
             "add it there (empty coordinates for an unknown target)");
    o.face = FaceOf(t);
    o.gimbal_az_deg = t.Required("gimbal_az_deg");
    o.gimbal_el_deg = t.Required("gimbal_el_deg");
    o.gimbal_range = t.Number("gimbal_range_m").value_or(std::nan(""));
    o.weight = t.Number("weight").value_or(1.0);
    const internal::ReadingProblem problem = internal::CheckReadingValues(
        o.gimbal_az_deg, o.gimbal_el_deg, o.gimbal_range, o.weight, o.face);
    if (problem.column != nullptr) t.Fail(problem.column, problem.what, problem.hint);
    network->observations.push_back(o);
  }
}

}  // namespace

Network ReadNetwork(NetworkCsv observations, NetworkCsv targets, NetworkCsv trackers,
                    const std::optional<GeodeticPosition>& site) {
  Network network;
  network.source_name = observations.name;
  std::optional<LocalGeodeticFrame> frame;
  if (site) frame.emplace(*site);
  network.trackers = ReadTrackers(std::move(trackers), frame ? &*frame : nullptr);
  network.targets = ReadTargets(std::move(targets), frame ? &*frame : nullptr);
  ReadObservationsInto(std::move(observations), &network);
  return network;
}

Network ReadSurveyWithTargets(NetworkCsv readings, NetworkCsv targets,
                              const NetworkTracker& tracker,
                              const std::optional<GeodeticPosition>& station) {
  Network network;
  network.source_name = readings.name;
  std::optional<LocalGeodeticFrame> frame;
  if (station) frame.emplace(*station);
  network.trackers = {tracker};
  network.trackers[0].nominal_in_site = Eigen::Vector3d::Zero();
  network.trackers[0].local_from_site = Eigen::Matrix3d::Identity();
  const std::string targets_name = targets.name;
  bool geodetic = false;
  network.targets = ReadTargets(std::move(targets), frame ? &*frame : nullptr, &geodetic);
  // The station places WGS84 targets in the local frame; it takes no effect on local ones.
  if (station && !geodetic)
    throw Error(targets_name +
                    ": the station takes no effect: the targets are in e_m, n_m, u_m "
                    "(the survey's local frame)",
                "drop the station, or give the targets as lat_deg, lon_deg, h_m");
  ReadObservationsInto(std::move(readings), &network, true);
  return network;
}

Network ReadNetwork(const std::string& observations_path, const std::string& targets_path,
                    const std::string& trackers_path, const std::optional<GeodeticPosition>& site) {
  return ReadNetwork(NetworkCsvFile(observations_path), NetworkCsvFile(targets_path),
                     NetworkCsvFile(trackers_path), site);
}

NetworkCsv NetworkCsvFile(const std::string& path) { return {path, ReadFileToString(path)}; }

namespace {

std::string Row(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Row(const char* format, ...) {
  char buf[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof(buf), format, args);
  va_end(args);
  return buf;
}

// The site's truth: each tracker's calibration and every target's true position.
std::string SiteTruthJson(const SimulatedSite& site) {
  std::string out = "{\n  \"format\": \"eocal-site-truth-1\",\n  \"trackers\": [";
  for (size_t k = 0; k < site.truth.size(); ++k) {
    CalibrationRecord record;
    record.method = "truth";
    record.calibration = site.truth[k];
    std::string json = FormatCalibrationJson(record);
    while (!json.empty() && json.back() == '\n') json.pop_back();
    out += std::string(k ? "," : "") + "\n    {\"tracker\": \"" + site.network.trackers[k].name +
           "\", \"calibration\": " + json + "}";
  }
  out += "\n  ],\n  \"targets\": [";
  char buf[256];
  for (size_t j = 0; j < site.true_targets.size(); ++j) {
    const Eigen::Vector3d& x = site.true_targets[j];
    std::snprintf(buf, sizeof(buf),
                  "%s\n    {\"id\": \"%s\", \"e_m\": %.6f, \"n_m\": %.6f, \"u_m\": %.6f}",
                  j ? "," : "", site.network.targets[j].id.c_str(), x.x(), x.y(), x.z());
    out += buf;
  }
  out += "\n  ],\n  \"outlier_lines\": [";
  const std::vector<int> lines = OutlierLines(site);
  for (size_t i = 0; i < lines.size(); ++i) out += (i ? ", " : "") + std::to_string(lines[i]);
  return out + "]\n}\n";
}

}  // namespace

std::vector<int> OutlierLines(const SimulatedSite& site) {
  std::vector<int> lines;
  for (size_t i = 0; i < site.is_outlier.size(); ++i)
    if (site.is_outlier[i]) lines.push_back(static_cast<int>(i) + 2);
  return lines;
}

std::vector<std::pair<std::string, std::string>> WriteSimulatedSite(const SimulatedSite& site,
                                                                    const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw Error(dir + ": cannot create the directory: " + error.message());
  const std::pair<const char*, std::string> files[] = {
      {"observations.csv", FormatNetworkObservationsCsv(site.network)},
      {"targets.csv", FormatNetworkTargetsCsv(site.network)},
      {"trackers.csv", FormatNetworkTrackersCsv(site.network)},
      {"truth.json", SiteTruthJson(site)}};
  OutputFiles outputs;
  std::vector<std::pair<std::string, std::string>> paths;
  for (const auto& [name, text] : files) {
    paths.emplace_back(name, dir + "/" + name);
    outputs.AddOutput(name, paths.back().second);
  }
  outputs.Check();
  for (const auto& [name, text] : files) outputs.Stage(name, text);
  outputs.Commit();
  return paths;
}

std::string FormatNetworkObservationsCsv(const Network& network) {
  bool face2 = false;  // the face column only when a reading needs it
  for (const NetworkObservation& o : network.observations) face2 = face2 || o.face == 2;
  std::string out = face2 ? "tracker,id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,weight,face\n"
                          : "tracker,id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,weight\n";
  for (const NetworkObservation& o : network.observations) {
    out += network.trackers[o.tracker].name + "," + network.targets[o.target].id;
    out += Row(",%.10f,%.10f,", o.gimbal_az_deg, o.gimbal_el_deg);
    if (std::isfinite(o.gimbal_range)) out += Row("%.6f", o.gimbal_range);
    out += Row(",%.10g", o.weight);
    out += face2 ? Row(",%d\n", o.face) : std::string("\n");
  }
  return out;
}

std::string FormatNetworkTargetsCsv(const Network& network) {
  bool split = false;
  for (const NetworkTarget& t : network.targets) split = split || t.sigma_vertical > 0.0;
  std::string out = split ? "id,e_m,n_m,u_m,sigma_h_m,sigma_v_m\n" : "id,e_m,n_m,u_m,sigma_m\n";
  for (const NetworkTarget& t : network.targets) {
    out += t.id;
    if (!t.known) {
      out += split ? ",,,,,\n" : ",,,,\n";
      continue;
    }
    out += Row(",%.6f,%.6f,%.6f,%.10g", t.surveyed_in_site.x(), t.surveyed_in_site.y(),
               t.surveyed_in_site.z(), t.sigma);
    out += split ? Row(",%.10g\n", t.SigmaInSite().z()) : std::string("\n");
  }
  return out;
}

std::string FormatNetworkTrackersCsv(const Network& network) {
  // The `terms` column when a tracker has terms, its names separated by spaces.
  const bool terms = internal::TrackerBlockSize(network) > kNumParameters;
  std::string out = "tracker,e_m,n_m,u_m,azimuth,sigma_arcsec,sigma_range_m";
  out += terms ? ",terms\n" : "\n";
  for (const NetworkTracker& k : network.trackers) {
    out += k.name + Row(",%.6f,%.6f,%.6f,%s,%.10g,%.10g", k.nominal_in_site.x(),
                        k.nominal_in_site.y(), k.nominal_in_site.z(),
                        AzimuthConventionName(k.convention), k.sigma_arcsec, k.sigma_range);
    if (terms) {
      out += ",";
      for (int t : k.terms) out += (out.back() == ',' ? "" : " ") + k.terms.Spelling(t);
    }
    out += "\n";
  }
  return out;
}

std::string FormatAdjustedTargetsCsv(const Network& network, const NetworkResult& result) {
  std::string out =
      "id,known,e_m,n_m,u_m,sigma_e_m,sigma_n_m,sigma_u_m,cov_en_m2,cov_eu_m2,cov_nu_m2,"
      "shift_e_m,shift_n_m,shift_u_m,w,redundancy,mis_surveyed,num_observations\n";
  for (size_t j = 0; j < result.targets.size(); ++j) {
    const NetworkTargetResult& r = result.targets[j];
    const NetworkTarget& t = network.targets[j];
    const Eigen::Matrix3d& c = r.covariance;
    out += t.id + (t.known ? ",1" : ",0");
    out += Row(",%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g", r.position_in_site.x(),
               r.position_in_site.y(), r.position_in_site.z(), std::sqrt(c(0, 0)),
               std::sqrt(c(1, 1)), std::sqrt(c(2, 2)), c(0, 1), c(0, 2), c(1, 2));
    if (t.known)
      out += Row(",%.6f,%.6f,%.6f", r.shift.x(), r.shift.y(), r.shift.z());
    else
      out += ",,,";
    out += std::isfinite(r.w) ? Row(",%.4f,%.4f", r.w, r.redundancy) : std::string(",,");
    out += internal::HasPrior(t) ? Row(",%d", r.mis_surveyed ? 1 : 0) : std::string(",");
    out += Row(",%d\n", r.num_observations);
  }
  return out;
}

std::string FormatReadingResidualsCsv(const Network& network, const NetworkResult& result) {
  std::string out =
      "tracker,id,az_residual_arcsec,el_residual_arcsec,range_residual_m,whitened_rms,w,"
      "redundancy,outlier,in_fit,mdb_arcsec,mdb_range_m,bnr\n";
  for (size_t i = 0; i < network.observations.size(); ++i) {
    const NetworkObservation& o = network.observations[i];
    out += network.trackers[o.tracker].name + "," + network.targets[o.target].id;
    const NetworkReadingResidual& r = result.readings[i];
    if (r.masked) {
      out += ",,,,,,,0,0,,,\n";
      continue;
    }
    out += Row(",%.4f,%.4f,", r.az_arcsec, r.el_arcsec);
    if (std::isfinite(r.range)) out += Row("%.6f", r.range);
    out += Row(",%.4f,", r.whitened_rms);
    if (std::isfinite(r.w))
      out += Row("%.4f,%.4f", r.w, r.redundancy);
    else
      out += ",";
    out += Row(",%d,%d,", r.outlier ? 1 : 0, r.in_fit ? 1 : 0);
    if (std::isfinite(r.mdb_arcsec)) out += Row("%.4f", r.mdb_arcsec);
    out += ",";
    if (std::isfinite(r.mdb_range)) out += Row("%.6f", r.mdb_range);
    out += ",";
    if (std::isfinite(r.bnr)) out += Row("%.4f", r.bnr);
    out += "\n";
  }
  return out;
}

std::string FormatNetworkJson(const Network& network, const NetworkResult& result) {
  using internal::Json;
  using internal::MatrixJson;
  Json j;
  j["format"] = "eocal-network-1";
  j["length_unit"] = network.length_unit;
  j["converged"] = result.converged;
  j["termination"] = result.termination;
  j["iterations"] = result.num_iterations;
  j["num_residuals"] = result.num_residuals;
  j["redundancy"] = result.redundancy;
  j["variance_factor"] = internal::Number(result.variance_factor);
  j["global_test"] = internal::GlobalTestJson(result.global_test);
  // The one critical value of the outlier classification, the readings' w-tests and the priors'.
  j["w_test"] = internal::WTestCriticalJson(result.w_test);
  j["w_test"]["computed"] = result.tests_computed;
  j["outlier_threshold"] = internal::Number(result.w_test.critical_value);
  j["robust_scale"] = internal::Number(result.robust_scale);
  j["num_outliers"] = result.num_outliers;
  j["num_outliers_kept"] = result.num_outliers_kept;
  j["num_mis_surveyed"] = result.num_mis_surveyed;
  j["residuals_look_non_normal"] = result.residuals_look_non_normal;
  j["warnings"] = result.warnings;
  Json trackers = Json::array();
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    const NetworkTracker& t = network.trackers[k];
    Json e =
        Json::parse(FormatCalibrationJson(TrackerRecord(network, result, static_cast<int>(k))));
    trackers.push_back(Json{
        {"tracker", t.name},
        {"nominal_in_site", {t.nominal_in_site.x(), t.nominal_in_site.y(), t.nominal_in_site.z()}},
        {"local_from_site", MatrixJson(t.local_from_site)},
        {"sigma_arcsec", t.sigma_arcsec},
        {"sigma_range_m", t.sigma_range},
        {"calibration", e}});
  }
  j["trackers"] = trackers;
  j["tracker_covariance"] = MatrixJson(result.tracker_covariance);
  j["tracker_covariance_names"] = TrackerParameterNames(network.trackers);
  Json targets = Json::array();
  for (size_t i = 0; i < result.targets.size(); ++i) {
    const NetworkTargetResult& r = result.targets[i];
    Json t{{"id", network.targets[i].id},
           {"known", network.targets[i].known},
           {"position_in_site",
            {r.position_in_site.x(), r.position_in_site.y(), r.position_in_site.z()}},
           {"covariance", MatrixJson(r.covariance)},
           {"num_observations", r.num_observations}};
    if (std::isfinite(r.w)) t["w"] = r.w, t["redundancy"] = r.redundancy;
    if (internal::HasPrior(network.targets[i]))
      t["mis_surveyed"] = r.mis_surveyed, t["prior_in_fit"] = r.prior_in_fit;
    targets.push_back(t);
  }
  j["targets"] = targets;
  return j.dump(2) + "\n";
}

NetworkCalibration ReadNetworkCalibration(const std::string& path) {
  const std::string text = ReadFileToString(path);
  NetworkCalibration n;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.value("format", "") != "eocal-network-1")
      throw Error(path + ": not a network JSON (\"format\": \"eocal-network-1\")",
                  "give the network.json that `eocal adjust` wrote");
    n.length_unit = j.value("length_unit", "m");
    for (const auto& t : j.at("trackers")) {
      NetworkTracker k;
      k.name = t.at("tracker").get<std::string>();
      const auto& p = t.at("nominal_in_site");
      k.nominal_in_site = {p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()};
      if (t.contains("local_from_site"))
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c)
            k.local_from_site(r, c) = t.at("local_from_site").at(r).at(c).get<double>();
      k.sigma_arcsec = t.at("sigma_arcsec").get<double>();
      k.sigma_range = t.at("sigma_range_m").get<double>();
      const CalibrationRecord record =
          ParseCalibrationJson(t.at("calibration").dump(), path + " (tracker " + k.name + ")");
      k.convention = record.calibration.convention;
      for (const TermEstimate& e : record.terms) k.terms.Set(e.term, true, e.spelling);
      n.trackers.push_back(k);
      n.calibrations.push_back(record.calibration);
    }
    const auto& c = j.at("tracker_covariance");
    n.tracker_covariance.resize(c.size(), c.size());
    for (size_t r = 0; r < c.size(); ++r)
      for (size_t k = 0; k < c.size(); ++k)
        n.tracker_covariance(r, k) = c.at(r).at(k).get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not a valid network JSON: " + e.what(),
                "give the network.json that `eocal adjust` wrote");
  }
  const int size = TrackerParameterOffset(n.trackers, static_cast<int>(n.trackers.size()));
  if (n.tracker_covariance.rows() != size)
    throw Error(path + ": the tracker covariance is not 7 per tracker and one per term",
                "write it again");
  return n;
}

std::string IntersectReadingsCsv(const NetworkCalibration& network, const std::string& path) {
  Table t(NetworkCsvFile(path),
          {"tracker", "id", "gimbal_az_deg", "gimbal_el_deg", "gimbal_range_m", "face"},
          {"tracker", "id", "gimbal_az_deg", "gimbal_el_deg"},
          "the header is tracker,id,gimbal_az_deg,gimbal_el_deg[,gimbal_range_m,face]");
  std::vector<std::string> ids;
  std::map<std::string, std::vector<NetworkReading>> groups;
  std::map<std::string, int> first_line;
  while (t.Next()) {
    NetworkReading r;
    r.tracker = network.TrackerIndex(t.Text("tracker"));
    if (r.tracker < 0)
      t.Fail("tracker", "tracker '" + t.Text("tracker") + "' is not in the network",
             "the network's trackers are those of its network.json");
    r.gimbal_az_deg = t.Required("gimbal_az_deg");
    r.gimbal_el_deg = t.Required("gimbal_el_deg");
    r.gimbal_range = t.Number("gimbal_range_m").value_or(std::nan(""));
    r.face = FaceOf(t);
    const internal::ReadingProblem problem =
        internal::CheckReadingValues(r.gimbal_az_deg, r.gimbal_el_deg, r.gimbal_range, 1.0, r.face);
    if (problem.column != nullptr) t.Fail(problem.column, problem.what, problem.hint);
    const std::string id = t.Text("id");
    if (id.empty()) t.Fail("id", "a reading needs the id of its target", "name the target");
    if (!groups.count(id)) ids.push_back(id), first_line[id] = t.line();
    groups[id].push_back(r);
  }
  std::string out =
      "id,e_m,n_m,u_m,sigma_e_m,sigma_n_m,sigma_u_m,cov_en_m2,cov_eu_m2,cov_nu_m2,num_readings,"
      "num_trackers,rms_sigmas\n";
  for (const std::string& id : ids) {
    Intersection i;
    try {
      i = IntersectReadings(network, groups[id]);
    } catch (const Error& e) {
      throw Error(SourceLocation{path, first_line[id], 0}, "target '" + id + "': " + e.message(),
                  e.hint());
    }
    const Eigen::Matrix3d& c = i.covariance;
    out += id + Row(",%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%d,%.3f\n",
                    i.position_in_site.x(), i.position_in_site.y(), i.position_in_site.z(),
                    std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), std::sqrt(c(2, 2)), c(0, 1), c(0, 2),
                    c(1, 2), i.num_readings, i.num_trackers, i.rms_whitened);
  }
  return out;
}

}  // namespace eocal
