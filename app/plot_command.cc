// `tdaher plot`: learning curves of run dirs or progress.csv files, grouped by config but for the
// seed, as a PNG (mean line and ± std band per group).
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "tdaher/plot/curves.h"
#include "tdaher/plot/figure.h"

namespace tdaher::app {
namespace {

struct PlotArgs {
  std::vector<std::string> inputs, labels;
  std::string out, metric = "test_success_rate", x = "env_steps", title;
  int width = 900, height = 560;
  std::optional<double> x_max;
};

constexpr const char* kPlotHelp = R"help(
Grouping: run dirs whose config.yaml files are equal but for seed, dds.run and dds.domain_id are one
group; plain CSV files are one group when they sit in one directory and their names are equal once
a "seedN" part is removed (push_her_seed0.csv, push_her_seed1.csv -> push_her). Groups keep the
order of their first input. A group is named by the config keys whose values differ between the
groups ("tda.enabled=false ddpg.target_update_every=10"), else by its file or dir name without the
seed; --label NAME, once per group in that order, replaces the names. The legend adds the seeds'
count: "TDAHER (3 seeds)". The seeds of a group must all have the plotted columns; other columns
may differ.

Band: each group is drawn as the mean over its seeds with a shaded band of ± one (population)
standard deviation. Seeds are aligned by epoch row (row k of every progress.csv) and only the rows
that every seed of the group reached are drawn; x is the seeds' mean x at that row (the same for
env_steps and epochs, the mean time for wall_s).

Example:
  tdaher plot docs/results/data/push_{her,tdaher}_target10_seed{0,1,2}.csv --label HER --label TDAHER \
      --title "FetchPush" --out push.png)help";

std::string x_column(const std::string& x) { return x == "epochs" ? "epoch" : x; }

void run_plot(const PlotArgs& a) {
  std::vector<plot::Run> runs;
  for (const std::string& input : a.inputs) runs.push_back(plot::load_run(input));
  const std::vector<plot::Group> groups = plot::group_runs(runs, a.labels);
  std::vector<plot::Curve> curves;
  for (const plot::Group& g : groups) {
    std::vector<const plot::Table*> seeds;
    for (std::size_t m : g.members) seeds.push_back(&runs[m].table);
    const std::size_t n = seeds.size();
    plot::Band band = plot::mean_band(seeds, x_column(a.x), a.metric);
    if (a.x_max) plot::clip_band(band, *a.x_max);
    curves.push_back({g.label + " (" + std::to_string(n) + (n == 1 ? " seed)" : " seeds)"), band});
  }
  plot::FigureOptions fig;
  fig.out = a.out;
  fig.title = a.title;
  fig.x_label = plot::axis_label(x_column(a.x));
  fig.y_label = plot::axis_label(a.metric);
  fig.width = a.width;
  fig.height = a.height;
  fig.unit_y = a.metric.find("success_rate") != std::string::npos;
  plot::draw_png(curves, fig);
  std::printf("wrote %s (%zu group%s, %zu runs)\n", a.out.c_str(), groups.size(), groups.size() == 1 ? "" : "s",
              runs.size());
}

}  // namespace

void add_plot_command(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  auto* cmd = app.add_subcommand("plot", "Draw learning curves of runs (mean ± std over seeds) to a PNG");
  cmd->footer(kPlotHelp);
  cmd->add_option("inputs", a->inputs, "Run dirs (DIR/progress.csv + DIR/config.yaml) or progress.csv-format files")
      ->required();
  cmd->add_option("--out", a->out, "The PNG to write")->required();
  cmd->add_option("--metric", a->metric, "The progress.csv column on the y axis")->capture_default_str();
  cmd->add_option("--x", a->x, "The x axis")
      ->check(CLI::IsMember({"env_steps", "epochs", "wall_s"}))
      ->capture_default_str();
  cmd->add_option("--x-max", a->x_max, "Draw only x up to this (e.g. runs of different lengths at one budget)");
  cmd->add_option("--title", a->title, "The figure's title");
  cmd->add_option("--label", a->labels, "A group's name, once per group in order (repeatable)");
  cmd->add_option("--width", a->width, "Width in pixels")->check(CLI::Range(100, 10000))->capture_default_str();
  cmd->add_option("--height", a->height, "Height in pixels")->check(CLI::Range(100, 10000))->capture_default_str();
  cmd->callback([a] { run_plot(*a); });
}

}  // namespace tdaher::app
