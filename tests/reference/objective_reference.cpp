#include "tests/reference/objective_reference.hpp"

namespace e2egs::reference {
namespace {

void accumulate(std::vector<GaussianGradient>& into, const std::vector<GaussianGradient>& from) {
  for (size_t n = 0; n < into.size(); ++n) {
    into[n].mean += from[n].mean;
    into[n].log_scale += from[n].log_scale;
    into[n].rotation += from[n].rotation;
    into[n].opacity_logit += from[n].opacity_logit;
    into[n].f_dc += from[n].f_dc;
  }
}

}  // namespace

ObjectiveResult training_objective(const std::vector<Gaussian>& gaussians, const Eigen::Isometry3d& T_cw0,
                                   const Eigen::Isometry3d& T_cw1, double tau0, double tau1,
                                   const ObjectiveInputs& inputs) {
  ObjectiveResult r;
  const Eigen::Isometry3d pose0 = interpolate_pose(T_cw0, T_cw1, tau0);
  const Eigen::Isometry3d pose1 = interpolate_pose(T_cw0, T_cw1, tau1);
  r.render0 = render(gaussians, inputs.camera, pose0, inputs.render);
  r.render1 = render(gaussians, inputs.camera, pose1, inputs.render);
  r.events_hat = synthesize_events(r.render0.intensity, r.render1.intensity, inputs.log_mode);
  r.loss = event_loss(r.events_hat, inputs.events, inputs.edges, inputs.mask, inputs.beta, inputs.lambda);

  const EventGradients ge =
      synthesize_events_backward(r.render0.intensity, r.render1.intensity, inputs.log_mode, r.loss.d_total);
  const RenderGradients g0 =
      render_backward(gaussians, inputs.camera, pose0, inputs.render, r.render0, PixelGradients{ge.intensity0, {}, {}});
  const RenderGradients g1 =
      render_backward(gaussians, inputs.camera, pose1, inputs.render, r.render1, PixelGradients{ge.intensity1, {}, {}});

  r.gaussians = g0.gaussians;
  accumulate(r.gaussians, g1.gaussians);
  r.pose0 = g0.pose;
  r.pose1 = g1.pose;
  const KnotGradients k0 = knot_gradients(T_cw0, T_cw1, tau0, g0.pose);
  const KnotGradients k1 = knot_gradients(T_cw0, T_cw1, tau1, g1.pose);
  r.knots.knot0 = k0.knot0 + k1.knot0;
  r.knots.knot1 = k0.knot1 + k1.knot1;
  return r;
}

}  // namespace e2egs::reference
