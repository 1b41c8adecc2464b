#ifndef E2EGS_SHADERS_LOSS_LOSS_COMMON_GLSL
#define E2EGS_SHADERS_LOSS_LOSS_COMMON_GLSL
// The intensity transform L and its derivative (loss_shared.h), shared by forward and backward so
// that both take the same lin-log branch at every pixel.

#define LOSS_LN_KNEE_OVER_KNEE (2.995732273553991 / LOSS_LINLOG_KNEE)  // ln(20) / 20

float log_intensity(float intensity, LossTransform t) {
  if (t.log_mode == LOSS_LOG_PLAIN) return log(t.epsilon + intensity);
  // Branch on I against the exact knee, not on the rounded 255 I, to match the double oracle.
  return intensity < t.knee ? (255.0 * intensity) * float(LOSS_LN_KNEE_OVER_KNEE) : log(255.0 * intensity);
}

float log_intensity_derivative(float intensity, LossTransform t) {
  if (t.log_mode == LOSS_LOG_PLAIN) return 1.0 / (t.epsilon + intensity);
  return intensity < t.knee ? float(255.0 * LOSS_LN_KNEE_OVER_KNEE) : 1.0 / intensity;
}

#endif
