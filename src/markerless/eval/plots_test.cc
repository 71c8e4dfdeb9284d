#include "markerless/eval/plots.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <string>

#include "markerless/image/image_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

LinePlot SamplePlot(int n) {
  LinePlot plot;
  plot.title = "it's a test_plot";  // a quote and an underscore (noenhanced)
  plot.x_label = "frame";
  plot.y_label = "error [mm]";
  PlotSeries a{"a", {}}, b{"b's", {}};
  for (int i = 0; i < n; ++i) {
    plot.x.push_back(10 + i);
    a.y.push_back(50 + 40 * std::sin(0.3 * i));
    b.y.push_back(i % 7 == 3 ? kNaN : 20 + i);  // gaps
  }
  plot.series = {a, b};
  plot.reference_y = 100;
  plot.reference_title = "100 mm";
  return plot;
}

// Distinct colours in the image (a drawn plot has axes, text and coloured lines).
int DistinctColours(const RgbImage& image) {
  std::set<int> colours;
  for (std::size_t i = 0; i < image.NumPixels(); ++i)
    colours.insert(image.data[3 * i] << 16 | image.data[3 * i + 1] << 8 | image.data[3 * i + 2]);
  return static_cast<int>(colours.size());
}

TEST(PlotsTest, FindsGnuplot) {
  const fs::path gnuplot = FindGnuplot();
  EXPECT_TRUE(fs::exists(gnuplot)) << gnuplot;
  EXPECT_EQ(gnuplot.filename(), "gnuplot");
}

TEST(PlotsTest, WritesPngOfTheRequestedSizeWithEveryTerminal) {
  const fs::path dir = testing::MakeTempDir();
  for (const std::string terminal : {"auto", "pngcairo", "png"}) {
    PlotOptions options;
    options.width = 640;
    options.height = 320;
    options.terminal = terminal;
    const fs::path png = dir / (terminal + ".png");
    WriteLinePlotPng(png, SamplePlot(100), options);
    const RgbImage image = ReadImageRgb(png);
    EXPECT_EQ(image.width, 640) << terminal;
    EXPECT_EQ(image.height, 320) << terminal;
    EXPECT_GT(DistinctColours(image), 3) << terminal;
  }
  // Nothing else is left beside the outputs (no temporaries).
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().extension(), ".png") << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 3);
}

TEST(PlotsTest, SinglePointAndAllMissingSeriesStillPlot) {
  const fs::path dir = testing::MakeTempDir();
  LinePlot one = SamplePlot(1);
  WriteLinePlotPng(dir / "one.png", one);
  EXPECT_EQ(ReadImageRgb(dir / "one.png").width, PlotOptions{}.width);
  LinePlot empty = SamplePlot(5);
  for (PlotSeries& s : empty.series) s.y.assign(5, kNaN);
  empty.reference_y.reset();
  WriteLinePlotPng(dir / "empty.png", empty);
  EXPECT_EQ(ReadImageRgb(dir / "empty.png").height, PlotOptions{}.height);
}

TEST(PlotsTest, ErrorPlotsOfAnEvaluation) {
  Evaluation evaluation;
  for (int f = 0; f < 40; ++f) {
    FrameEvaluation frame;
    frame.frame = 5 + f;
    frame.evaluated = f != 17;
    frame.mpjpe_mm = frame.evaluated ? 60 + f : kNaN;
    frame.root_aligned_mm = frame.evaluated ? 40 + 0.5 * f : kNaN;
    frame.orientation_deg = frame.evaluated ? 5 + 0.2 * f : kNaN;
    frame.joint_mm.fill(frame.mpjpe_mm);
    evaluation.frames.push_back(frame);
  }
  SummariseEvaluation(&evaluation, 100);
  const fs::path dir = testing::MakeTempDir();
  PlotOptions options;
  options.width = 800;
  options.height = 400;
  const std::vector<fs::path> paths = WriteErrorPlots(evaluation, dir, "walk", options);
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(paths[0], dir / "error_position.png");
  EXPECT_EQ(paths[1], dir / "error_orientation.png");
  for (const fs::path& path : paths) {
    const RgbImage image = ReadImageRgb(path);
    EXPECT_EQ(image.width, 800);
    EXPECT_EQ(image.height, 400);
    EXPECT_GT(DistinctColours(image), 3);
  }
  EXPECT_THROW(WriteErrorPlots(Evaluation{}, dir), InvalidInputError);
}

TEST(PlotsTest, MissingGnuplotIsAClearIoError) {
  const fs::path dir = testing::MakeTempDir();
  PlotOptions options;
  options.gnuplot = "/nonexistent/bin/gnuplot";
  try {
    WriteLinePlotPng(dir / "a.png", SamplePlot(10), options);
    ADD_FAILURE() << "no error";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("/nonexistent/bin/gnuplot"));
    EXPECT_THAT(error.what(), HasSubstr("gnuplot-nox"));
  }
  options.gnuplot = "markerless-no-such-gnuplot";
  try {
    WriteLinePlotPng(dir / "a.png", SamplePlot(10), options);
    ADD_FAILURE() << "no error";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("not found on PATH"));
  }
  EXPECT_FALSE(fs::exists(dir / "a.png"));
}

fs::path FakeGnuplot(const fs::path& dir, const std::string& body) {
  const fs::path path = dir / "fake_gnuplot";
  {
    std::ofstream out(path);
    out << "#!/bin/sh\n" << body << "\n";
  }
  fs::permissions(path, fs::perms::owner_all);
  return path;
}

TEST(PlotsTest, FailingGnuplotIsAnIoErrorAndLeavesTheOldFile) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path png = dir / "plot.png";
  WriteFileAtomically(png, [](std::ostream& out) { out << "old"; });
  PlotOptions options;
  options.gnuplot = FakeGnuplot(dir, "echo 'line 1: unknown terminal' >&2; exit 3").string();
  try {
    WriteLinePlotPng(png, SamplePlot(10), options);
    ADD_FAILURE() << "no error";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("exited with status 3"));
    EXPECT_THAT(error.what(), HasSubstr("unknown terminal"));
    EXPECT_THAT(error.what(), HasSubstr(png.string()));
  }
  EXPECT_EQ(ReadFileToString(png), "old");

  // Exits 0 but writes nothing.
  options.gnuplot = FakeGnuplot(dir, "exit 0").string();
  try {
    WriteLinePlotPng(png, SamplePlot(10), options);
    ADD_FAILURE() << "no error";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("wrote no PNG"));
  }
  EXPECT_EQ(ReadFileToString(png), "old");
}

TEST(PlotsTest, UndecodableOrWrongSizePngIsAnIoError) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path png = dir / "plot.png";
  PlotOptions options;
  // A gnuplot that writes garbage where the script's "set output" points.
  options.gnuplot =
      FakeGnuplot(dir, "out=$(sed -n \"s/^set output '\\(.*\\)'$/\\1/p\" \"$1\"); "
                       "echo garbage > \"$out\"")
          .string();
  try {
    WriteLinePlotPng(png, SamplePlot(10), options);
    ADD_FAILURE() << "no error";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("does not decode"));
  }
  EXPECT_FALSE(fs::exists(png));
  // A real gnuplot asked for one size whose script says another: emulate with a wrapper that
  // rewrites the size.
  options.gnuplot = FakeGnuplot(dir, "sed -i 's/size [0-9]*,[0-9]*/size 200,100/' \"$1\"; "
                                     "exec gnuplot \"$1\"")
                        .string();
  try {
    WriteLinePlotPng(png, SamplePlot(10), options);
    ADD_FAILURE() << "no error";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("200x100 PNG"));
  }
  EXPECT_FALSE(fs::exists(png));
}

TEST(PlotsTest, BadPlotDataAndOptions) {
  const fs::path png = testing::MakeTempDir() / "bad.png";
  LinePlot plot = SamplePlot(10);
  plot.x[4] = plot.x[3];
  EXPECT_THROW(WriteLinePlotPng(png, plot), InvalidInputError);
  plot = SamplePlot(10);
  plot.series[1].y.pop_back();
  EXPECT_THROW(WriteLinePlotPng(png, plot), InvalidInputError);
  plot = SamplePlot(10);
  plot.x[0] = kNaN;
  EXPECT_THROW(WriteLinePlotPng(png, plot), InvalidInputError);
  plot = SamplePlot(10);
  plot.series.clear();
  EXPECT_THROW(WriteLinePlotPng(png, plot), InvalidInputError);
  EXPECT_THROW(WriteLinePlotPng(png, LinePlot{}), InvalidInputError);
  PlotOptions options;
  options.width = 10;
  EXPECT_THROW(WriteLinePlotPng(png, SamplePlot(10), options), InvalidInputError);
  options = {};
  options.terminal = "svg";
  EXPECT_THROW(WriteLinePlotPng(png, SamplePlot(10), options), InvalidInputError);
  EXPECT_FALSE(fs::exists(png));
}

}  // namespace
}  // namespace markerless
