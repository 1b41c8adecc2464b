#include "host/sim/sim_output.hpp"

#include "host/events/tumvie_h5.hpp"
#include "host/geometry/trajectory.hpp"
#include "host/io/atomic_write.hpp"
#include "host/io/image_io.hpp"
#include "host/io/input_error.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>

namespace e2egs::host::sim {
namespace {

void write_text(const std::filesystem::path& file, const std::string& text) {
  write_atomically(file, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) throw_in_file(file, "write failed");
  });
}

// Sample times k / rate inside [0, duration].
std::vector<double> sample_times(double rate, double duration) {
  std::vector<double> times;
  for (uint64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) / rate;
    if (t > duration + 1e-12) break;
    times.push_back(t);
  }
  return times;
}

}  // namespace

void write_ecd_events(const std::filesystem::path& file, const EventStream& events) {
  write_atomically(file, [&](const std::filesystem::path& tmp) {
    std::FILE* out = std::fopen(tmp.c_str(), "wb");
    if (!out) throw_in_file(file, "cannot create");
    fmt::memory_buffer buffer;
    for (size_t i = 0; i < events.size(); ++i) {
      fmt::format_to(std::back_inserter(buffer), "{:.9f} {} {} {}\n", events.t[i], events.x[i], events.y[i],
                     events.p[i] > 0 ? 1 : 0);
      if (buffer.size() > (1u << 20) || i + 1 == events.size()) {
        if (std::fwrite(buffer.data(), 1, buffer.size(), out) != buffer.size()) {
          std::fclose(out);
          throw_in_file(file, "write failed");
        }
        buffer.clear();
      }
    }
    if (std::fclose(out) != 0) throw_in_file(file, "write failed");
  });
}

void write_dataset(const std::filesystem::path& folder, Simulator& simulator, const EventStream& events,
                   const DatasetWriteOptions& options) {
  namespace fs = std::filesystem;
  const Scene& scene = simulator.scene();
  std::error_code ec;
  if (fs::exists(folder, ec) && !options.overwrite)
    throw_in_file(folder, "exists already (pass --force to replace it)");
  check_parent_writable(folder);

  const fs::path staging = folder.parent_path() / fmt::format(".{}.tmp-{}", folder.filename().string(), ::getpid());
  fs::remove_all(staging, ec);
  fs::create_directories(staging / "frames");
  fs::create_directories(staging / "depth");
  try {
    if (options.format == EventFileFormat::Ecd) write_ecd_events(staging / "events.txt", events);
    else write_tumvie_events(staging / fmt::format("{}-events_left.h5", scene.name), events);

    write_text(staging / "calib.txt", fmt::format("{} {} {} {} 0 0 0 0 0\n", scene.fx, scene.fy, scene.cx, scene.cy));

    Trajectory groundtruth;
    for (double t : sample_times(scene.groundtruth_rate, scene.duration)) groundtruth.push_back({t, simulator.pose_at(t)});
    write_tum(staging / "groundtruth.txt", groundtruth);

    std::string images = "# timestamp filename\n", depths = "# timestamp filename\n";
    const std::vector<double> frame_times = sample_times(scene.frame_rate, scene.duration);
    for (size_t k = 0; k < frame_times.size(); ++k) {
      const Frame frame = simulator.render(frame_times[k]);
      const std::string image_name = fmt::format("frames/frame_{:06d}.png", k);
      const std::string depth_name = fmt::format("depth/depth_{:06d}.exr", k);
      write_image(staging / image_name, scene.width, scene.height, 1, frame.intensity);
      write_image(staging / depth_name, scene.width, scene.height, 1, frame.depth);
      images += fmt::format("{:.9f} {}\n", frame_times[k], image_name);
      depths += fmt::format("{:.9f} {}\n", frame_times[k], depth_name);
    }
    write_text(staging / "images.txt", images);
    write_text(staging / "depth.txt", depths);
    if (!options.scene_file.empty()) fs::copy_file(options.scene_file, staging / "scene.toml");
    if (!options.provenance.empty()) write_text(staging / "simulate.txt", options.provenance + "\n");

    if (fs::exists(folder, ec)) fs::remove_all(folder);
    fs::rename(staging, folder);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
}

}  // namespace e2egs::host::sim
