#include "tdaher/plot/curves.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <utility>

namespace tdaher::plot {
namespace {

namespace fs = std::filesystem;

// The fields of one CSV line ("a,b,c"), a trailing '\r' dropped.
std::vector<std::string> split_fields(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string f; std::getline(in, f, ',');) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::optional<double> parse_number(const std::string& field) {
  if (field.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size()) return std::nullopt;
  return v;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

// The path without a trailing separator ("runs/a/seed0/" -> "runs/a/seed0").
fs::path trimmed(const std::string& input) {
  fs::path p = fs::path(input).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

// What makes runs one group: the config with seed and run identity set equal, or for a CSV its
// directory and seedless stem.
std::string group_key(const Run& run) {
  if (run.config) {
    config::RunConfig c = *run.config;
    c.seed = 0;
    c.dds.run.clear();
    c.dds.domain_id = 0;
    return "config:" + config::to_yaml(c);
  }
  const fs::path p = trimmed(run.input);
  return "csv:" + (p.parent_path() / seedless_stem(p.string())).string();
}

// A name for a run without a config difference to tell it by: its seedless stem, or its parent
// dir's when the name is only the seed ("runs/exp/reach_her/seed0" -> "reach_her").
std::string stem_label(const Run& run) {
  const fs::path p = trimmed(run.input);
  std::string stem = seedless_stem(p.string());
  if (stem.empty() && p.has_parent_path()) stem = seedless_stem(p.parent_path().string());
  return stem.empty() ? p.string() : stem;
}

bool ignored_in_labels(const std::string& key) { return key == "seed" || key == "dds.run" || key == "dds.domain_id"; }

// "k=v k2=v2" for the keys whose values differ between the config groups; empty for groups
// without a config or when only one config group exists.
std::vector<std::string> config_difference_labels(const std::vector<Run>& runs, const std::vector<Group>& groups) {
  std::vector<std::optional<std::vector<std::pair<std::string, std::string>>>> values;
  std::map<std::string, std::set<std::string>> seen;  // key -> its values over the config groups
  for (const Group& g : groups) {
    const Run& first = runs[g.members.front()];
    if (!first.config) {
      values.emplace_back();
      continue;
    }
    values.push_back(config::field_values(*first.config));
    for (const auto& [k, v] : *values.back()) seen[k].insert(v);
  }
  std::vector<std::string> labels;
  for (const auto& fields : values) {
    std::vector<std::string> parts;
    if (fields) {
      for (const auto& [k, v] : *fields) {
        if (!ignored_in_labels(k) && seen[k].size() > 1) parts.push_back(k + "=" + v);
      }
    }
    labels.push_back(join(parts, " "));
  }
  return labels;
}

// Every seed has column `name`. A seed that lacks it while another of the group has it is a
// mismatch; other columns may differ (progress.csv gained columns over time).
void require_column(const std::vector<const Table*>& seeds, const std::string& name) {
  const auto has = [&](const Table* t) { return t->has(name); };
  const auto with = std::find_if(seeds.begin(), seeds.end(), has);
  const auto without = std::find_if_not(seeds.begin(), seeds.end(), has);
  if (without == seeds.end()) return;
  if (with == seeds.end()) (*without)->column(name);  // throws: no column, the available ones
  throw PlotError((*without)->source + ": no column '" + name + "', which " + (*with)->source +
                  " of the same group (same config or file name but for the seed) has; available: " +
                  join((*without)->names, ", "));
}

}  // namespace

bool Table::has(const std::string& name) const { return std::find(names.begin(), names.end(), name) != names.end(); }

const std::vector<double>& Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return columns[i];
  }
  throw PlotError(source + ": no column '" + name + "'; available: " + join(names, ", "));
}

Table parse_csv(const std::string& text, const std::string& source) {
  Table t;
  t.source = source;
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || split_fields(line).empty()) {
    throw PlotError(source + ": empty file (no header line)");
  }
  t.names = split_fields(line);
  t.columns.resize(t.names.size());
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> fields = split_fields(line);
    if (fields.size() != t.names.size()) {
      throw PlotError(source + ": line " + std::to_string(line_no) + " has " + std::to_string(fields.size()) +
                      " fields, the header " + std::to_string(t.names.size()));
    }
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::optional<double> v = parse_number(fields[i]);
      if (!v) {
        throw PlotError(source + ": line " + std::to_string(line_no) + ", column '" + t.names[i] + "': '" + fields[i] +
                        "' is not a number");
      }
      t.columns[i].push_back(*v);
    }
  }
  if (t.rows() == 0) throw PlotError(source + ": no rows (header only)");
  return t;
}

Table read_csv(const std::string& path) {
  if (!fs::is_regular_file(path)) throw PlotError(path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PlotError(path + ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_csv(text.str(), path);
}

Run load_run(const std::string& input) {
  Run run;
  run.input = input;
  if (fs::is_directory(input)) {
    const fs::path csv = fs::path(input) / "progress.csv";
    const fs::path yaml = fs::path(input) / "config.yaml";
    if (!fs::exists(csv)) throw PlotError(input + ": not a run dir (" + csv.string() + " is missing)");
    if (!fs::exists(yaml)) throw PlotError(input + ": not a run dir (" + yaml.string() + " is missing)");
    try {
      run.config = config::load(yaml.string());
    } catch (const config::ConfigError& e) {
      throw PlotError(yaml.string() + ": " + e.what());
    }
    run.table = read_csv(csv.string());
    return run;
  }
  if (!fs::exists(input)) throw PlotError(input + ": no such file or directory");
  run.table = read_csv(input);
  return run;
}

std::string seedless_stem(const std::string& path) {
  const fs::path p = trimmed(path);
  const std::string stem = p.extension() == ".csv" ? p.stem().string() : p.filename().string();
  std::string out = std::regex_replace(stem, std::regex("[_-]?seed[0-9]+"), "");
  const auto not_sep = [](char c) { return c != '_' && c != '-'; };
  out.erase(out.begin(), std::find_if(out.begin(), out.end(), not_sep));
  return out;
}

std::vector<Group> group_runs(const std::vector<Run>& runs, const std::vector<std::string>& labels) {
  std::vector<Group> groups;
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string key = group_key(runs[i]);
    const auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      keys.push_back(key);
      groups.push_back({"", {i}});
    } else {
      groups[static_cast<std::size_t>(it - keys.begin())].members.push_back(i);
    }
  }
  if (!labels.empty() && labels.size() != groups.size()) {
    throw PlotError("--label: " + std::to_string(labels.size()) + " labels for " + std::to_string(groups.size()) +
                    " groups (one per group, in the order of their first run)");
  }
  const std::vector<std::string> differences = config_difference_labels(runs, groups);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (!labels.empty())
      groups[g].label = labels[g];
    else if (!differences[g].empty())
      groups[g].label = differences[g];
    else
      groups[g].label = stem_label(runs[groups[g].members.front()]);
  }
  return groups;
}

Band mean_band(const std::vector<const Table*>& seeds, const std::string& x_column, const std::string& metric) {
  Band b;
  if (seeds.empty()) return b;
  require_column(seeds, x_column);
  require_column(seeds, metric);
  std::size_t rows = seeds.front()->rows();
  for (const Table* t : seeds) rows = std::min(rows, t->rows());
  const double n = static_cast<double>(seeds.size());
  for (std::size_t r = 0; r < rows; ++r) {
    double sx = 0, sy = 0;
    for (const Table* t : seeds) {
      sx += t->column(x_column)[r];
      sy += t->column(metric)[r];
    }
    const double mean = sy / n;
    double ss = 0;
    for (const Table* t : seeds) ss += (t->column(metric)[r] - mean) * (t->column(metric)[r] - mean);
    b.x.push_back(sx / n);
    b.mean.push_back(mean);
    b.std.push_back(std::sqrt(ss / n));
  }
  return b;
}

void clip_band(Band& band, double x_max) {
  std::size_t keep = 0;
  while (keep < band.x.size() && band.x[keep] <= x_max) ++keep;
  band.x.resize(keep);
  band.mean.resize(keep);
  band.std.resize(keep);
}

std::string axis_label(const std::string& column) {
  if (column == "wall_s") return "wall time (s)";
  std::string out = column;
  std::replace(out.begin(), out.end(), '_', ' ');
  return out;
}

}  // namespace tdaher::plot
