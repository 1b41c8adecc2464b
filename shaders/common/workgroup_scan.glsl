#ifndef E2EGS_SHADERS_COMMON_WORKGROUP_SCAN_GLSL
#define E2EGS_SHADERS_COMMON_WORKGROUP_SCAN_GLSL
// Workgroup-wide exclusive sums, in subgroup_ordered_index() order. Include after defining
// WORKGROUP_SCAN_SIZE (the workgroup size). Every invocation of the workgroup must call them
// (they contain barriers); they end with a barrier, so they may be called back to back.

#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require

// The engine requires subgroups of at least 4 invocations (engine::DeviceInfo).
#define WORKGROUP_SCAN_MAX_SUBGROUPS (WORKGROUP_SCAN_SIZE / 4)

shared uint s_scan_partials[WORKGROUP_SCAN_MAX_SUBGROUPS];
shared uint s_scan_total;
shared uvec4 s_scan_partials4[WORKGROUP_SCAN_MAX_SUBGROUPS];

uint workgroup_exclusive_add(uint value, out uint total) {
  const uint inclusive = subgroupInclusiveAdd(value);
  if (gl_SubgroupInvocationID == gl_SubgroupSize - 1) s_scan_partials[gl_SubgroupID] = inclusive;
  barrier();
  if (gl_SubgroupID == 0) {
    // More subgroups than lanes happens on narrow subgroups (lavapipe: 32 subgroups of 8).
    uint carry = 0;
    for (uint base = 0; base < gl_NumSubgroups; base += gl_SubgroupSize) {
      const uint i = base + gl_SubgroupInvocationID;
      const uint x = i < gl_NumSubgroups ? s_scan_partials[i] : 0u;
      const uint incl = subgroupInclusiveAdd(x);
      if (i < gl_NumSubgroups) s_scan_partials[i] = carry + incl - x;
      carry += subgroupAdd(x);
    }
    if (gl_SubgroupInvocationID == 0) s_scan_total = carry;
  }
  barrier();
  const uint result = s_scan_partials[gl_SubgroupID] + inclusive - value;
  total = s_scan_total;
  barrier();
  return result;
}

uvec4 workgroup_exclusive_add4(uvec4 value) {
  const uvec4 inclusive = subgroupInclusiveAdd(value);
  if (gl_SubgroupInvocationID == gl_SubgroupSize - 1) s_scan_partials4[gl_SubgroupID] = inclusive;
  barrier();
  if (gl_SubgroupID == 0) {
    uvec4 carry = uvec4(0);
    for (uint base = 0; base < gl_NumSubgroups; base += gl_SubgroupSize) {
      const uint i = base + gl_SubgroupInvocationID;
      const uvec4 x = i < gl_NumSubgroups ? s_scan_partials4[i] : uvec4(0);
      const uvec4 incl = subgroupInclusiveAdd(x);
      if (i < gl_NumSubgroups) s_scan_partials4[i] = carry + incl - x;
      carry += subgroupAdd(x);
    }
  }
  barrier();
  const uvec4 result = s_scan_partials4[gl_SubgroupID] + inclusive - value;
  barrier();
  return result;
}

#endif
