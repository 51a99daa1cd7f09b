// Learning curves as data: progress.csv read into columns, runs grouped by config but for the
// seed, and each group's mean ± std over its seeds. Nothing here draws (figure.h does).
#pragma once

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tdaher/config/config.h"

namespace tdaher::plot {

// Every expected failure: one line naming the file (or option) and what is wrong with it.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A progress.csv: the header's names and one column of numbers per name, all of one length.
struct Table {
  std::string source;  // the file it was read from, for messages
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[i] holds names[i]'s values, row by row

  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  bool has(const std::string& name) const;
  // The column `name`; PlotError naming the file and listing the available names otherwise.
  const std::vector<double>& column(const std::string& name) const;
};

// Parses CSV text (a header, then rows of numbers; "nan" and "inf" are numbers). PlotError, naming
// `source`, on no header, no rows, a row of the wrong width or a field that is not a number.
Table parse_csv(const std::string& text, const std::string& source);
// Reads and parses the file at `path`; PlotError when it is missing or unreadable.
Table read_csv(const std::string& path);

// One input of `tdaher plot`: a run dir (DIR/progress.csv with DIR/config.yaml) or a CSV file.
struct Run {
  std::string input;                        // as given on the command line
  std::optional<config::RunConfig> config;  // run dirs only
  Table table;
};
// Loads a run dir (its config.yaml must load) or a plain progress.csv-format file.
Run load_run(const std::string& input);

// A file or dir name without its extension and without a seed part: "push_her_seed0.csv" and
// "push_her_seed1.csv" give "push_her", "pnp_seed2_stopped.csv" gives "pnp_stopped", "seed0" "".
std::string seedless_stem(const std::string& path);

// Runs that differ only in their seed. For runs with a config: equal configs once seed, dds.run
// and dds.domain_id are set equal. For CSV files: equal seedless_stem. Groups come in the order of
// their first member on the command line.
struct Group {
  std::string label;
  std::vector<std::size_t> members;  // indices into the runs
};
// Groups `runs` and names each group: the config keys whose values differ between the config
// groups ("tda.enabled=false ddpg.target_update_every=10", the group's own values), else the
// seedless stem of the file or dir (of the dir's parent when the dir is just "seedN").
// `labels`, when not empty, replaces the names in order; PlotError if its count is not the
// groups' count.
std::vector<Group> group_runs(const std::vector<Run>& runs, const std::vector<std::string>& labels = {});

// A group's curve. Rows are aligned by index (epoch row k of every seed) and kept up to the
// shortest seed, so the band covers only the x that every seed reached; x is the seeds' mean x at
// that row (the same for env_steps and epoch; wall_s differs per seed). std is the population
// standard deviation over the seeds (0 for one seed). Seeds may differ in other columns (older
// progress.csv files have fewer); PlotError, naming the file, when no seed has x_column or metric,
// or when one lacks it while another seed of the group has it.
struct Band {
  std::vector<double> x, mean, std;
};
Band mean_band(const std::vector<const Table*>& seeds, const std::string& x_column, const std::string& metric);
// Drops the band's points with x > x_max (x increases along a band).
void clip_band(Band& band, double x_max);

// "test_success_rate" -> "test success rate"; "env_steps" -> "env steps"; "wall_s" -> "wall time (s)".
std::string axis_label(const std::string& column);

}  // namespace tdaher::plot
