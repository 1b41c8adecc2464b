#pragma once
// The edge-map parameters (host/edges/edge_map.hpp) as command-line options, shared by
// `e2egs edges` and `e2egs bench edge-quality` so that both run the same configurations.

#include "host/edges/edge_map.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace e2egs::tools {

struct EdgeMapOptions {
  host::EdgeMapParams params;
  std::string rule = "otsu";

  // params with the rule named on the command line applied.
  host::EdgeMapParams resolved() const {
    host::EdgeMapParams p = params;
    p.rule = rule == "mad" ? host::PatchThresholdRule::MedianMad : host::PatchThresholdRule::Otsu;
    return p;
  }
};

inline void add_edge_map_options(CLI::App& command, EdgeMapOptions& o) {
  host::EdgeMapParams& p = o.params;
  command.add_option("--windows", p.windows, "T, event maps")->capture_default_str()->check(CLI::Range(2, 64));
  command.add_option("--patch-size", p.patch_size, "p, pixels")->capture_default_str()->check(CLI::Range(1, 4096));
  command.add_option("--overlap", p.overlap, "rho, in [0, 1)")->capture_default_str()->check(CLI::Range(0.0, 0.999));
  command.add_option("--sigma", p.sigma, "G_sigma on each event map, pixels")->capture_default_str();
  command.add_option("--rule", o.rule, "Patch threshold tau on log C: otsu or mad (median + k MAD)")
      ->check(CLI::IsMember({"otsu", "mad"}))
      ->capture_default_str();
  command.add_option("--mad-k", p.mad_k, "k of the mad rule")->capture_default_str();
  command.add_option("--sigma-post", p.sigma_post, "Smoothing of M_raw, pixels")->capture_default_str();
  command.add_option("--closing-radius", p.closing_radius, "Morphological closing radius")->capture_default_str();
}

}  // namespace e2egs::tools
