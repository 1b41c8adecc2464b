// The reconstruction configuration: defaults, presets, overrides, errors that name the key, and
// the written TOML reading back to the same values.

#include "host/pipeline/config.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

namespace e2egs::testing {
namespace {

using namespace host::pipeline;

TEST(Config, DefaultsAreValidAndReadBack) {
  const Config defaults;
  EXPECT_EQ(parse_config("", "empty.toml"), defaults);
  EXPECT_EQ(parse_config(config_to_toml(defaults), "written.toml"), defaults);
  // The values FACTS section 2 fixes.
  EXPECT_EQ(defaults.tracking.iterations, 201u);
  EXPECT_EQ(defaults.mapping.iterations, 1501u);
  EXPECT_EQ(defaults.mapping.final_iterations, 4500u);
  EXPECT_EQ(defaults.init.iterations, 4501u);
  EXPECT_DOUBLE_EQ(defaults.lr.means, 1.6e-4);
  EXPECT_DOUBLE_EQ(defaults.lr.opacity, 5e-2);
  EXPECT_EQ(defaults.window.per_iteration, 5u);
  EXPECT_EQ(defaults.loss.border, 20u);
  // The mirrored module parameters carry the values over.
  const host::EdgeMapParams e = edge_map_params(defaults);
  EXPECT_EQ(e.patch_size, defaults.edges.patch_size);
  EXPECT_EQ(e.rule, host::PatchThresholdRule::OtsuNoiseFloor);
  EXPECT_EQ(e.noise_k, defaults.edges.noise_k);
  EXPECT_EQ(e.pixel_k, defaults.edges.pixel_k);
  const host::EdgeInitParams i = edge_init_params(defaults);
  EXPECT_EQ(i.total, defaults.init.gaussians);
  EXPECT_DOUBLE_EQ(i.edge_ratio, defaults.init.r_edge);
  EXPECT_EQ(i.seed, defaults.run.seed);
}

TEST(Config, PresetsLoadAndRoundTrip) {
  EXPECT_EQ(preset_names(), (std::vector<std::string>{"tiny", "replica", "tum-vie"}));
  for (const std::string& name : preset_names()) {
    const Config c = preset_config(name);
    EXPECT_EQ(parse_config(config_to_toml(c), name + ".toml"), c) << name;
  }
  const Config tiny = preset_config("tiny");
  EXPECT_GE(tiny.init.gaussians, 2000u);
  EXPECT_LE(tiny.init.gaussians, 5000u);
  EXPECT_LE(tiny.mapping.final_iterations, 1000u);
  EXPECT_DOUBLE_EQ(tiny.events.contrast_threshold, 0.25);
  const Config replica = preset_config("replica");
  EXPECT_DOUBLE_EQ(replica.events.contrast_threshold, 0.1);
  EXPECT_EQ(replica.window.events_min, 80000u);
  EXPECT_EQ(replica.window.events_max, 400000u);
  EXPECT_DOUBLE_EQ(replica.chunk.duration, 0.0);
  const Config tumvie = preset_config("tum-vie");
  EXPECT_EQ(tumvie.window.events_min, 500000u);
  EXPECT_EQ(tumvie.window.events_max, 1000000u);
  EXPECT_DOUBLE_EQ(tumvie.chunk.duration, 0.05);
  EXPECT_DOUBLE_EQ(tumvie.events.contrast_threshold, 0.2);
  expect_error([] { preset_config("kitti"); }, {"--preset kitti: not a preset", "tiny, replica, tum-vie"});
  expect_error([] { parse_config("preset = \"kitti\"\n", "c.toml"); }, {"c.toml:1:", "'preset'", "'kitti'"});
  // A file can start from a preset and change keys after it.
  const Config c = parse_config("preset = \"tiny\"\n[loss]\nbeta = 3\n", "mine.toml");
  EXPECT_EQ(c.init.gaussians, tiny.init.gaussians);
  EXPECT_DOUBLE_EQ(c.loss.beta, 3.0);
}

TEST(Config, OverridesOfEachType) {
  const Config c = preset_config("tiny", parse_set_arguments({"loss.beta=2.5", "init.gaussians=2400",
                                                              "loss.edge=false", "window.mode=\"time\"",
                                                              "lr.pose=2", "edges.rule=\"median_mad\"",
                                                              "run.seed=9007199254740993"}));
  EXPECT_DOUBLE_EQ(c.loss.beta, 2.5);
  EXPECT_EQ(c.init.gaussians, 2400u);
  EXPECT_FALSE(c.loss.edge);
  EXPECT_EQ(c.window.mode, WindowMode::Time);
  EXPECT_DOUBLE_EQ(c.lr.pose, 2.0);  // an integer where a number is expected
  EXPECT_EQ(c.edges.rule, host::PatchThresholdRule::MedianMad);
  EXPECT_EQ(c.run.seed, 9007199254740993u);  // beyond double precision: kept as an integer
  EXPECT_EQ(c.mapping.iterations, preset_config("tiny").mapping.iterations);  // the rest untouched
  // Overrides win over the file.
  EXPECT_DOUBLE_EQ(parse_config("[loss]\nbeta = 3\n", "f.toml", {{"loss.beta", "4"}}).loss.beta, 4.0);
}

// loss.edge was loss.edge_weighted until the spelling of the ablation (--set loss.edge=false)
// was taken: configs written before, a run's config.toml among them, still read.
TEST(Config, TheFormerNameOfAKeyStillReads) {
  EXPECT_FALSE(parse_config("[loss]\nedge_weighted = false\n", "old.toml").loss.edge);
  // A --set replaces the file's value whichever name either uses.
  EXPECT_TRUE(parse_config("[loss]\nedge_weighted = false\n", "old.toml", {{"loss.edge", "true"}}).loss.edge);
  EXPECT_FALSE(parse_config("[loss]\nedge = true\n", "new.toml", {{"loss.edge_weighted", "false"}}).loss.edge);
  EXPECT_FALSE(preset_config("tiny", parse_set_arguments({"loss.edge_weighted=false"})).loss.edge);
  EXPECT_TRUE(preset_config("tiny").loss.edge);
  // Errors name the key as it was written.
  expect_error([] { parse_config("[loss]\nbeta = 2\nedge_weighted = 1\n", "old.toml"); },
               {"old.toml:3:", "'loss.edge_weighted' must be true or false"});
  expect_error([] { preset_config("tiny", parse_set_arguments({"loss.edge_weighted=yes"})); },
               {"--set loss.edge_weighted=yes", "'loss.edge_weighted' must be true or false"});
  // Both names at once: which one is meant is not for the reader to guess.
  expect_error([] { parse_config("[loss]\nedge = true\nedge_weighted = false\n", "c.toml"); },
               {"c.toml:3:", "'loss.edge_weighted' is the former name of 'loss.edge'; give one of them"});
  // The written config uses the name.
  const std::string written = config_to_toml(parse_config("[loss]\nedge_weighted = false\n", "old.toml"));
  EXPECT_NE(written.find("\nedge = false\n"), std::string::npos);
  EXPECT_EQ(written.find("edge_weighted ="), std::string::npos);
}

TEST(Config, ErrorsNameTheKey) {
  expect_error([] { parse_config("[loss]\nbeta = 1\nbetta = 2\n", "c.toml"); },
               {"c.toml:3:", "'loss.betta' is not a known config key"});
  expect_error([] { parse_config("[losses]\nbeta = 1\n", "c.toml"); }, {"c.toml:", "'losses' is not a known config section"});
  expect_error([] { parse_config("loss = 3\n", "c.toml"); }, {"'loss' must be a table"});
  expect_error([] { parse_config("[init]\ngaussians = 1.5\n", "c.toml"); },
               {"c.toml:2:", "'init.gaussians' must be an integer"});
  expect_error([] { parse_config("[window]\nmode = 3\n", "c.toml"); }, {"'window.mode' must be a string", "time, count"});
  expect_error([] { parse_config("[window]\nmode = \"tiem\"\n", "c.toml"); }, {"'window.mode' must be one of time, count, got 'tiem'"});
  expect_error([] { parse_config("[loss]\nedge = 1\n", "c.toml"); },
               {"c.toml:2:", "'loss.edge' must be true or false"});
  expect_error([] { parse_config("[loss]\nbeta = \"big\"\n", "c.toml"); }, {"'loss.beta' must be a number"});
  expect_error([] { parse_config("[loss]\nlambda = 2\n", "c.toml"); }, {"c.toml:2:", "'loss.lambda' must be in [0, 1], got 2"});
  expect_error([] { parse_config("[lr]\nmeans = 0\n", "c.toml"); }, {"'lr.means' must be in (0, 10], got 0"});
  expect_error([] { parse_config("[lr]\npose = -1\n", "c.toml"); }, {"'lr.pose' must be in [0, 10], got -1"});
  expect_error([] { parse_config("[edges]\noverlap = 1.0\n", "c.toml"); }, {"'edges.overlap' must be in [0, 1), got 1"});
  expect_error([] { parse_config("[init]\ngaussians = 0\n", "c.toml"); }, {"'init.gaussians' must be in [1, 100000000], got 0"});
  expect_error([] { parse_config("[run]\nseed = -1\n", "c.toml"); }, {"'run.seed' must be >= 0, got -1"});
  expect_error([] { parse_config("[window]\ndt_min = 0.03\ndt_max = 0.02\n", "c.toml"); },
               {"c.toml:3:", "'window.dt_max' (0.02) must be >= window.dt_min (0.03)"});
  expect_error([] { parse_config("[window]\nevents_min = 5000\nmapping_events_max = 4000\n", "c.toml"); },
               {"c.toml:3:", "'window.mapping_events_max' (4000) must be 0 or >= window.events_min (5000)"});
  EXPECT_EQ(parse_config("[window]\nevents_min = 5000\nmapping_events_max = 0\n", "c.toml").window.mapping_events_max, 0u);
  expect_error([] { parse_config("[window]\nevents_min = 5000\n[tracking]\nevents_max = 4000\n", "c.toml"); },
               {"c.toml:4:", "'tracking.events_max' (4000) must be 0 or >= window.events_min (5000)"});
  expect_error([] { parse_config("[tracking]\nwindow_chunks = 0\n", "c.toml"); }, {"c.toml:2:", "tracking.window_chunks"});
  // A constraint between two keys is reported at the one that was given.
  expect_error([] { parse_config("[init]\ngaussians = 2000000\n", "c.toml"); },
               {"c.toml:2:", "'init.gaussians' (2000000) must be <= densify.max_gaussians (1000000)"});
  expect_error([] { parse_config("[init]\ngaussians = 2000000\n[densify]\nmax_gaussians = 1000\n", "c.toml"); },
               {"c.toml:4:", "'densify.max_gaussians' (1000) must be >= init.gaussians (2000000)"});
  expect_error([] { parse_config("[densify]\nmax_gaussians = 200000\n[mapping]\nmax_gaussians = 150000\n", "c.toml"); },
               {"c.toml:4:", "'mapping.max_gaussians' (150000) must be 0 or >= densify.max_gaussians (200000)"});
  EXPECT_EQ(parse_config("[densify]\nmax_gaussians = 200000\n[mapping]\nmax_gaussians = 0\n", "c.toml").mapping.max_gaussians,
            0u);
  expect_error([] { parse_config("[render]\ntile_size = 12\n", "c.toml"); },
               {"c.toml:2:", "'render.tile_size' (12) must be 0 (by device), 8 or 16"});
  expect_error([] { preset_config("tiny", {{"render.tile_size", "32"}}); },
               {"--set render.tile_size=32", "'render.tile_size' must be in [0, 16], got 32"});
  EXPECT_EQ(preset_config("tiny", {{"render.tile_size", "8"}}).render.tile_size, 8u);
  expect_error([] { parse_config("[loss\n", "c.toml"); }, {"c.toml:1:"});
  expect_error([] { parse_config("[chunk]\nduration = 0.1\n[chunk]\n", "c.toml"); }, {"c.toml:3:"});
  expect_error([] { parse_config("preset = 1\n", "c.toml"); }, {"'preset' must be a string"});
  // --set errors name the argument.
  expect_error([] { preset_config("tiny", {{"loss.betta", "1"}}); }, {"--set loss.betta=1", "'loss.betta' is not a known config key"});
  // A section that only --set made is named by the argument, one the file has by its line.
  expect_error([] { preset_config("tiny", {{"foo.bar", "1"}}); }, {"--set foo.bar=1", "'foo' is not a known config section"});
  expect_error([] { parse_config("[foo]\nbar = 1\n", "c.toml", {{"foo.baz", "1"}}); },
               {"c.toml:1:", "'foo' is not a known config section"});
  expect_error([] { preset_config("tiny", {{"loss.beta", "-1"}}); }, {"--set loss.beta=-1", "'loss.beta' must be in [0, 1000], got -1"});
  expect_error([] { preset_config("tiny", {{"init.gaussians", "\"many\""}}); }, {"--set init.gaussians=\"many\"", "must be an integer"});
  // A bare word is taken as the string it spells (init.mode=random); other non-TOML text is not.
  EXPECT_EQ(preset_config("tiny", {{"window.mode", "time"}}).window.mode, WindowMode::Time);
  EXPECT_EQ(preset_config("tiny", {{"init.mode", "random"}}).init.mode, InitMode::Random);
  expect_error([] { preset_config("tiny", {{"init.mode", "sideways"}}); }, {"init.mode"});
  expect_error([] { preset_config("tiny", {{"loss.beta", "[1"}}); }, {"--set loss.beta=[1", "not a TOML value", "quotes"});
  expect_error([] { preset_config("tiny", {{"beta", "1"}}); }, {"--set beta=1", "expected section.key=value"});
  expect_error([] { preset_config("tiny", {{"loss.beta.x", "1"}}); }, {"expected section.key=value"});
  expect_error([] { parse_set_arguments({"loss.beta"}); }, {"--set 'loss.beta'", "expected section.key=value"});
  expect_error([] { preset_config("tiny", {{"window.dt_max", "0.001"}}); }, {"--set window.dt_max=0.001", "must be >= window.dt_min"});
  expect_error([] { preset_config("tiny", {{"window.dt_min", "10"}}); },
               {"--set window.dt_min=10", "'window.dt_min' (10) must be <= window.dt_max (0.02)"});
  expect_error([] { preset_config("tiny", {{"window.events_min", "40000"}}); },
               {"--set window.events_min=40000", "'window.events_min' (40000) must be <= window.events_max (20000)"});
  expect_error([] { preset_config("tiny", {{"window.events_min", "40000"}, {"window.events_max", "50000"}}); },
               {"--set window.events_min=40000",
                "'window.events_min' (40000) must be <= tracking.events_max (30000), or tracking.events_max must be 0"});
}

TEST(Config, WrittenFileReadsBackEqual) {
  TempDir dir;
  Config c = preset_config("tum-vie");
  c.loss.beta = 0.1 + 0.2;  // digits that a short format would lose
  c.lr.means = 1.234567890123e-7;
  c.edges.sigma = 3.0;      // integral: must still be written as a float
  c.window.mode = WindowMode::Time;
  c.init.mode = InitMode::Random;
  c.loss.log = LossLog::Log;
  c.tracking.constant_velocity = false;
  c.run.seed = UINT64_C(1) << 62;
  write_config(dir / "config.toml", c);
  EXPECT_EQ(load_config(dir / "config.toml"), c);
  std::ifstream in(dir / "config.toml");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_NE(text.find("sigma = 3.0\n"), std::string::npos);
  EXPECT_NE(text.find("[densify]\n"), std::string::npos);
  expect_error([&] { load_config(dir / "missing.toml"); }, {"missing.toml", "cannot open"});
  expect_error([&] { write_config(dir / "no/such/config.toml", c); }, {"does not exist"});
}

TEST(Config, EveryKeyIsDocumented) {
  std::ifstream in(std::string(E2EGS_SOURCE_DIR) + "/docs/config.md");
  ASSERT_TRUE(in) << "docs/config.md";
  const std::string doc{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::set<std::string> names;
  for (const ConfigKey& k : config_keys()) {
    EXPECT_TRUE(names.insert(k.name).second) << k.name;
    EXPECT_NE(doc.find("`" + k.name + "`"), std::string::npos) << k.name << " is missing from docs/config.md";
    // The row says what the code does: type, default, range and description as config_keys() has them.
    std::string type = k.type;  // a choice's '|' would end the cell
    for (size_t bar = type.find('|'); bar != std::string::npos; bar = type.find('|', bar + 4))
      type.replace(bar, 1, " \\| ");
    const std::string row =
        "| `" + k.name + "` | " + type + " | `" + k.fallback + "` | " + k.range + " | " + k.doc + " |\n";
    EXPECT_NE(doc.find(row), std::string::npos) << "docs/config.md should hold the row\n" << row;
    EXPECT_FALSE(k.doc.empty()) << k.name;
  }
  EXPECT_GE(names.size(), 60u);
  for (const char* required :
       {"chunk.duration", "window.mode", "window.dt_min", "window.dt_max", "window.events_min", "window.events_max",
        "window.per_iteration", "init.mode", "init.chunks", "init.iterations", "init.gaussians", "init.r_edge",
        "init.depth_min", "init.depth_max", "init.random_extent", "edges.windows", "edges.patch_size", "edges.overlap",
        "edges.sigma", "edges.rule", "edges.mad_k", "edges.noise_k", "edges.pixel_k", "edges.sigma_post",
        "edges.closing_radius", "loss.edge", "loss.beta", "loss.lambda", "loss.log", "loss.border",
        "loss.alpha_threshold", "tracking.iterations",
        "tracking.lr_pose", "tracking.constant_velocity", "mapping.window_chunks", "mapping.every",
        "mapping.iterations", "mapping.global_every", "mapping.global_iterations", "mapping.final_iterations",
        "mapping.new_gaussians", "mapping.new_alpha_threshold", "lr.means", "lr.log_scales", "lr.rotation",
        "lr.opacity", "lr.f_dc", "lr.pose", "densify.every", "densify.until", "densify.grad_threshold",
        "densify.percent_dense", "densify.min_opacity", "densify.opacity_reset_every", "densify.max_gaussians",
        "render.background", "run.seed", "run.dump_every"})
    EXPECT_TRUE(names.count(required)) << required;
}

}  // namespace
}  // namespace e2egs::testing
