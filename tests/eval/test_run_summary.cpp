// Runs side by side (`e2egs eval --runs`): metrics.json read back strictly, and the statistics of
// each figure over the runs that have it.

#include "host/eval/run_summary.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace e2egs::testing {
namespace {

size_t column_of(std::string_view key) {
  const auto& columns = host::run_figure_columns();
  for (size_t c = 0; c < columns.size(); ++c)
    if (columns[c].key == key) return c;
  ADD_FAILURE() << "no column " << key;
  return 0;
}

// metrics.json as `e2egs run` writes it, with only the fields the summary reads and one it does not.
std::string metrics(const std::string& ate, const std::string& images, const std::string& seed = "7") {
  std::string m =
      R"({"status": "complete", "seed": )" + seed + R"(, "wall_seconds": 91.5, "gaussians": 2500, "knots": 31)";
  if (!ate.empty()) m += R"(, "ate": )" + ate;
  if (!images.empty()) m += R"(, "images": )" + images;
  return m + "}";
}
const std::string kAte = R"({"se3": {"rmse": 0.0265, "rmse_percent_of_length": 2.02},
                            "sim3": {"rmse": 0.0228, "rmse_percent_of_length": 1.74, "scale": 1.036}})";
const std::string kImages = R"({"psnr": 16.84, "psnr_corrected": 20.2, "ssim_corrected": 0.531})";

TEST(RunSummary, ReadsEveryFigureOfARunWithGroundTruth) {
  TempDir dir;
  dir.write("run/metrics.json", metrics(kAte, kImages));
  for (const std::filesystem::path& given : {dir / "run", dir / "run/metrics.json"}) {
    const host::RunFigures r = host::read_run_figures(given);
    EXPECT_EQ(r.metrics, dir / "run/metrics.json");
    EXPECT_EQ(r.status, "complete");
    EXPECT_EQ(r.seed, 7);
    ASSERT_EQ(r.values.size(), host::run_figure_columns().size());
    const std::pair<const char*, double> expected[] = {
        {"wall_seconds", 91.5},           {"gaussians", 2500},
        {"ate.se3.rmse_percent_of_length", 2.02}, {"ate.se3.rmse", 0.0265},
        {"ate.sim3.rmse_percent_of_length", 1.74}, {"ate.sim3.scale", 1.036},
        {"images.psnr_corrected", 20.2},  {"images.ssim_corrected", 0.531},
        {"images.psnr", 16.84}};
    for (const auto& [key, value] : expected) {
      ASSERT_TRUE(r.values[column_of(key)].has_value()) << key;
      EXPECT_EQ(*r.values[column_of(key)], value) << key;
    }
    EXPECT_TRUE(r.notes.empty());
    // kAte is what runs before the rotation error wrote: no such figure, and no error.
    EXPECT_FALSE(r.values[column_of("ate.se3.orientation_rmse_deg")].has_value());
  }
}

TEST(RunSummary, TheRotationErrorIsReadWhereTheRunWroteIt) {
  TempDir dir;
  dir.write("run/metrics.json",
            metrics(R"({"se3": {"rmse": 0.0265, "rmse_percent_of_length": 2.02, "orientation_rmse_deg": 3.25},
                        "sim3": {"rmse": 0.0228, "rmse_percent_of_length": 1.74, "scale": 1.036}})",
                    kImages));
  const host::RunFigures r = host::read_run_figures(dir / "run");
  ASSERT_TRUE(r.values[column_of("ate.se3.orientation_rmse_deg")].has_value());
  EXPECT_EQ(*r.values[column_of("ate.se3.orientation_rmse_deg")], 3.25);
  dir.write("text/metrics.json",
            metrics(R"({"se3": {"rmse": 0.0265, "rmse_percent_of_length": 2.02, "orientation_rmse_deg": "x"},
                        "sim3": {"rmse": 0.0228, "rmse_percent_of_length": 1.74, "scale": 1.036}})",
                    kImages));
  expect_error([&] { host::read_run_figures(dir / "text"); },
               {"text/metrics.json", "'ate.se3.orientation_rmse_deg' is not a number"});
}

TEST(RunSummary, ARunWithoutGroundTruthOrWithAFailedEvaluationHasNoSuchFigure) {
  TempDir dir;
  dir.write("none/metrics.json", metrics("", ""));
  const host::RunFigures none = host::read_run_figures(dir / "none");
  EXPECT_TRUE(none.values[column_of("wall_seconds")].has_value());
  for (const char* key : {"ate.se3.rmse", "ate.sim3.scale", "images.psnr"})
    EXPECT_FALSE(none.values[column_of(key)].has_value()) << key;

  dir.write("failed/metrics.json",
            metrics(R"({"se3": {"error": "too few poses"}, "sim3": {"error": "too few poses"}})",
                    R"({"error": "no render lies within 0.01 s"})"));
  const host::RunFigures failed = host::read_run_figures(dir / "failed");
  for (const char* key : {"ate.se3.rmse", "ate.sim3.scale", "images.psnr", "images.ssim_corrected"})
    EXPECT_FALSE(failed.values[column_of(key)].has_value()) << key;
  // One note per failed evaluation, not one per figure it would have given.
  ASSERT_EQ(failed.notes.size(), 3u);
  EXPECT_EQ(failed.notes[0], "ate.se3: too few poses");
  EXPECT_EQ(failed.notes[2], "images: no render lies within 0.01 s");

  // JSON writes a non-finite number as null: a figure, NaN.
  dir.write("nan/metrics.json", metrics(kAte, R"({"psnr": null, "psnr_corrected": 20.2, "ssim_corrected": 0.5})"));
  const host::RunFigures nan = host::read_run_figures(dir / "nan");
  ASSERT_TRUE(nan.values[column_of("images.psnr")].has_value());
  EXPECT_TRUE(std::isnan(*nan.values[column_of("images.psnr")]));
}

TEST(RunSummary, ABrokenMetricsFileNamesTheFileAndTheKey) {
  TempDir dir;
  const auto read = [&](const std::string& name, const std::string& text) {
    dir.write(name + "/metrics.json", text);
    return [&dir, name] { host::read_run_figures(dir / name); };
  };
  expect_error([&] { host::read_run_figures(dir / "absent"); }, {"absent", "no such run folder or metrics.json"});
  std::filesystem::create_directories(dir / "empty");  // a folder without a metrics.json
  expect_error([&] { host::read_run_figures(dir / "empty"); }, {"empty/metrics.json"});
  expect_error(read("truncated", metrics(kAte, kImages).substr(0, 60)), {"truncated/metrics.json", "not valid JSON"});
  expect_error(read("array", "[1, 2]"), {"array/metrics.json", "the document is not an object", "'status'"});
  expect_error(read("no_status", R"({"seed": 1, "wall_seconds": 1, "gaussians": 1})"),
               {"no_status/metrics.json", "missing key 'status'"});
  expect_error(read("seed", metrics(kAte, kImages, R"("one")")), {"seed/metrics.json", "'seed' is not an integer"});
  expect_error(read("fraction", metrics(kAte, kImages, "1.5")), {"'seed' is not an integer"});
  expect_error(read("no_se3", metrics(R"({"sim3": {"rmse": 1, "rmse_percent_of_length": 1, "scale": 1}})", kImages)),
               {"no_se3/metrics.json", "missing key 'ate.se3'"});
  expect_error(read("text", metrics(kAte, R"({"psnr": "high", "psnr_corrected": 20, "ssim_corrected": 0.5})")),
               {"text/metrics.json", "'images.psnr' is not a number"});
  expect_error(read("scalar", metrics("5", kImages)), {"scalar/metrics.json", "'ate' is not an object"});
  expect_error(read("error", metrics(kAte, R"({"error": 3})")), {"'images.error' is not a string"});
}

std::vector<host::RunFigures> runs_with(std::initializer_list<std::optional<double>> values, size_t column) {
  std::vector<host::RunFigures> runs;
  for (const std::optional<double>& v : values) {
    runs.emplace_back();
    runs.back().values.assign(host::run_figure_columns().size(), std::nullopt);
    runs.back().values[column] = v;
  }
  return runs;
}

TEST(RunSummary, StatisticsAreOverTheFiniteValuesOfTheRunsThatHaveTheFigure) {
  const size_t c = column_of("ate.se3.rmse_percent_of_length");
  const double nan = std::numeric_limits<double>::quiet_NaN();

  const host::FigureStatistics odd = host::figure_statistics(runs_with({3.0, 1.0, 2.5}, c), c);
  EXPECT_EQ(odd.count, 3u);
  EXPECT_EQ(odd.non_finite, 0u);
  EXPECT_DOUBLE_EQ(odd.mean, 6.5 / 3.0);
  EXPECT_EQ(odd.median, 2.5);
  EXPECT_EQ(odd.min, 1.0);
  EXPECT_EQ(odd.max, 3.0);

  // Even count: the mean of the two middle values. Missing and NaN values count in neither.
  const host::FigureStatistics even =
      host::figure_statistics(runs_with({6.03, 2.02, std::nullopt, 1.44, nan, 2.35}, c), c);
  EXPECT_EQ(even.count, 4u);
  EXPECT_EQ(even.non_finite, 1u);
  EXPECT_DOUBLE_EQ(even.mean, (6.03 + 2.02 + 1.44 + 2.35) / 4.0);
  EXPECT_DOUBLE_EQ(even.median, (2.02 + 2.35) / 2.0);
  EXPECT_EQ(even.min, 1.44);
  EXPECT_EQ(even.max, 6.03);

  const host::FigureStatistics none = host::figure_statistics(runs_with({std::nullopt, nan}, c), c);
  EXPECT_EQ(none.count, 0u);
  EXPECT_EQ(none.non_finite, 1u);
  EXPECT_TRUE(std::isnan(none.mean) && std::isnan(none.median) && std::isnan(none.min) && std::isnan(none.max));
}

}  // namespace
}  // namespace e2egs::testing
