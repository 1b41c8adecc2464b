#ifndef E2EGS_SHADERS_SIM_TEXTURES_GLSL
#define E2EGS_SHADERS_SIM_TEXTURES_GLSL
// Procedural grayscale textures, pattern values in [-1, 1] (see sim_shared.h).

float value_noise(vec2 p, uint seed) {
  const vec2 i = floor(p);
  const vec2 f = p - i;
  const vec2 w = f * f * (3.0 - 2.0 * f);
  const uint x = uint(int(i.x) + 65536), y = uint(int(i.y) + 65536);
  const float a = to_unit(hash3(seed, x, y)), b = to_unit(hash3(seed, x + 1u, y));
  const float c = to_unit(hash3(seed, x, y + 1u)), d = to_unit(hash3(seed, x + 1u, y + 1u));
  return mix(mix(a, b, w.x), mix(c, d, w.x), w.y) * 2.0 - 1.0;
}

float fractal_noise(vec2 p, uint seed) {
  float sum = 0.0, amplitude = 0.5;
  for (uint octave = 0; octave < 4; ++octave) {
    sum += amplitude * value_noise(p, seed + octave * 7919u);
    p *= 2.03;
    amplitude *= 0.5;
  }
  return clamp(sum / 0.9375, -1.0, 1.0);
}

// Glyph-like marks: a grid of 3x5 bitmaps, each cell a hashed "character" with a margin.
float glyph_pattern(vec2 p, uint seed) {
  const vec2 cell = floor(p);
  const vec2 f = p - cell;
  const uint h = hash3(seed, uint(int(cell.x) + 65536), uint(int(cell.y) + 65536));
  const vec2 g = (f - vec2(0.15, 0.1)) / vec2(0.7, 0.8);  // glyph box inside the cell
  if (any(lessThan(g, vec2(0.0))) || any(greaterThanEqual(g, vec2(1.0)))) return -1.0;
  const uint bit = uint(g.y * 5.0) * 3u + uint(g.x * 3.0);
  return ((h >> bit) & 1u) != 0u ? 1.0 : -1.0;
}

float dots_pattern(vec2 p, uint seed) {
  const vec2 cell = floor(p);
  const uint h = hash3(seed, uint(int(cell.x) + 65536), uint(int(cell.y) + 65536));
  const vec2 centre = cell + vec2(0.3 + 0.4 * to_unit(h), 0.3 + 0.4 * to_unit(hash_u32(h)));
  const float radius = 0.12 + 0.12 * to_unit(hash_u32(h ^ 0x9e3779b9u));
  return length(p - centre) < radius ? 1.0 : -1.0;
}

float texture_pattern(uint kind, vec2 uv, uint seed) {
  switch (kind) {
    case SIM_TEXTURE_STEP: return uv.x < 0.0 ? -1.0 : 1.0;
    case SIM_TEXTURE_GRADIENT: return clamp(uv.x, -1.0, 1.0);
    case SIM_TEXTURE_CHECKER: return (int(floor(uv.x)) + int(floor(uv.y))) % 2 == 0 ? 1.0 : -1.0;
    case SIM_TEXTURE_STRIPES: return fract(uv.x) < 0.5 ? 1.0 : -1.0;
    case SIM_TEXTURE_NOISE: return fractal_noise(uv, seed);
    case SIM_TEXTURE_DOTS: return dots_pattern(uv, seed);
    case SIM_TEXTURE_GLYPHS: return glyph_pattern(uv, seed);
    default: return 0.0;
  }
}

#endif
