#ifndef E2EGS_SHADERS_SIM_SIM_COMMON_GLSL
#define E2EGS_SHADERS_SIM_SIM_COMMON_GLSL

// PCG-style integer hash: decorrelated per (seed, pixel, step) streams without state.
uint hash_u32(uint x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}
uint hash3(uint a, uint b, uint c) { return hash_u32(a ^ hash_u32(b ^ hash_u32(c))); }
float to_unit(uint h) { return float(h >> 8) * (1.0 / 16777216.0); }  // [0, 1)

float log_intensity(float intensity, uint mode, float eps) {
  if (mode == SIM_LOG_LINLOG) {
    const float x = max(intensity, 0.0) * 255.0;
    return x < 20.0 ? x * (log(20.0) / 20.0) : log(x);
  }
  return log(eps + max(intensity, 0.0));
}

#endif
