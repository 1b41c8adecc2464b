// The presets: TOML applied on top of the defaults of config.hpp. Built into the program so that
// `--preset NAME` works from any directory; each names only what differs from the defaults, or
// what is a property of the data it is for (so that a later change of a default does not
// silently change what the preset means for that data).

#include "host/pipeline/config.hpp"

namespace e2egs::host::pipeline::detail {

const std::vector<std::pair<std::string, std::string>>& preset_texts() {
  static const std::vector<std::pair<std::string, std::string>> presets = {
      {"tiny", R"(# CI scale: the 160x120 simulated rooms (assets/scenes/tiny_room.toml, C = 0.25, ground truth at
# 200 Hz, 0.6 M events/s, 0.9 m/s), sized to finish in under ten minutes on 2-core lavapipe.
[chunk]
duration = 0.05

[events]
contrast_threshold = 0.25

[window]
mode = "count"
# About 0.2-1 events per pixel, the density of Replica's 80k-400k at 768x480.
events_min = 4000
events_max = 20000
per_iteration = 2
# The stages that fit the Gaussians draw windows of up to 400k events (~0.65 s; a bundle
# adjustment's 12 chunks hold ~380k on the tiny room, so a window may span all of them): an edge at
# the wrong depth lands several pixels off between a long window's ends, which no contrast makes up
# for (docs/reconstruction-log.md).
mapping_events_max = 400000

[init]
chunks = 3
iterations = 300
gaussians = 2000
# The rooms are 6 m boxes seen from about 1.5 m inside a wall: the depths the camera sees lie in
# 2.5-6 m. Events fix no metric scale, so this prior sets it (docs/reconstruction-log.md: with the
# generic 0.5-6 the map starts 4x too close and the tracked motion shrinks with it).
depth_min = 2.5
depth_max = 6.0
# Edge Gaussians start with random contrast, the rest a uniform grey on a grey background, so
# that only edges make events before anything is learnt.
f_dc_spread = 1.0
# The initial knots at the velocity whose event rays meet best in a space sweep, not at the
# identity: from the identity the event loss lands in a mirrored or pan-for-step motion
# (docs/reconstruction-log.md); the sweep finds the motion to 0.1 degrees and 7% a chunk.
motion = "sweep"

[edge_init]
tile = 16

[loss]
border = 8
# Half the loss from SSIM, which compares the event maps' structure whatever their amplitude. With
# knots free to translate (lr.pose_translation_depth) the L2 term alone fits an imperfect map best
# with shorter translations (scale 1.08-1.11 on the 1.5 s room); with it 0.98-1.04 (docs/reconstruction-log.md).
lambda = 0.5

[tracking]
iterations = 25
# The camera moves ~4 cm per chunk: IncEventGS's 1e-4 per step could not follow.
lr_pose = 1e-3
# A sideways step and a pan move this low-parallax view alike within one chunk; the prior keeps
# the tracked knot near constant velocity where the events cannot tell them apart (docs/reconstruction-log.md).
prior_weight = 0.01
# Tracking windows of up to a whole chunk (~30k events): more events a window outweigh the
# quantisation of 0.2-1 events a pixel; 1.5 s, seeds 1-5: ATE SE(3) mean 2.22% against 2.37%
# with 20k (worst 2.52% against 2.88%), Sim(3) unchanged; 40k: 2.44% on seed 1 (docs/reconstruction-log.md).
events_max = 30000

[mapping]
# Windows of 12 chunks (~50 cm of path) with windows of events spanning them: the shape of the path
# is the best measured pose-free (1.5 s, seeds 1-5: ATE Sim(3) mean 1.43% against 1.94% with 6 chunks
# and 240k events, every seed better). The metric scale follows init.depth_min / depth_max, which the
# events cannot correct: the path comes out 3-8% short on four seeds of five, SE(3) mean 2.21% against
# 2.03%. Seeds 6-8, held out: Sim(3) 1.45% against 1.84%, SE(3) 1.71% against 1.89%
# (docs/reconstruction-log.md). 15 chunks lose the scale (30% short, seed 1).
window_chunks = 12
every = 3
iterations = 40
global_every = 1000
global_iterations = 0
final_iterations = 100
new_gaussians = 100
# Within a 6-chunk window (~25 cm of path) an edge 1 m off in depth moves at most ~3 px and its
# contrast can absorb the rest, so the bundle adjustment barely learned depth there; a space sweep of
# the last 12 chunks' events at the tracked knots gives it (docs/reconstruction-log.md).
event_depth_chunks = 12
# Free poses in bundle adjustment trade a sideways step for a pan as tracking would (4.0% ATE
# against 2.6% frozen); held to their neighbours' geodesic they gain a little (2.4-2.6%) on the
# tiny rooms, and lose on the 346x260 office at 0.1 s chunks (15% against 10.7%; docs/reconstruction-log.md).
smoothing_weight = 1.0
# The prior decides the path where the event loss is flat: from the true poses, on a map built at
# them, the final adjustment under the neighbours' geodesic drifts 2.2% of the path off the truth
# (0.2% without the prior). A cubic mean for the translation across the direction of travel
# (speed and rotation still at constant velocity, which hold the scale) halves that to 1.2%; 1.5 s,
# seeds 1-5: ATE SE(3) mean 2.03% against 2.22%, Sim(3) 1.94% against 2.12% (docs/reconstruction-log.md).
smoothing_heading_reach = 2

[lr]
# IncEventGS's pose rate, for the initialisation and bundle adjustment under the smoothness prior.
pose = 1e-4
# 20x IncEventGS's 1.6e-4: the prior's depths are off by up to a metre, 0.6 mm a step moves them
# too little in the ~800 steps of a run (docs/reconstruction-log.md).
means = 0.0032
# Translation steps as large in the image as rotation steps at the scene's median depth (~3.5 m):
# with one rate for both, Adam moves a point 3.5x as far by turning as by stepping, and a flow error
# is taken up by a turn (1.5 s, seeds 1 / 2, with loss.lambda = 0.5: Sim(3) 2.05% / 2.18% against
# 2.28% / 2.31%; the 346x260 office 5.9% against 9.2%; docs/reconstruction-log.md).
pose_translation_depth = 1.0
# The initial knots keep the motion sweep's velocity through the initialisation: free, its event
# loss takes the step to 0.87-1.04 of the truth's, and the path keeps that scale (one run in eight a
# fifth short). Seeds 1-16: ATE SE(3) mean 1.89% against 2.40%, worst 2.57% against 6.03%, Sim(3)
# 1.56% against 1.75% (docs/reconstruction-log.md). Not on the 346x260 office, whose sweep finds a
# 3.5x short step with a pan: README's office command frees them (9.77% against 17.4%).
init_pose_scale = 0.0

[densify]
every = 50
until = 150
opacity_reset_every = 0
max_gaussians = 2500

[render]
background = 0.5
)"},
      {"replica", R"(# Replica in the IncEventGS layout: 768x480, pinhole, C = 0.1, chunks between the pose
# timestamps, event-count windows of 80k-400k, the IncEventGS iteration counts (the defaults).
[chunk]
duration = 0.0

[events]
contrast_threshold = 0.1

[window]
mode = "count"
events_min = 80000
events_max = 400000
per_iteration = 5

[init]
iterations = 4501
gaussians = 100000

[tracking]
iterations = 201

[mapping]
window_chunks = 20
every = 1
iterations = 1501
global_every = 20
global_iterations = 2500
final_iterations = 4500

[loss]
border = 20
alpha_threshold = 0.8
)"},
      {"tum-vie", R"(# TUM-VIE: 1280x720 (Kannala-Brandt, undistorted before training), C about 0.2, 20 Hz chunks of
# 50 ms, event-count windows of 500k-1M; longer local windows and rarer global adjustments, as
# IncEventGS runs its real sequences.
[chunk]
duration = 0.05

[events]
contrast_threshold = 0.2

[window]
mode = "count"
events_min = 500000
events_max = 1000000
per_iteration = 5

[init]
iterations = 4501
gaussians = 100000

[edges]
# Patches and tiles scaled with the resolution (1280 / 768).
patch_size = 24

[edge_init]
tile = 48

[tracking]
iterations = 201

[mapping]
window_chunks = 25
every = 2
iterations = 1501
global_every = 30
global_iterations = 2500
final_iterations = 4500

[loss]
border = 20
alpha_threshold = 0.8
)"},
  };
  return presets;
}

}  // namespace e2egs::host::pipeline::detail
