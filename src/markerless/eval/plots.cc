#include "markerless/eval/plots.h"

#include <fmt/format.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <ostream>
#include <sstream>
#include <system_error>

#include "markerless/image/image_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

constexpr const char* kInstallHint =
    "install gnuplot (Debian/Ubuntu: apt-get install gnuplot-nox; scripts/install_dependencies.sh)";

// A folder under the system temp dir, removed with everything in it on destruction.
class TempFolder {
 public:
  TempFolder() {
    static std::atomic<int> counter{0};
    const fs::path base = fs::temp_directory_path();
    for (int attempt = 0;; ++attempt) {
      path_ = base / fmt::format("markerless_plot_{}_{}", ::getpid(), counter++);
      std::error_code error;
      if (fs::create_directory(path_, error)) return;
      if (error || attempt > 1000)
        MARKERLESS_THROW(IoError, "cannot create a temporary folder under {}: {}", base.string(),
                         error ? error.message() : "all names taken");
    }
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  ~TempFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// 'text' as a gnuplot single-quoted string (inside, '' is a single quote; nothing else is special).
std::string GnuplotString(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') out += "''";
    else if (c == '\n' || c == '\r') out += ' ';
    else out += c;
  }
  return out + "'";
}

// 'text' for /bin/sh (single quotes; a quote becomes '\'').
std::string ShellQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

bool IsExecutableFile(const fs::path& path) {
  std::error_code error;
  return fs::is_regular_file(path, error) && ::access(path.c_str(), X_OK) == 0;
}

std::string LastLines(const std::string& text, int lines) {
  std::size_t pos = text.size();
  while (pos > 0 && (text[pos - 1] == '\n' || text[pos - 1] == ' ')) --pos;
  const std::size_t end = pos;
  for (int n = 0; n < lines && pos > 0; ++n) {
    const std::size_t newline = text.rfind('\n', pos - 1);
    pos = newline == std::string::npos ? 0 : newline;
  }
  std::string tail = text.substr(pos, end - pos);
  std::replace(tail.begin(), tail.end(), '\n', ' ');
  return tail;
}

std::string TerminalLine(const std::string& terminal, const PlotOptions& options) {
  return fmt::format("set terminal {} size {},{} noenhanced", terminal, options.width,
                     options.height);
}

}  // namespace

bool PlotOptions::Check(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (width < 64 || height < 64 || width > 16384 || height > 16384)
    return fail(fmt::format("plot size {}x{} must be within 64..16384 px", width, height));
  if (gnuplot.empty()) return fail("plot option gnuplot (the program) is empty");
  if (terminal != "auto" && terminal != "pngcairo" && terminal != "png")
    return fail(fmt::format("plot terminal '{}' is not auto, pngcairo or png", terminal));
  return true;
}

fs::path FindGnuplot(const PlotOptions& options) {
  const fs::path program = options.gnuplot;
  if (options.gnuplot.find('/') != std::string::npos) {
    if (!IsExecutableFile(program))
      MARKERLESS_THROW(IoError, "gnuplot program {} does not exist or is not executable; {}",
                       program.string(), kInstallHint);
    return program;
  }
  const char* path_env = std::getenv("PATH");
  std::stringstream dirs(path_env ? path_env : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / program;
    if (IsExecutableFile(candidate)) return candidate;
  }
  MARKERLESS_THROW(IoError, "gnuplot program '{}' not found on PATH; {}", options.gnuplot,
                   kInstallHint);
}

void WriteLinePlotPng(const fs::path& png, const LinePlot& plot, const PlotOptions& options) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  MARKERLESS_CHECK(!plot.x.empty(), "plot {}: no x values", png.string());
  MARKERLESS_CHECK(!plot.series.empty(), "plot {}: no series", png.string());
  for (std::size_t i = 0; i < plot.x.size(); ++i) {
    MARKERLESS_CHECK(std::isfinite(plot.x[i]), "plot {}: x[{}] = {} is not finite", png.string(),
                     i, plot.x[i]);
    MARKERLESS_CHECK(i == 0 || plot.x[i] > plot.x[i - 1], "plot {}: x is not increasing at {}",
                     png.string(), i);
  }
  for (const PlotSeries& series : plot.series)
    MARKERLESS_CHECK(series.y.size() == plot.x.size(), "plot {}: series '{}' has {} values, x {}",
                     png.string(), series.title, series.y.size(), plot.x.size());
  MARKERLESS_CHECK(!plot.reference_y || std::isfinite(*plot.reference_y),
                   "plot {}: the reference line is not finite", png.string());
  const fs::path gnuplot = FindGnuplot(options);

  const TempFolder temp;
  const fs::path data_file = temp.path() / "data.txt";
  const fs::path script_file = temp.path() / "plot.gp";
  const fs::path log_file = temp.path() / "gnuplot.log";
  const fs::path temp_png = temp.path() / "plot.png";

  // Data: one row per x, columns x, y_1, ..., y_S; "NaN" marks a missing value (gnuplot reads it
  // as undefined and breaks the line there: no `set datafile missing`, which would join it).
  double y_max = 0;
  bool any_finite = false;
  std::vector<bool> series_has_values(plot.series.size(), false);
  {
    std::ofstream data(data_file);
    for (std::size_t i = 0; i < plot.x.size(); ++i) {
      data << fmt::format("{}", plot.x[i]);
      for (std::size_t s = 0; s < plot.series.size(); ++s) {
        const double y = plot.series[s].y[i];
        if (std::isfinite(y)) {
          data << fmt::format(" {}", y);
          y_max = any_finite ? std::max(y_max, y) : y;
          any_finite = true;
          series_has_values[s] = true;
        } else {
          data << " NaN";
        }
      }
      data << '\n';
    }
    if (!data) MARKERLESS_THROW(IoError, "cannot write the plot data file {}", data_file.string());
  }

  std::string script;
  if (options.terminal == "auto") {
    script += fmt::format(
        "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {{\n  {}\n}} else {{\n  {}\n}}\n",
        TerminalLine("pngcairo", options), TerminalLine("png", options));
  } else {
    script += TerminalLine(options.terminal, options) + "\n";
  }
  script += fmt::format("set output {}\n", GnuplotString(temp_png.string()));
  if (!plot.title.empty()) script += fmt::format("set title {}\n", GnuplotString(plot.title));
  script += fmt::format("set xlabel {}\nset ylabel {}\n", GnuplotString(plot.x_label),
                        GnuplotString(plot.y_label));
  script += "set grid\nset key below\n";
  const double x0 = plot.x.front(), x1 = plot.x.back();
  const double x_pad = x0 == x1 ? 1.0 : 0.0;
  script += fmt::format("set xrange [{}:{}]\n", x0 - x_pad, x1 + x_pad);
  if (plot.integer_x && x1 - x0 < 10) script += "set xtics 1\n";
  if (!any_finite) script += "set label 1 'no values' at graph 0.5, graph 0.5 center\n";
  if (plot.y_from_zero) {
    // Top = 1.05 max(values, reference, y_min_top), so the reference line stays off the border.
    double top = std::max(any_finite ? y_max : 0.0, plot.y_min_top);
    if (plot.reference_y) top = std::max(top, *plot.reference_y);
    if (!(top > 0)) top = 1;
    script += fmt::format("set yrange [0:{}]\n", 1.05 * top);
  } else if (!any_finite) {
    script += "set yrange [0:1]\n";
  }
  std::vector<std::string> items;
  const std::string style = plot.x.size() <= 60 ? "linespoints pt 7 ps 0.6" : "lines";
  for (std::size_t s = 0; s < plot.series.size(); ++s) {
    if (!series_has_values[s]) continue;
    items.push_back(fmt::format("{} using 1:{} with {} lw 2 title {}",
                                GnuplotString(data_file.string()), s + 2, style,
                                GnuplotString(plot.series[s].title)));
  }
  if (plot.reference_y) {
    items.push_back(fmt::format("{} with lines dt 2 lw 1.5 lc rgb 'gray30' title {}",
                                *plot.reference_y, GnuplotString(plot.reference_title)));
  }
  if (items.empty()) items.push_back("1/0 notitle");
  script += "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) script += (i ? ", \\\n     " : "") + items[i];
  script += "\nunset output\n";
  {
    std::ofstream out(script_file);
    out << script;
    if (!out)
      MARKERLESS_THROW(IoError, "cannot write the gnuplot script {}", script_file.string());
  }

  const std::string command = fmt::format("{} {} > {} 2>&1", ShellQuote(gnuplot.string()),
                                          ShellQuote(script_file.string()),
                                          ShellQuote(log_file.string()));
  const int status = std::system(command.c_str());
  std::string log;
  if (fs::exists(log_file)) log = ReadFileToString(log_file);
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = status == -1           ? "could not be started"
                            : !WIFEXITED(status)   ? "was killed"
                                                   : fmt::format("exited with status {}",
                                                                 WEXITSTATUS(status));
    MARKERLESS_THROW(IoError, "plot {}: gnuplot ({}) {}: {}", png.string(), gnuplot.string(), how,
                     log.empty() ? "(no output)" : LastLines(log, 4));
  }
  if (!fs::exists(temp_png) || fs::file_size(temp_png) == 0)
    MARKERLESS_THROW(IoError, "plot {}: gnuplot ({}) wrote no PNG: {}", png.string(),
                     gnuplot.string(), log.empty() ? "(no output)" : LastLines(log, 4));
  RgbImage decoded;
  try {
    decoded = ReadImageRgb(temp_png);
  } catch (const Error& error) {
    MARKERLESS_THROW(IoError, "plot {}: gnuplot wrote a PNG that does not decode: {}",
                     png.string(), error.what());
  }
  if (decoded.width != options.width || decoded.height != options.height)
    MARKERLESS_THROW(IoError, "plot {}: gnuplot wrote a {}x{} PNG, {}x{} was asked for",
                     png.string(), decoded.width, decoded.height, options.width, options.height);
  const std::string bytes = ReadFileToString(temp_png);
  WriteFileAtomically(png, [&](std::ostream& out) { out.write(bytes.data(), bytes.size()); },
                      /*binary=*/true);
}

std::vector<fs::path> WriteErrorPlots(const Evaluation& evaluation, const fs::path& dir,
                                      const std::string& label, const PlotOptions& options) {
  MARKERLESS_CHECK(!evaluation.frames.empty(), "error plots: the evaluation has no frame");
  const std::string suffix = label.empty() ? "" : " - " + label;
  LinePlot position;
  position.title = "Joint position error" + suffix;
  position.x_label = "frame";
  position.y_label = "mean error over 15 joints [mm]";
  PlotSeries mpjpe{"absolute", {}}, aligned{"root-aligned", {}};
  LinePlot orientation;
  orientation.title = "Body orientation error" + suffix;
  orientation.x_label = "frame";
  orientation.y_label = "torso orientation error [deg]";
  PlotSeries angle{"orientation", {}};
  for (const FrameEvaluation& f : evaluation.frames) {
    position.x.push_back(f.frame);
    mpjpe.y.push_back(f.mpjpe_mm);
    aligned.y.push_back(f.root_aligned_mm);
    angle.y.push_back(f.orientation_deg);
  }
  orientation.x = position.x;
  position.series = {std::move(mpjpe), std::move(aligned)};
  position.reference_y = evaluation.summary.threshold_mm;
  position.reference_title = fmt::format("{:g} mm", evaluation.summary.threshold_mm);
  position.integer_x = orientation.integer_x = true;
  orientation.y_min_top = 5.0;  // [deg]
  orientation.series = {std::move(angle)};
  const std::vector<fs::path> paths = {dir / "error_position.png", dir / "error_orientation.png"};
  WriteLinePlotPng(paths[0], position, options);
  WriteLinePlotPng(paths[1], orientation, options);
  return paths;
}

}  // namespace markerless
