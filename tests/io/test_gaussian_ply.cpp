// The 3DGS PLY layout: bit-exact round trips, files laid out by other tools, and damaged files.

#include "host/io/gaussian_ply.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <limits>
#include <random>

namespace e2egs::testing {
namespace {

using shared::GaussianParams;

std::vector<GaussianParams> random_gaussians(size_t n) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::vector<GaussianParams> g(n);
  for (GaussianParams& p : g)
    p = {u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
  // Values whose text or rounding would show any conversion loss.
  g[0] = {1e-38f, -0.0f, 3.4e38f, 0.1f, 1.0f / 3.0f, -7.0f, 1.0f, 0.0f, 0.0f, 0.0f, -13.815511f, 0.28209479f};
  return g;
}

std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A binary file with the given header lines (between format and end_header) and float records.
std::filesystem::path write_binary(const TempDir& dir, const std::string& name, const std::string& properties,
                                   const std::vector<float>& values) {
  std::string text = "ply\nformat binary_little_endian 1.0\ncomment written by a test\n" + properties + "end_header\n";
  text.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
  return dir.write(name, text);
}

TEST(GaussianPly, RoundTripIsBitExact) {
  TempDir dir;
  const auto g = random_gaussians(257);
  host::write_gaussian_ply(dir / "point_cloud.ply", g);
  const auto back = host::read_gaussian_ply(dir / "point_cloud.ply");
  ASSERT_EQ(back.size(), g.size());
  EXPECT_EQ(std::memcmp(back.data(), g.data(), g.size() * sizeof(GaussianParams)), 0);
  // The layout viewers expect: header then 17 floats a vertex, nothing else.
  const std::string bytes = read_bytes(dir / "point_cloud.ply");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 257\nproperty float x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float f_dc_0\n"
      "property float f_dc_1\nproperty float f_dc_2\nproperty float opacity\nproperty float scale_0\n"
      "property float scale_1\nproperty float scale_2\nproperty float rot_0\nproperty float rot_1\n"
      "property float rot_2\nproperty float rot_3\nend_header\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  EXPECT_EQ(bytes.size(), header.size() + 257 * 17 * 4);
  float first[17];
  std::memcpy(first, bytes.data() + header.size(), sizeof first);
  EXPECT_EQ(first[3], 0.0f);             // normals
  EXPECT_EQ(first[6], g[0].f_dc);        // f_dc replicated
  EXPECT_EQ(first[8], g[0].f_dc);
  EXPECT_EQ(first[9], g[0].opacity_logit);
  EXPECT_EQ(first[13], g[0].rot_w);      // rot_0 is w
  // Empty is valid too.
  host::write_gaussian_ply(dir / "empty.ply", {});
  EXPECT_TRUE(host::read_gaussian_ply(dir / "empty.ply").empty());
}

TEST(GaussianPly, ReadsExtraPropertiesInAnyOrderAndOtherTypes) {
  TempDir dir;
  // SH degree 1 as gaussian-splatting writes it (f_rest_0..8), shuffled, with a double and a
  // uchar, and a leading element that must be skipped.
  std::string props = "element camera 1\nproperty float fx\nproperty float fy\nelement vertex 2\n";
  const char* order[] = {"rot_3", "x", "f_rest_0", "y", "z", "f_dc_2", "f_dc_0", "f_dc_1", "opacity", "scale_0",
                         "scale_1", "scale_2", "rot_0", "rot_1", "rot_2"};
  for (const char* p : order) props += std::string("property float ") + p + "\n";
  for (int i = 1; i < 9; ++i) props += "property float f_rest_" + std::to_string(i) + "\n";
  std::vector<float> values = {500.0f, 510.0f};  // the camera
  for (int v = 0; v < 2; ++v) {
    const float b = 10.0f * v;
    std::vector<float> rec = {b + 13, b + 0, 99, b + 1, b + 2, 3.0f, 1.0f, 2.0f, b + 9, b + 3, b + 4, b + 5,
                              b + 10, b + 11, b + 12};
    for (int i = 1; i < 9; ++i) rec.push_back(-1);
    values.insert(values.end(), rec.begin(), rec.end());
  }
  const auto g = host::read_gaussian_ply(write_binary(dir, "sh1.ply", props, values));
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[1].mean_x, 10.0f);
  EXPECT_EQ(g[1].mean_z, 12.0f);
  EXPECT_EQ(g[1].log_scale_y, 14.0f);
  EXPECT_EQ(g[1].rot_w, 20.0f);
  EXPECT_EQ(g[1].rot_z, 23.0f);
  EXPECT_EQ(g[1].opacity_logit, 19.0f);
  EXPECT_EQ(g[0].f_dc, 2.0f);  // mean of 1, 2, 3

  // ascii, with a double and an integer property among them.
  const auto ascii = dir.write("a.ply",
                               "ply\nformat ascii 1.0\nelement vertex 2\nproperty double opacity\nproperty float x\n"
                               "property float y\nproperty float z\nproperty uchar red\nproperty float f_dc_0\n"
                               "property float f_dc_1\nproperty float f_dc_2\nproperty float scale_0\n"
                               "property float scale_1\nproperty float scale_2\nproperty float rot_0\n"
                               "property float rot_1\nproperty float rot_2\nproperty float rot_3\nend_header\n"
                               "-2.5 1 2 3 255 0.3 0.3 0.3 -4 -4.5 -5 1 0 0 0\n"
                               "0.5 -1 -2 -3 0 0 0.5 1 -1 -1 -1 0.5 0.5 0.5 0.5\n");
  const auto a = host::read_gaussian_ply(ascii);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].opacity_logit, -2.5f);
  EXPECT_EQ(a[0].f_dc, 0.3f);
  EXPECT_EQ(a[0].log_scale_z, -5.0f);
  EXPECT_EQ(a[1].mean_z, -3.0f);
  EXPECT_EQ(a[1].f_dc, 0.5f);
}

TEST(GaussianPly, TruncatedFilesNameTheVertexAndProperty) {
  TempDir dir;
  host::write_gaussian_ply(dir / "g.ply", random_gaussians(5));
  std::string bytes = read_bytes(dir / "g.ply");
  bytes.resize(bytes.size() - 5);  // the last vertex loses rot_3 and a byte of rot_2
  expect_error([&] { host::read_gaussian_ply(dir.write("cut.ply", bytes)); },
               {"cut.ply", "truncated", "vertex 4 of 5", "'rot_2'"});
  const std::string header = bytes.substr(0, bytes.find("end_header\n") + 11);
  expect_error([&] { host::read_gaussian_ply(dir.write("none.ply", header)); }, {"none.ply", "vertex 0 of 5", "'x'"});
  expect_error([&] {
    host::read_gaussian_ply(dir.write("a.ply",
                                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                      "property float z\nproperty float f_dc_0\nproperty float f_dc_1\n"
                                      "property float f_dc_2\nproperty float opacity\nproperty float scale_0\n"
                                      "property float scale_1\nproperty float scale_2\nproperty float rot_0\n"
                                      "property float rot_1\nproperty float rot_2\nproperty float rot_3\nend_header\n"
                                      "0 0 0 0 0 0 0 0 0 0 1 0 0 0\n0 0 0 0 0 0 zero 0 0 0 1 0 0 0\n"));
  },
               {"a.ply:20:", "vertex 1", "'opacity'", "'zero'"});
  expect_error([&] {
    host::read_gaussian_ply(dir.write("b.ply", header.substr(0, header.find("format")) + "format ascii 1.0" +
                                                   header.substr(header.find("\nelement")) + "1 2 3\n"));
  },
               {"b.ply:22:", "vertex 0", "expected 17 values, found 3"});
}

TEST(GaussianPly, BadHeadersAreNamed) {
  TempDir dir;
  const std::string fmt = "ply\nformat binary_little_endian 1.0\n";
  std::string props;
  for (const char* p : {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2",
                        "rot_0", "rot_1", "rot_2", "rot_3"})
    props += std::string("property float ") + p + "\n";
  struct Case {
    std::string text;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"PLY\n" + fmt.substr(4) + "element vertex 0\n" + props + "end_header\n", {"not a PLY file"}},
      {"\x89PNG\r\n\x1a", {"not a PLY file"}},
      {"", {"not a PLY file"}},
      {fmt + "element vertex 0\n" + props, {"no 'end_header'"}},
      {"ply\nelement vertex 0\n" + props + "end_header\n", {"no 'format'"}},
      {"ply\nformat binary_big_endian 1.0\nend_header\n", {":2:", "big-endian"}},
      {fmt + "element vertex 1\nproperty half x\n" + props + "end_header\n", {":4:", "unknown type 'half'"}},
      {fmt + "element vertex 0\n" + props.substr(props.find("property float y")) + "end_header\n",
       {":3:", "no property 'x'"}},
      {fmt + "element vertex 0\nproperty float x\n" + props + "end_header\n", {":5:", "'x' is declared twice"}},
      {fmt + "element vertex many\n" + props + "end_header\n", {":3:", "element <name> <count>"}},
      {fmt + "element face 0\nproperty list uchar int vertex_indices\nend_header\n", {"no 'vertex' element"}},
      {fmt + "property float x\nend_header\n", {":3:", "before any element"}},
      {fmt + "vertices 3\nend_header\n", {":3:", "unknown header keyword 'vertices'"}},
      {fmt + "element vertex 18446744073709551615\n" + props + "end_header\n", {"truncated"}},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string name = "bad" + std::to_string(i) + ".ply";
    std::vector<std::string> parts = cases[i].parts;
    parts.push_back(name);
    try {
      host::read_gaussian_ply(dir.write(name, cases[i].text));
      ADD_FAILURE() << "case " << i << ": no error";
    } catch (const host::InputError& e) {
      for (const auto& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << i << ": " << e.what();
    }
  }
  // A non-finite value in binary data names the vertex and property.
  std::vector<float> rec(14, 0.0f);
  rec[6] = std::numeric_limits<float>::quiet_NaN();
  expect_error([&] { host::read_gaussian_ply(write_binary(dir, "nan.ply", "element vertex 1\n" + props, rec)); },
               {"nan.ply", "vertex 0", "'opacity'", "not a finite number"});
  expect_error([&] { host::read_gaussian_ply(dir / "missing.ply"); }, {"missing.ply"});
}

}  // namespace
}  // namespace e2egs::testing
