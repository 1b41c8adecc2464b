#pragma once
// The edge-map parameters (host/edges/edge_map.hpp) as command-line options, shared by
// `e2egs edges` and `e2egs bench edge-quality` so that both run the same configurations; the
// ranges are the run config's (edges.* in docs/config.md).

#include "host/edges/edge_map.hpp"
#include "tools/commands.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace e2egs::tools {

struct EdgeMapOptions {
  host::EdgeMapParams params;
  std::string rule = "floor";

  // params with the rule named on the command line applied.
  host::EdgeMapParams resolved() const {
    host::EdgeMapParams p = params;
    p.rule = rule == "mad"     ? host::PatchThresholdRule::MedianMad
             : rule == "otsu" ? host::PatchThresholdRule::Otsu
                              : host::PatchThresholdRule::OtsuNoiseFloor;
    return p;
  }
};

inline void add_edge_map_options(CLI::App& command, EdgeMapOptions& o) {
  host::EdgeMapParams& p = o.params;
  command.add_option("--windows", p.windows, "T, event maps")->capture_default_str()->check(CLI::Range(2, 64));
  command.add_option("--patch-size", p.patch_size, "p, pixels")->capture_default_str()->check(CLI::Range(1, 4096));
  command.add_option("--overlap", p.overlap, "rho, in [0, 1)")
      ->capture_default_str()
      ->check(number_in(0, 1, Ends::OpenAbove));
  command.add_option("--sigma", p.sigma, "G_sigma on each event map, pixels")
      ->capture_default_str()
      ->check(number_in(0, 100));
  command.add_option("--rule", o.rule,
                     "Patch threshold tau on log C: otsu, mad (median + k MAD) or floor (min of otsu and the "
                     "noise floor + k sigmas)")
      ->check(CLI::IsMember({"otsu", "mad", "floor"}))
      ->capture_default_str();
  command.add_option("--mad-k", p.mad_k, "k of the mad rule")->capture_default_str()->check(number_in(0, 100));
  command.add_option("--noise-k", p.noise_k, "k of the floor rule, noise-floor sigmas of log C")
      ->capture_default_str()
      ->check(number_in(0, 100));
  command.add_option("--pixel-k", p.pixel_k, "Pixel gate: max_t D counts above pixel_k * the median peak of the quiet background patches; 0: off")
      ->capture_default_str()
      ->check(number_in(0, 100));
  command.add_option("--sigma-post", p.sigma_post, "Smoothing of M_raw, pixels")
      ->capture_default_str()
      ->check(number_in(0, 100));
  command.add_option("--closing-radius", p.closing_radius, "Morphological closing radius")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
}

}  // namespace e2egs::tools
