#include "host/eval/image_eval.hpp"

#include "host/eval/frame_list.hpp"
#include "host/io/input_error.hpp"

#include <fmt/format.h>

#include <utility>

namespace e2egs::host {
namespace {

std::string span_text(const std::vector<ListedFrame>& frames) {
  if (frames.empty()) return "none listed";
  return fmt::format("{} over [{:.6f}, {:.6f}] s", frames.size(), frames.front().t, frames.back().t);
}

// Both images of a pair, clamped, in a common channel count.
std::pair<Image, Image> load_pair(const std::filesystem::path& render_list, const ListedFrame& render,
                                  const std::filesystem::path& frame_list, const ListedFrame& frame) {
  Image r = clamp_unit(read_image(render.path)), g = clamp_unit(read_image(frame.path));
  if (r.size.width != g.size.width || r.size.height != g.size.height)
    throw InputError(fmt::format("render {} is {}x{} but frame {} is {}x{}", where_listed(render_list, render),
                                 r.size.width, r.size.height, where_listed(frame_list, frame), g.size.width,
                                 g.size.height));
  if (r.size.width < 11 || r.size.height < 11)
    throw InputError(fmt::format("render {} is {}x{}, smaller than the 11x11 SSIM window",
                                 where_listed(render_list, render), r.size.width, r.size.height));
  if (r.size.channels != g.size.channels) {
    r = to_grayscale(r);
    g = to_grayscale(g);
  }
  return {std::move(r), std::move(g)};
}

}  // namespace

ImageEvaluation evaluate_renders(const std::filesystem::path& render_list, const std::filesystem::path& frame_list,
                                 double max_dt) {
  if (!(max_dt >= 0.0)) throw InputError(fmt::format("max_dt must be >= 0, got {}", max_dt));
  const std::vector<ListedFrame> renders = read_frame_list(render_list);
  const std::vector<ListedFrame> frames = read_frame_list(frame_list);
  const auto pairs = associate_frames(frames, renders, max_dt);
  if (pairs.empty())
    throw InputError(fmt::format("no render lies within max_dt = {} s of a ground-truth frame (renders in {}: {}; "
                                 "frames in {}: {})",
                                 max_dt, render_list.string(), span_text(renders), frame_list.string(),
                                 span_text(frames)));

  ImageEvaluation e;
  e.renders = renders.size();
  e.groundtruth_frames = frames.size();
  e.matched = pairs.size();
  ColourCorrectionFit fit;
  for (const auto& [g, r] : pairs) {
    const auto [render, frame] = load_pair(render_list, renders[r], frame_list, frames[g]);
    fit.add(render, frame);
    FrameScore s;
    s.t_render = renders[r].t;
    s.t_groundtruth = frames[g].t;
    s.render = renders[r].path;
    s.groundtruth = frames[g].path;
    s.psnr = psnr(render, frame);
    s.ssim = ssim(render, frame);
    e.frames.push_back(std::move(s));
  }
  e.correction = fit.result();
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto [g, r] = pairs[k];
    const auto [render, frame] = load_pair(render_list, renders[r], frame_list, frames[g]);
    const Image corrected = e.correction.apply(render);
    e.frames[k].psnr_corrected = psnr(corrected, frame);
    e.frames[k].ssim_corrected = ssim(corrected, frame);
  }
  for (const FrameScore& s : e.frames) {
    e.psnr += s.psnr;
    e.psnr_corrected += s.psnr_corrected;
    e.ssim += s.ssim;
    e.ssim_corrected += s.ssim_corrected;
  }
  const double n = static_cast<double>(e.frames.size());
  e.psnr /= n;
  e.psnr_corrected /= n;
  e.ssim /= n;
  e.ssim_corrected /= n;
  return e;
}

}  // namespace e2egs::host
